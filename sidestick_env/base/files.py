"""Files: JSON read and written with errors that name the file, and output paths checked before
any simulation runs."""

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


def check_writable(path: str | Path, what: str = "output") -> Path:
    """``path`` resolved, or a clear error if a file cannot be written there.

    Meant to run before any simulation: ``FileNotFoundError`` if the folder is missing,
    ``IsADirectoryError`` if ``path`` is a folder, ``PermissionError`` if the folder or the
    existing file cannot be written (checked by creating and removing a probe file, since a
    permission check alone is always true for root).
    """
    import os
    import tempfile

    path = Path(path).expanduser().resolve()
    parent = path.parent
    if not parent.is_dir():
        raise FileNotFoundError(f"{what} {path}: folder {parent} does not exist")
    if path.is_dir():
        raise IsADirectoryError(f"{what} {path}: is a folder, expected a file name")
    try:
        with tempfile.NamedTemporaryFile(dir=parent, prefix=".probe-"):
            pass
    except OSError as exc:
        raise PermissionError(f"{what} {path}: folder {parent} is not writable "
                              f"({exc.strerror})") from None
    if path.exists() and not os.access(path, os.W_OK):
        raise PermissionError(f"{what} {path}: the existing file is not writable")
    return path
