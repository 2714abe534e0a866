"""Files: atomic writes with a lock beside the target, and bounded reading of text and YAML input.

Every writer of f4bif (result files, schedule files, figures, REPORT.md) goes through `atomic_path`, so
a write that fails halfway, or a process that dies, leaves the old file byte for byte (a hard kill can
leave a hidden `.<name>.<pid>.*` temporary file, never a truncated target; the next write of the same
target removes it). While a target is written, a lock file `.<name>.lock` beside it holds the writer's
process id (`output_lock`); a second writer is refused with `OutputLocked`, a lock left by a dead
process is taken over.

Input files are read with limits (`read_text`, `load_yaml`): a size limit, a UTF-8 check, and for YAML a
limit on the items of one collection, on the nesting depth and on the nodes after alias expansion
("billion laughs"); breaking one raises `DataError` naming the file.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import stat
import tempfile
import threading
from collections.abc import Iterator
from typing import Any

import yaml

from f4bif.errors import DataError

MAX_INPUT_BYTES = 1_000_000        # a case file, aircraft.yaml, a table or schedule file
MAX_ITEMS = 10_000                 # items of one YAML sequence or mapping
MAX_DEPTH = 50                     # nesting depth of a YAML document
MAX_NODES = 100_000                # YAML nodes after expanding every alias


class OutputLocked(OSError):
    """Another running process is writing the same output file."""


# ---------------------------------------------------------------- locks
_held: dict[str, int] = {}          # lock file -> depth, for the locks this process holds


def _lock_name(path: str) -> str:
    path = os.path.abspath(path)
    return os.path.join(os.path.dirname(path), f".{os.path.basename(path)}.lock")


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _lock_owner(lock: str) -> int | None:
    try:
        with open(lock, encoding="ascii", errors="replace") as fh:
            return int(fh.read().strip() or "0")
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return 0


def lock_holder(path: str | os.PathLike) -> int | None:
    """The id of another live process holding the lock of `path`, or None."""
    owner = _lock_owner(_lock_name(os.fspath(path)))
    if owner is None or owner == os.getpid() or not _alive(owner):
        return None
    return owner


@contextlib.contextmanager
def output_lock(path: str | os.PathLike) -> Iterator[str]:
    """Hold the lock `.<name>.lock` beside `path` (created with O_EXCL, holding this process id) for the
    `with` body; reentrant within a process. A lock whose process is gone is removed and taken; a live
    one raises `OutputLocked`. Where the folder of `path` does not exist yet, nothing is locked (a run
    creates no folder before it writes; `atomic_path` creates it, then locks)."""
    path = os.fspath(path)
    lock = _lock_name(path)
    if lock in _held:
        _held[lock] += 1
        try:
            yield lock
        finally:
            _held[lock] -= 1
        return
    if not os.path.isdir(os.path.dirname(lock)):
        yield lock
        return
    for _ in range(3):
        try:
            fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            owner = _lock_owner(lock)
            if owner is None:
                continue                           # released meanwhile: try again
            if owner == os.getpid() or not _alive(owner):
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(lock)                # stale: its writer died
                continue
            raise OutputLocked(f"{path}: is being written by another f4bif process (pid {owner}; "
                               f"lock file {lock})") from None
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{os.getpid()}\n")
        break
    else:
        raise OutputLocked(f"{path}: cannot take the lock file {lock}")
    _held[lock] = 1
    try:
        yield lock
    finally:
        del _held[lock]
        with contextlib.suppress(FileNotFoundError):
            os.unlink(lock)


# ---------------------------------------------------------------- atomic writes
def _new_mode(path: str) -> int:
    """The mode a replaced file keeps, or the umask's for a new file."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def clean_stale_temporaries(path: str | os.PathLike) -> list[str]:
    """Remove the temporary files `.<name>.<pid>.*` beside `path` left by processes that are gone."""
    path = os.path.abspath(os.fspath(path))
    folder, base = os.path.dirname(path), os.path.basename(path)
    pat = re.compile(re.escape(f".{base}.") + r"(\d+)\..+$")
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for n in names:
        m = pat.match(n)
        if m and int(m.group(1)) != os.getpid() and not _alive(int(m.group(1))):
            with contextlib.suppress(OSError):
                os.unlink(os.path.join(folder, n))
                removed.append(n)
    return removed


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back for the `with` body, then act on one that came (its previous handler
    is called, so Ctrl-C raises KeyboardInterrupt there). A writer such as h5py swallows a
    KeyboardInterrupt raised inside its C code ("Exception ignored ..."); with this the interrupt comes
    between two statements of Python, where the cleanup of `atomic_path` runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    sigs = (signal.SIGINT, signal.SIGTERM)
    old = {s: signal.signal(s, lambda signum, frame: caught.append(signum)) for s in sigs}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if caught:
        prev = old[caught[0]]
        if callable(prev):
            prev(caught[0], None)
        raise KeyboardInterrupt


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp") -> Iterator[str]:
    """A temporary path in the folder of `path` (created if missing) to write to in the `with` body.

    When the body returns, the temporary file is fsynced and renamed over `path` (`os.replace`, atomic
    on one file system), then the folder is fsynced. When the body raises (any exception, including
    KeyboardInterrupt), the temporary file is removed and the exception propagates; `path` is untouched.
    The temporary file exists (empty) when the body starts; a writer that must create the file itself
    may remove it first. `suffix` ends the temporary name (writers that pick a format from the name,
    such as matplotlib's `savefig`, need the target's suffix). The new file keeps the mode of the file
    it replaces (a new file gets the umask's). The target's lock (`output_lock`) is held meanwhile, and
    temporaries of dead writers of the same target are removed first.
    """
    path = os.fspath(path)
    if os.path.isdir(path):
        raise IsADirectoryError(21, "Is a directory", path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    with output_lock(path):
        clean_stale_temporaries(path)
        mode = _new_mode(path)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(path)}.{os.getpid()}.",
                                   suffix=suffix)
        try:
            os.fchmod(fd, mode)
        finally:
            os.close(fd)
        try:
            with deferred_signals():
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


# ---------------------------------------------------------------- bounded input
def read_text(path: str | os.PathLike, *, what: str = "file", limit: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of `path`, refused (`DataError` naming the file) past `limit` bytes or when it is not
    UTF-8 text. FileNotFoundError and other OS errors propagate."""
    path = os.fspath(path)
    with open(path, "rb") as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise DataError(f"{what} is larger than {limit:,} bytes; refused", file=path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise DataError(f"{what} is not UTF-8 text (byte {err.start})", file=path) from None


class BoundedComposer:
    """Mixin for a PyYAML loader: at most `MAX_ITEMS` items in one collection and `MAX_DEPTH` levels."""

    _depth = 0
    _keys: dict | None = None

    def compose_node(self, parent, index):  # noqa: D102 (PyYAML hook)
        # `index` is the item's position in a sequence, None for a mapping key (counted per mapping):
        # the limit is met while the collection is read, not after.
        if isinstance(index, int) and not isinstance(index, bool) and index >= MAX_ITEMS:
            self._too_many(parent)
        if index is None and isinstance(parent, yaml.MappingNode):
            if self._keys is None:
                self._keys = {}
            n = self._keys[id(parent)] = self._keys.get(id(parent), 0) + 1
            if n > MAX_ITEMS:
                self._too_many(parent)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise _LimitError(f"YAML nesting deeper than {MAX_DEPTH} levels (line {mark.line + 1})")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_sequence_node(self, anchor):  # noqa: D102
        node = super().compose_sequence_node(anchor)
        self._count(node)
        return node

    def compose_mapping_node(self, anchor):  # noqa: D102
        node = super().compose_mapping_node(anchor)
        self._count(node)
        return node

    @staticmethod
    def _count(node) -> None:
        if len(node.value) > MAX_ITEMS:
            BoundedComposer._too_many(node)

    @staticmethod
    def _too_many(node) -> None:
        raise _LimitError(f"a YAML collection with more than {MAX_ITEMS:,} items "
                          f"(line {node.start_mark.line + 1})")


class _LimitError(Exception):
    pass


if getattr(yaml, "__with_libyaml__", False):
    class BoundedLoader(BoundedComposer, yaml.composer.Composer, yaml.cyaml.CParser, yaml.constructor.SafeConstructor,
                        yaml.resolver.Resolver):
        """`yaml.SafeLoader` with the limits of `BoundedComposer`: libyaml's parser (events), composed in
        Python so that the limits hold while the document is read."""

        def __init__(self, stream):
            yaml.cyaml.CParser.__init__(self, stream)
            yaml.composer.Composer.__init__(self)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)

        def get_single_node(self):  # noqa: D102 (the Python composer, not libyaml's)
            return yaml.composer.Composer.get_single_node(self)
else:  # pragma: no cover - PyYAML without libyaml
    class BoundedLoader(BoundedComposer, yaml.SafeLoader):
        """`yaml.SafeLoader` with the limits of `BoundedComposer`."""


def expanded_size(node, limit: int = MAX_NODES) -> int:
    """Number of nodes of a composed YAML tree with every alias expanded; `_LimitError` past `limit` or
    for a recursive alias. Linear in the nodes as composed (sizes are memoised per node)."""
    sizes: dict[int, int] = {}
    active: set[int] = set()

    def size(n) -> int:
        k = id(n)
        if k in sizes:
            return sizes[k]
        if k in active:
            raise _LimitError("a recursive YAML alias")
        active.add(k)
        total = 1
        if isinstance(n, yaml.SequenceNode):
            for item in n.value:
                total += size(item)
                if total > limit:
                    break
        elif isinstance(n, yaml.MappingNode):
            for kn, vn in n.value:
                total += size(kn) + size(vn)
                if total > limit:
                    break
        active.discard(k)
        if total > limit:
            raise _LimitError(f"YAML aliases expand to more than {limit:,} nodes")
        sizes[k] = total
        return total

    return size(node)


def load_yaml(text: str, *, file: str | None = None, loader: type = BoundedLoader) -> tuple[Any, Any]:
    """(data, composed node) of one YAML document, within the limits (`DataError` naming `file`).

    `loader` must derive from `BoundedLoader` (a case file's loader adds its own resolvers). YAML syntax
    errors propagate as `yaml.YAMLError` for the caller to word."""
    if len(text) > MAX_INPUT_BYTES:
        raise DataError(f"YAML text is larger than {MAX_INPUT_BYTES:,} characters; refused", file=file)
    ld = loader(text)
    try:
        try:
            node = ld.get_single_node()
        except RecursionError:
            raise _LimitError(f"YAML nesting deeper than {MAX_DEPTH} levels") from None
        if node is None:
            return None, None
        expanded_size(node)
        data = ld.construct_document(node)
    except _LimitError as err:
        raise DataError(f"{err}; refused", file=file) from None
    finally:
        ld.dispose()
    return data, node
