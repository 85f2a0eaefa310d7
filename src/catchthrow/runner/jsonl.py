"""The JSON-lines store of trial records: encode, parse, repair a torn tail, append whole lines.

Crash safety rests on three rules, kept here in one place:
* a record is one line, written in one `os.write` on an `O_APPEND` descriptor
  and followed by `os.fsync`, so a kill at any instant leaves at most one torn
  *last* line;
* a reader ignores a torn or unparsable tail (the file is not touched);
* a writer that resumes first truncates that tail away (durably), so the next
  line it appends starts on a line boundary.

Only `catchthrow.runner.rundir.RunDir` opens a run's `trials.jsonl`; this
module knows nothing of run directories.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from catchthrow.files import fsync_dir


class CorruptJsonlError(ValueError):
    """A bad line followed by good ones: not a crash's torn tail, so never repaired silently."""


def jsonable(x):
    """Plain JSON types; NaN/±inf become null (JSON has no NaN)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    if x is None or isinstance(x, str):
        return x
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"record value of type {type(x).__name__} is not JSON-able: {x!r}")


def record_line(record: dict) -> bytes:
    """One record as one newline-terminated JSON line (strict JSON: no NaN)."""
    text = json.dumps(jsonable(record), allow_nan=False, separators=(",", ":"))
    return (text + "\n").encode("utf-8")


def parse_lines(data: bytes, path: Path) -> tuple[list[dict], int]:
    """Records and the byte length of the valid prefix of a trials.jsonl.

    Only a bad *tail* is tolerated (a torn or garbled last line after a
    crash); a bad line followed by good ones is corruption and is refused
    (CorruptJsonlError), since repairing it would silently drop records.
    """
    records: list[dict] = []
    offset = 0
    bad_at: int | None = None
    for number, raw in enumerate(data.split(b"\n"), start=1):
        end = offset + len(raw) + 1
        complete = end <= len(data)  # ends with a newline
        text = raw.strip(b"\x00 \t\r")
        if not text:
            offset = end
            continue
        try:
            rec = json.loads(text) if complete else None
        except (json.JSONDecodeError, UnicodeDecodeError):
            rec = None
        if not isinstance(rec, dict) or not isinstance(rec.get("seed"), int):
            if bad_at is None:
                bad_at, bad_line = offset, number
        elif bad_at is not None:
            raise CorruptJsonlError(
                f"{path}: line {bad_line} is not a valid record but later lines are; "
                "the file is corrupt (move it away to start afresh)"
            )
        else:
            records.append(rec)
        offset = end
    valid = len(data) if bad_at is None else bad_at
    return records, min(valid, len(data))


def read_jsonl(path: Path) -> list[dict]:
    """All valid records in file order; a torn tail is ignored and the file left untouched."""
    if not path.exists():
        return []
    records, _ = parse_lines(path.read_bytes(), path)
    return records


def recover_jsonl(path: Path) -> list[dict]:
    """Truncate a torn tail away (durably) and return the records kept.

    Needed before appending: a new line written after a torn one would be
    glued to it and both would be lost.
    """
    if not path.exists():
        return []
    data = path.read_bytes()
    records, valid = parse_lines(data, path)
    if valid < len(data):
        fd = os.open(path, os.O_WRONLY)
        try:
            os.ftruncate(fd, valid)
            os.fsync(fd)
        finally:
            os.close(fd)
    return records



class JsonlAppender:
    """Appends whole lines: one os.write per line on an O_APPEND fd, then fsync."""

    def __init__(self, path: Path):
        existed = path.exists()
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        if not existed:
            fsync_dir(path.parent)

    def append(self, line: bytes) -> None:
        if not (line.endswith(b"\n") and line.count(b"\n") == 1):
            raise ValueError("append takes exactly one newline-terminated line")
        n = os.write(self._fd, line)
        if n != len(line):  # not seen on regular files; finish the line rather than tear it
            view = memoryview(line)[n:]
            while view:
                view = view[os.write(self._fd, view) :]
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> JsonlAppender:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
