"""Every file tgolc writes goes through here (schedules `-o`, `--emit-model`, `--gantt`, `tgolc plot`,
benchmark results).

`check_target` refuses, before any work, a target that cannot be written: an existing file without
--force, a directory, a missing or unwritable directory, the program itself. `write_text` and
`atomic_path` then write to a temporary file in the target's directory, flush it to disk and rename
it onto the target, so a kill, a full disk or a crash never leaves a torn or empty file where a good
one was; without --force the rename refuses a file that appeared meanwhile. An OSError while writing
becomes an `OutputError` (exit 2) or, for a full disk, a `ResourceError` (exit 1).
"""
from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from tgolc.compiler.errors import OutputError, ResourceError, TgolcError

_FULL = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}


def check_target(path: str | Path, force: bool, *, protect: tuple[str | Path, ...] = (), what: str = "output") -> Path:
    """The target as a Path, if it can be written; else OutputError naming why."""
    target = Path(path)
    for p in protect:
        if p is not None and target.resolve() == Path(p).resolve():
            raise OutputError(f"refusing to write the {what} over the program {p}")
    if target.is_dir():
        raise OutputError(f"{target} is a directory", hint="give a file name")
    if target.exists() and not force:
        raise OutputError(f"{target} exists; refusing to overwrite it", hint="choose another name or pass --force")
    parent = target.parent
    if not parent.exists():
        raise OutputError(f"cannot write {target}: the directory {parent} does not exist")
    if not parent.is_dir():
        raise OutputError(f"cannot write {target}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {target}: no permission to create files in {parent}")
    return target


def write_text(path: str | Path, text: str, force: bool) -> Path:
    """Write text (UTF-8) atomically to path."""
    with atomic_path(path, force, may_be_empty=True) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)
    return Path(path)


@contextlib.contextmanager
def atomic_path(path: str | Path, force: bool, may_be_empty: bool = False) -> Iterator[Path]:
    """A temporary file name beside `path`, with its suffix (writers that choose the format by the
    file's ending still can), for the caller to write; renamed onto `path` when the block ends
    without an exception, removed otherwise. Unless `may_be_empty`, a writer that leaves the file
    empty has failed (HiGHS and matplotlib can fail without raising)."""
    target = Path(path)
    try:
        fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=target.suffix or ".tmp")
        os.close(fd)
    except OSError as e:
        raise os_error(e, target) from None
    tmp = Path(name)
    try:
        yield tmp
        if not may_be_empty and tmp.stat().st_size == 0:
            raise OutputError(f"cannot write {target}: nothing was written")
        _sync(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        _commit(tmp, target, force)
    except OSError as e:
        raise os_error(e, target) from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def os_error(e: OSError, target: Path) -> TgolcError:
    """The user's or the machine's problem, said plainly: never an internal error."""
    if e.errno in _FULL:
        return ResourceError(f"cannot write {target}: {e.strerror or 'no space left on the device'}",
                             hint="free some disk space and run again")
    return OutputError(f"cannot write {target}: {e.strerror or e}")


def _commit(tmp: Path, target: Path, force: bool) -> None:
    if force:
        os.replace(tmp, target)
    else:
        try:
            os.link(tmp, target)  # fails if the target exists: no overwrite, even in a race
        except FileExistsError:
            raise OutputError(f"{target} exists; refusing to overwrite it",
                              hint="choose another name or pass --force") from None
        except OSError:  # a file system without hard links
            if target.exists():
                raise OutputError(f"{target} exists; refusing to overwrite it",
                                  hint="choose another name or pass --force") from None
            os.replace(tmp, target)
    _sync_dir(target.parent)


def _sync(path: Path) -> None:
    with open(path, "rb+") as fh:
        os.fsync(fh.fileno())


def _sync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return  # not every platform opens directories
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
