"""The one way scara-tpp writes a file: atomically, durably, with a predictable mode.

Every file the toolkit writes (result JSON, scenario JSON, HTML reports, set-point CSV, benchmark
tables) goes through :func:`write_atomic`, so a reader never sees a half-written file and a failed
run leaves an existing file as it was.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path

__all__ = ["NEW_FILE_MODE", "write_atomic"]

#: Permission bits of a newly created file (an existing file keeps its own).
NEW_FILE_MODE = 0o644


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
        If the directory does not exist or is not writable; nothing is left behind and an
        existing file is unchanged.
    """
    target = Path(path).absolute()
    payload = data.encode("utf-8") if isinstance(data, str) else data
    try:
        mode = stat.S_IMODE(target.stat().st_mode)
    except OSError:
        mode = NEW_FILE_MODE
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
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


def _sync_directory(directory: Path) -> None:
    """Flush a directory entry to disk where the platform allows it (POSIX)."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
