"""Experiments: episodes -> metrics, tables, comparisons, plots and recordings."""
