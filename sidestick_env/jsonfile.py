"""Reading the project's JSON files with errors that name the file and what is wrong."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def read(path: str | Path, what: str) -> Any:
    """The parsed content of ``path``; ``what`` names the kind of file in the errors."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} file {path} does not exist") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{what} file {path} is not valid JSON: {exc}") from None


def jsonable(obj: Any) -> Any:
    """``json.dumps(default=...)`` for numpy arrays and scalars, tuples and anything else."""
    import numpy as np

    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    if isinstance(obj, tuple):
        return list(obj)
    return str(obj)


def write(path: str | Path, payload: Any, indent: int | None = None) -> Path:
    """Write ``payload`` as JSON (numpy values converted), return the path."""
    path = Path(path)
    path.write_text(json.dumps(payload, indent=indent, default=jsonable) + "\n")
    return path
