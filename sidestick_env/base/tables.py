"""Plain-text tables for the terminal, and numbers as they are printed."""

from __future__ import annotations

from typing import Any, Iterable, Sequence


def fmt(value: Any) -> str:
    """A number as printed: None as a dash, floats to four significant figures."""
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """Left-aligned columns, first row the header, a rule under it."""
    rows = [[fmt(c) if not isinstance(c, str) else c for c in r] for r in rows]
    cells = [list(header)] + rows
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def assumptions_table(rows: list[dict[str, Any]]) -> str:
    """The rows of :func:`~.params.describe` (figure, value, unit, source, note)."""
    return table(["figure", "value", "unit", "source", "note"],
                 [[r["name"], fmt(r["value"]) if not isinstance(r["value"], str) else r["value"],
                   r["unit"], r["source"], r["note"]] for r in rows])
