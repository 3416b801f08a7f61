"""The sidestick command line, in process."""

import json

from sidestick_env import Trajectory
from sidestick_env.cli import main
from sidestick_env.experiments import metrics


def test_run_prints_metrics_and_assumptions_and_writes_json(tmp_path, capsys):
    out = tmp_path / "run.json"
    assert main(["run", "--scenario", "nominal_step", "--controller", "lqr",
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    for needle in ("RMS error vs reference", "RMS error vs r(t - t_d)",
                   "dead-time bound", "overshoot", "settling time", "residual offset",
                   "max |u|", "timing.delay", "assumed"):
        assert needle in text, needle
    data = json.loads(out.read_text())
    traj = Trajectory.from_dict(data)     # the file holds the run and its scenario...
    assert len(traj) == 1000 and traj.scenario.name == "nominal_step"
    assert data["metrics"]["pitch"] == metrics.compute(traj)   # ...and the metrics of that run


def test_scenarios_lists_every_scenario(capsys):
    assert main(["scenarios"]) == 0
    text = capsys.readouterr().out
    for name in ("nominal_step", "disturbed", "pilot_inertia", "sine_tracking", "two_axis",
                 "random"):
        assert name in text


def test_unknown_names_exit_with_a_clear_error(capsys, tmp_path):
    assert main(["run", "--controller", "pid"]) == 2
    assert "unknown controller 'pid'" in capsys.readouterr().err
    assert main(["run", "--scenario", "moon"]) == 2
    assert "unknown scenario 'moon'" in capsys.readouterr().err
