"""The version stamp written into every file the project produces."""

from __future__ import annotations

import subprocess
from pathlib import Path

__version__ = "0.1.0"


def code_version() -> str:
    """Package version, with the git commit when run from a checkout (``+dirty`` when tracked
    files differ from it)."""
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], capture_output=True, text=True, timeout=5,
                              cwd=Path(__file__).parent).stdout.strip()

    try:
        rev = git("rev-parse", "--short", "HEAD")
        if rev and git("status", "--porcelain", "--untracked-files=no"):
            rev += "+dirty"
    except (OSError, subprocess.SubprocessError):
        rev = ""
    return f"sidestick_env {__version__}" + (f" (git {rev})" if rev else "")
