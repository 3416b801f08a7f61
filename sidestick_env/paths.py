"""Where the packaged data live: ``assets/`` beside the package in a checkout, inside it when
installed from a wheel."""

from __future__ import annotations

from pathlib import Path

_HERE = Path(__file__).resolve().parent
ASSETS = _HERE / "assets" if (_HERE / "assets").is_dir() else _HERE.parent / "assets"
MJCF = ASSETS / "sidestick.xml"
TORQUE_MAP = ASSETS / "torque_map.json"
REFERENCE_DESIGN = ASSETS / "designs" / "reference.json"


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
