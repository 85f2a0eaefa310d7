"""The design cache when several processes want the same missing design at
once (pytest-xdist workers, experiments side by side): the first computes
it, the others wait and read it."""

from __future__ import annotations

import multiprocessing
import time
from pathlib import Path

from catchthrow.config import Scenario
from catchthrow.planning import design


def _slow_compute(counter_dir: str):
    def compute():
        (Path(counter_dir) / f"computed_by_{multiprocessing.current_process().pid}").touch()
        time.sleep(0.5)
        return {"value": 42}

    return compute


def _want(path: str, counter_dir: str, results):
    value = design._cached(
        Path(path), Scenario(), True, _slow_compute(counter_dir), lambda v: v, lambda d: {"value": d["value"]}
    )
    results.put(value["value"])


def test_processes_that_want_the_same_missing_design_compute_it_once(tmp_path):
    path = tmp_path / "cache" / "throw_design_test.json"
    counters = tmp_path / "counters"
    counters.mkdir()
    ctx = multiprocessing.get_context("spawn")
    results = ctx.Queue()
    workers = [ctx.Process(target=_want, args=(str(path), str(counters), results)) for _ in range(3)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(timeout=60)
    assert [w.exitcode for w in workers] == [0, 0, 0]
    assert sorted(results.get(timeout=5) for _ in workers) == [42, 42, 42]
    assert len(list(counters.iterdir())) == 1  # one computed, two waited and read
    assert path.is_file()
