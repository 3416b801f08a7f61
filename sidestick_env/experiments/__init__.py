"""Experiments: episodes -> metrics, comparisons, plots and recordings.

:mod:`.episode` (``run_episode``, ``Trajectory``), :mod:`.metrics`, :mod:`.compare` (the paper's
comparison and its claims), :mod:`.plots` (PNG), :mod:`.recording` and :mod:`.scene` (rerun
files), :mod:`.recorder` (the ``RerunRecorder`` wrapper), :mod:`.colors`.

May import: every layer below (base, magnetics, actuator, plant, scenarios, sim, env) and
controllers. Everything here reads the realized scenario from the trajectory, never by name.
"""
