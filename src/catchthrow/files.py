"""Files that a crash never leaves half-written: write to a temporary name
in the same directory, sync, rename into place. The package's one atomic
write, at the bottom layer so that every layer (the design cache in
planning, run directories in runner, reports) uses the same one."""

from __future__ import annotations

import contextlib
import os
import shutil
import threading
from collections.abc import Iterator
from pathlib import Path


def fsync_dir(path: Path) -> None:
    """Make a directory entry (a new or renamed file) durable; best effort (not every FS allows it)."""
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _tmp_name(path: Path) -> Path:
    # Same directory (so the rename is atomic), hidden, unique per writer, and
    # keeping the suffix: matplotlib and numpy pick the format from it.
    return path.with_name(f".{path.stem}.{os.getpid()}.{threading.get_ident()}.tmp{path.suffix}")


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path to write `path` through: on a clean exit it is synced
    and renamed onto `path`; on an exception it is removed and `path` is left
    as it was. For writers that insist on a file name of their own
    (e.g. `write_replay_html`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_name(path)
    try:
        yield tmp
        _fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    fsync_dir(path.parent)


def atomic_write(path: str | Path, data: bytes | str) -> Path:
    """Write `data` (str: UTF-8) to `path` so that readers see the old file or the whole new one, never a part."""
    if isinstance(data, str):
        data = data.encode("utf-8")
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
    return Path(path)


@contextlib.contextmanager
def atomic_files_into(dest_dir: str | Path) -> Iterator[Path]:
    """A staging directory for writers that name their own files (e.g.
    `plots.trial_figures`): on a clean exit each file written there is
    renamed into `dest_dir`, so every file in `dest_dir` is whole."""
    dest_dir = Path(dest_dir)
    dest_dir.mkdir(parents=True, exist_ok=True)
    staging = dest_dir.with_name(f".{dest_dir.name}.{os.getpid()}.{threading.get_ident()}.staging")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    try:
        yield staging
        for f in sorted(staging.iterdir()):
            if f.is_file():
                _fsync_file(f)
                os.replace(f, dest_dir / f.name)
        fsync_dir(dest_dir)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


@contextlib.contextmanager
def exclusive_lock(path: str | Path) -> Iterator[None]:
    """Hold an exclusive advisory lock on `path` (created if missing) for the
    block, waiting for any other process that holds it: one computes what the
    others then read. The kernel drops the lock with its process, so a kill
    never leaves it held."""
    import fcntl  # POSIX only, as the package

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)
