"""Plain-text tables for the terminal."""

from __future__ import annotations

from typing import Any, Iterable, Sequence

from .metrics import METRICS, fmt


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """Left-aligned columns, first row the header, a rule under it."""
    rows = [[fmt(c) if not isinstance(c, str) else c for c in r] for r in rows]
    cells = [list(header)] + rows
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def metrics_table(columns: dict[str, dict[str, Any]], keys: Sequence[str] | None = None) -> str:
    """One row per metric, one column per run (name -> metrics dict)."""
    keys = keys or list(METRICS)
    rows = [[METRICS[k][0], METRICS[k][1]] + [columns[c].get(k) for c in columns] for k in keys]
    return table(["metric", "unit", *columns], rows)


def assumptions_table(rows: list[dict[str, Any]]) -> str:
    return table(["figure", "value", "unit", "source", "note"],
                 [[r["name"], fmt(r["value"]) if not isinstance(r["value"], str) else r["value"],
                   r["unit"], r["source"], r["note"]] for r in rows])
