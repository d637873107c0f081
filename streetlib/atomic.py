"""Files that are either complete or absent: write under a temporary name beside the target, then rename.

A crash, a full disk or Ctrl-C while writing leaves the previous file (or none)
and a hidden ``.NAME.*.tmp*`` leftover, never a half-written file under the real
name that looks complete. ``os.replace`` is atomic on one filesystem, which the
temporary name beside the target guarantees. Every writer of the package goes
through :func:`atomic_path`, so a full disk is one :class:`StreetlibError` naming
the file, whichever library was writing it.

:func:`locked` keeps two processes from writing one directory at once (a dataset,
a run directory, a download cache).
"""

from __future__ import annotations

import errno
import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from streetlib.errors import StreetlibError

#: errno values that mean the disk (or the quota) is full
_FULL = (errno.ENOSPC, errno.EDQUOT)


def _disk_full(error: BaseException) -> bool:
    # GDAL, torch and matplotlib wrap the OSError in their own exceptions; some keep only its text
    for e in (error, error.__cause__, error.__context__):
        if isinstance(e, OSError) and e.errno in _FULL:
            return True
    return "No space left on device" in str(error) or "Disk quota exceeded" in str(error)


#: below this many free bytes, a writer's failure is taken for a full disk whatever it says
NEARLY_FULL_BYTES = 1 << 20


def _free_bytes(where: Path) -> int | None:
    folder = where if where.is_dir() else where.parent
    try:
        stat = os.statvfs(folder)
    except OSError:
        return None
    return stat.f_bavail * stat.f_frsize


@contextmanager
def _full_disk_in_one_line(where: Path) -> Iterator[None]:
    try:
        yield
    except Exception as error:
        # some writers (GDAL's shapefile driver: "Cannot write feature") never say why they failed
        full = _disk_full(error)
        free = None if full else _free_bytes(where)
        if not full and (free is None or free >= NEARLY_FULL_BYTES):
            raise
        said = "" if free is None else f" ({free // 1024} KiB free; the writer said: {str(error).splitlines()[0]})"
        raise StreetlibError(f"no space left on the device to write {where}{said}; free some space or write "
                             "elsewhere (nothing was written under the final name)") from None


@contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """A temporary path beside ``target`` to write to; renamed onto ``target`` when the block succeeds.

    The temporary name ends in the target's suffix, so writers that pick a format from
    the extension (GDAL, matplotlib, torch) see the right one. Parent folders are created.
    On an exception the temporary file is removed and the target is left as it was.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "table.csv"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("a,b\\n1,2\\n")
    >>> target.read_text()
    'a,b\\n1,2\\n'
    """
    target = Path(target)
    tmp = None
    try:
        with _full_disk_in_one_line(target):
            target.parent.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}", dir=target.parent)
            os.close(fd)
            tmp = Path(name)
            tmp.unlink()  # most writers want to create the file themselves
            yield tmp
            os.replace(tmp, target)
    finally:
        if tmp is not None:
            tmp.unlink(missing_ok=True)


@contextmanager
def atomic_folder(parent: str | Path) -> Iterator[Path]:
    """A temporary folder inside ``parent`` for a set of files written together (a Shapefile's parts);
    when the block succeeds each file is renamed into ``parent``, complete, and the folder removed.

    A writer that must name its own files (GDAL's Shapefile driver writes ``.shp``, ``.shx``,
    ``.dbf``, ``.prj`` beside the name it is given) writes there; a full disk is one
    :class:`StreetlibError` as in :func:`atomic_path`.
    """
    parent = Path(parent)
    folder = None
    try:
        with _full_disk_in_one_line(parent):
            parent.mkdir(parents=True, exist_ok=True)
            folder = Path(tempfile.mkdtemp(prefix=".", suffix=".tmp", dir=parent))
            yield folder
            for part in sorted(folder.iterdir()):
                os.replace(part, parent / part.name)
    finally:
        if folder is not None:
            for leftover in folder.iterdir():
                leftover.unlink()
            folder.rmdir()


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json_atomic(path: str | Path, data: Any) -> None:
    """Write ``data`` as indented JSON to ``path`` atomically."""
    write_text_atomic(path, json.dumps(data, indent=1, sort_keys=False) + "\n")


@contextmanager
def locked(folder: str | Path, *, what: str, wait: bool = False) -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` (its ``.lock`` file) for the block.

    Parameters
    ----------
    folder : the directory a process is about to write (created if missing)
    what : what holds it, for the message (``"data build"``, ``"training"``)
    wait : wait for the other holder to finish (a download cache); ``False``: refuse at once with a
        :class:`StreetlibError` naming the folder and the other process's pid

    The lock is ``flock`` on an open file: the kernel releases it when its holder ends, even
    by SIGKILL, so a killed run never leaves a stale lock. Without ``fcntl`` (not POSIX) the
    block runs unlocked.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock, writes are still atomic
        yield
        return
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            raise StreetlibError(f"{folder} is in use by another {what} (pid {holder}); wait for it to finish "
                                 "or use another directory") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock
