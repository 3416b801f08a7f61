"""Files: JSON read with errors that name the file, every output written atomically, and output
paths checked before any simulation runs.

Every file the project writes (JSON, PNG, RRD) goes through :func:`atomic` (or :func:`write`,
:func:`write_text`): the content goes to a temporary file in the target's folder, which then
replaces the target with ``os.replace``. An interrupted or failed write leaves the previous
file as it was, never a truncated one. Inside :func:`batch` the replacements wait for the end
of the block and happen together (none if the block fails): a command's outputs then come
from one run, not a mix of two.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterator

_BATCH: contextvars.ContextVar[list[tuple[Path, Path]] | None] = contextvars.ContextVar(
    "sidestick_files_batch", default=None)


def read(path: str | Path, what: str) -> Any:
    """The parsed content of ``path``; ``what`` names the kind of file in the errors
    (``FileNotFoundError`` if it is missing, ``ValueError`` for anything else unreadable)."""
    path = Path(path)
    try:
        return json.loads(path.read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} file {path} does not exist") from None
    except IsADirectoryError:
        raise ValueError(f"{what} file {path} is a folder, expected a JSON file") from None
    except PermissionError:
        raise ValueError(f"{what} file {path} cannot be read (permission denied)") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{what} file {path} is not UTF-8 text (byte {exc.start}): "
                         f"expected JSON") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{what} file {path} is not valid JSON: {exc}") from None
    except RecursionError:
        raise ValueError(f"{what} file {path} is nested too deeply to be a {what}") from None
    except OSError as exc:
        raise ValueError(f"{what} file {path} cannot be read: {exc.strerror}") from None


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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def reserve(path: str | Path) -> Path:
    """A new empty temporary file beside ``path`` (same folder, same suffix), for
    :func:`finish` to move onto ``path``; it has the permissions a new file would get."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.",
                               suffix=f".tmp{path.suffix}")
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())
    return Path(tmp)


def finish(tmp: Path, path: str | Path) -> None:
    """Move the finished ``tmp`` onto ``path`` (at the end of the :func:`batch` if one is
    open)."""
    pending = _BATCH.get()
    if pending is None:
        os.replace(tmp, path)
    else:
        pending.append((Path(tmp), Path(path)))


def discard(tmp: Path) -> None:
    """Remove an unfinished temporary file (the target stays as it was)."""
    Path(tmp).unlink(missing_ok=True)


@contextlib.contextmanager
def atomic(path: str | Path) -> Iterator[Path]:
    """``with atomic(path) as tmp:`` write ``tmp``; when the block ends normally ``tmp``
    replaces ``path``, if it raises (Ctrl-C included) ``tmp`` is removed."""
    tmp = reserve(path)
    try:
        yield tmp
    except OSError as exc:   # a full disk, say: name the file meant, not the temporary one
        discard(tmp)
        raise OSError(exc.errno, f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        discard(tmp)
        raise
    finish(tmp, path)


@contextlib.contextmanager
def batch() -> Iterator[None]:
    """Outputs written inside the block replace their targets together at its end; if the
    block raises, none does (their temporary files are removed)."""
    if _BATCH.get() is not None:   # nested: the outer batch decides
        yield
        return
    pending: list[tuple[Path, Path]] = []
    token = _BATCH.set(pending)
    try:
        yield
    except BaseException:
        for tmp, _ in pending:
            discard(tmp)
        raise
    finally:
        _BATCH.reset(token)
    for tmp, path in pending:
        os.replace(tmp, path)


def batched(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` run inside :func:`batch`: the files it writes replace their targets together
    when it returns, none if it raises (a command's outputs come from one run)."""
    @functools.wraps(fn)
    def run(*args: Any, **kwargs: Any) -> Any:
        with batch():
            return fn(*args, **kwargs)

    return run


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically, return the path."""
    path = Path(path)
    with atomic(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def write(path: str | Path, payload: Any, indent: int | None = None) -> Path:
    """Write ``payload`` as JSON (numpy values converted) atomically, return the path."""
    return write_text(path, json.dumps(payload, indent=indent, default=jsonable) + "\n")


def save_figure(fig: Any, path: str | Path, **savefig: Any) -> Path:
    """``fig.savefig`` (matplotlib) to ``path`` atomically, return the path."""
    path = Path(path)
    with atomic(path) as tmp:
        fig.savefig(tmp, **savefig)
    return path


class WriteLock:
    """An exclusive claim on an output path against every other writer, in this process or
    another (``flock`` on a hidden ``.NAME.lock`` beside it; the kernel drops it if the process
    dies, so a crash leaves no stale claim). :meth:`release` ends it."""

    def __init__(self, path: str | Path, what: str = "output"):
        import fcntl

        path = Path(path)
        self.file = path.with_name(f".{path.name}.lock")
        while True:
            fd = os.open(self.file, os.O_RDWR | os.O_CREAT, 0o666 & ~_umask())
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = os.read(fd, 32).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise FileExistsError(
                    f"{what} {path} is being written by process {owner}: give each writer "
                    f"its own file (e.g. a path with {{pid}} in it)") from None
            try:   # the file we locked may have been released and removed meanwhile
                same = os.fstat(fd).st_ino == os.stat(self.file).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self._fd: int | None = fd

    def release(self) -> None:
        if self._fd is not None:
            self.file.unlink(missing_ok=True)
            os.close(self._fd)
            self._fd = None


def check_writable(path: str | Path, what: str = "output") -> Path:
    """``path`` resolved, or a clear error if a file cannot be written there.

    Meant to run before any simulation: ``FileNotFoundError`` if the folder is missing (or
    is a file), ``IsADirectoryError`` if ``path`` is a folder, ``PermissionError`` if the
    folder or the existing file cannot be written (checked by creating and removing a probe
    file, since a permission check alone is always true for root).
    """
    path = Path(path).expanduser().resolve()
    parent = path.parent
    if not parent.is_dir():
        kind = "is a file, not a folder" if parent.exists() else "does not exist"
        raise FileNotFoundError(f"{what} {path}: folder {parent} {kind}")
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


def check_folder(path: str | Path, what: str = "output folder") -> Path:
    """``path`` as a folder that exists (made if missing) and can be written, or a clear
    error (``FileExistsError`` if it is a file)."""
    path = Path(path).expanduser()
    if path.exists() and not path.is_dir():
        raise FileExistsError(f"{what} {path}: is a file, expected a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PermissionError(f"{what} {path}: cannot be made ({exc.strerror})") from None
    check_writable(path / "probe", what)
    return path
