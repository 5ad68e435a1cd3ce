"""The one way scara-tpp writes a file: atomically, durably, with a predictable mode.

Every file the toolkit writes (result JSON, scenario JSON, HTML reports, set-point CSV, benchmark
tables) goes through :func:`write_atomic`, so a reader never sees a half-written file and a failed
run leaves an existing file as it was.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from pathlib import Path

__all__ = ["NEW_FILE_MODE", "not_regular", "write_atomic"]

#: Permission bits of a newly created file (an existing file keeps its own).
NEW_FILE_MODE = 0o644
#: Bytes a temporary name adds to the part of the target's it keeps: two dots, mkstemp's 8
#: random characters and ".tmp".
_TEMP_EXTRA = 2 + 8 + 4


def write_atomic(path: str | os.PathLike[str], data: str | bytes) -> Path:
    """Write ``data`` to ``path`` atomically: a temporary file beside it, then ``os.replace``.

    The data is flushed to disk (``fsync``) before the name points at it, and the directory entry
    afterwards. An existing file keeps its permission bits; a new one gets :data:`NEW_FILE_MODE`.

    Parameters
    ----------
    path : path-like
        Target file; its directory must exist.
    data : str or bytes
        Text is written as UTF-8.

    Returns
    -------
    Path
        The absolute path written.

    Raises
    ------
    OSError
        If the directory does not exist or is not writable, or ``path`` is a symbolic link, a
        directory, a FIFO or a device (:func:`not_regular`); nothing is left behind and an
        existing file is unchanged.
    """
    target = Path(path).absolute()
    payload = data.encode("utf-8") if isinstance(data, str) else data
    refusal = not_regular(target)
    if refusal is not None:
        raise OSError(errno.EINVAL, refusal, str(target))
    try:
        mode = stat.S_IMODE(target.lstat().st_mode)
    except OSError:
        mode = NEW_FILE_MODE
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=_temp_prefix(target), suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as out:
            out.write(payload)
            out.flush()
            os.fsync(out.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _sync_directory(target.parent)
    return target


def not_regular(target: str | os.PathLike[str]) -> str | None:
    """Why ``target`` may not be replaced by a written file, or None: it is a symbolic link
    (followed or replaced, a write would land elsewhere or destroy the link), a directory, or
    something else than a regular file (a FIFO, a device, a socket)."""
    try:
        mode = os.lstat(target).st_mode
    except FileNotFoundError:
        return None
    except OSError:
        return None  # not reachable: the write itself reports why
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISLNK(mode):
        what = "a symbolic link"
    elif stat.S_ISDIR(mode):
        what = "a directory"
    else:
        what = "not a regular file (a FIFO, a device or a socket)"
    return f"it is {what}; scara-tpp writes regular files only"


def _temp_prefix(target: Path) -> str:
    """``.NAME.`` for the temporary file beside ``target``, NAME cut (at a character) so that
    the temporary name fits wherever the target's name fits."""
    try:
        name_max = os.pathconf(target.parent, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    budget = max(0, name_max - _TEMP_EXTRA)
    kept = os.fsencode(target.name)[:budget].decode("utf-8", "ignore")  # whole characters
    return f".{kept}."


def _sync_directory(directory: Path) -> None:
    """Flush a directory entry to disk where the platform allows it (POSIX)."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
