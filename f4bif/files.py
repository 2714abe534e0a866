"""Atomic file writes: write a temporary file beside the target, fsync it, then rename it over the target.

Every writer of f4bif (result files, schedule files, figures, REPORT.md) goes through `atomic_path`, so
a write that fails halfway, or a process that dies, leaves the old file byte for byte (a hard kill can
leave a hidden `.<name>.*` temporary file, never a truncated target).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp") -> Iterator[str]:
    """A temporary path in the folder of `path` (created if missing) to write to in the `with` body.

    When the body returns, the temporary file is fsynced and renamed over `path` (`os.replace`, atomic
    on one file system), then the folder is fsynced. When the body raises (any exception, including
    KeyboardInterrupt), the temporary file is removed and the exception propagates; `path` is untouched.
    The temporary file exists (empty) when the body starts; a writer that must create the file itself
    may remove it first. `suffix` ends the temporary name (writers that pick a format from the name,
    such as matplotlib's `savefig`, need the target's suffix).
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(path)}.", suffix=suffix)
    os.close(fd)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    _fsync_folder(folder)


def write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> str:
    """Write `text` to `path` atomically (`atomic_path`); returns the path as a string."""
    path = os.fspath(path)
    with atomic_path(path) as tmp, open(tmp, "w", encoding=encoding) as fh:
        fh.write(text)
    return path


def _fsync_folder(folder: str) -> None:
    """Make the rename durable; silently skipped where folders cannot be opened (some file systems)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
