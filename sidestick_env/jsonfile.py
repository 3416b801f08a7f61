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
