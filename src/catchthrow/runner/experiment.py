"""The paper's experiment: N seeded trials in worker processes, crash-safe.

`run_experiment(scenario, trials=150, base_seed=300, out_dir=...)` runs seeds
base_seed … base_seed + trials − 1 and appends one JSON record per line to
`out_dir/trials.jsonl` as each trial finishes (completion order), next to the
fully resolved `out_dir/scenario.yaml`.

Crash safety (SPEC §6–§7):
* only this (parent) process writes `trials.jsonl`; each line goes out whole
  in one `os.write` on an `O_APPEND` descriptor, followed by `os.fsync`, so a
  kill at any instant leaves at most one torn *last* line;
* on start, a torn or unparsable tail is truncated away and the seeds already
  recorded are skipped (resume; a seed is never recorded twice);
* a trial that raises is recorded as `failure.reason = "sim_error"` and the
  batch goes on; a worker process that dies (e.g. a crash inside Drake) is
  found by re-running the affected seeds one at a time, and the seed that
  kills its worker alone is recorded as `sim_error` too.

Workers are `spawn`ed (Drake is not fork-safe once it has started threads);
each one rebuilds the scenario from the YAML text written next to the
results, so a worker sees exactly what `scenario.yaml` says. Same scenario +
seed ⇒ same record on any worker count (wall-clock fields aside).
"""

from __future__ import annotations

import contextlib
import dataclasses as dc
import fcntl
import json
import math
import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np
import yaml

from catchthrow.config import Scenario, dump_scenario, load_scenario, scenario_from_yaml, validate

TRIALS_FILE = "trials.jsonl"
SCENARIO_FILE = "scenario.yaml"
LOCK_FILE = ".experiment.lock"
TRIALS_DIR = "trials"  # per-trial files: trials/seed_000300/trace.npz
WALL_CLOCK_FIELDS = ("transition_latency_s", "wall_time_s", "perception_frame_wall_ms_p50")

# The multiprocessing start method: never "fork" (Drake is not fork-safe).
_MP_CONTEXT = "spawn"


class ExperimentError(RuntimeError):
    """A run directory that cannot be used as asked (one clear line)."""


@dc.dataclass
class ExperimentSummary:
    """What a call to `run_experiment` left in `out_dir`.

    Counts are over the requested seeds only (records of other seeds already
    in the file are kept but not counted).
    """

    out_dir: Path
    scenario: str
    base_seed: int
    trials: int
    n_done: int  # requested seeds with a record in trials.jsonl
    n_new: int  # of those, run by this call
    n_resumed: int  # of those, found already done at start
    n_success: int
    n_caught: int
    n_sim_error: int
    failures: dict[str, int]
    wall_time_s: float
    interrupted: bool = False

    @property
    def complete(self) -> bool:
        return self.n_done == self.trials

    def __str__(self) -> str:
        fail = ", ".join(f"{k} {v}" for k, v in sorted(self.failures.items())) or "none"
        state = "interrupted" if self.interrupted else ("complete" if self.complete else "incomplete")
        return (
            f"{self.scenario}: {self.n_done}/{self.trials} trials ({state}; {self.n_new} run now, "
            f"{self.n_resumed} resumed), success {self.n_success}, caught {self.n_caught}; "
            f"failures: {fail}; {self.wall_time_s:.1f} s -> {self.out_dir / TRIALS_FILE}"
        )


class ExperimentInterrupted(KeyboardInterrupt):
    """Ctrl-C during `run_experiment`; `.summary` says what was saved (a re-run resumes)."""

    def __init__(self, summary: ExperimentSummary):
        super().__init__(str(summary))
        self.summary = summary


# ---------------------------------------------------------------------------
# JSON lines: reading, recovery, writing.


def _jsonable(x):
    """Plain JSON types; NaN/±inf become null (JSON has no NaN)."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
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
    """One record as one newline-terminated JSON line."""
    text = json.dumps(_jsonable(record), allow_nan=False, separators=(",", ":"))
    return (text + "\n").encode("utf-8")


def _parse_lines(data: bytes, path: Path) -> tuple[list[dict], int]:
    """Records and the byte length of the valid prefix of a trials.jsonl.

    Only a bad *tail* is tolerated (a torn or garbled last line after a
    crash); a bad line followed by good ones is corruption and is refused.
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
            raise ExperimentError(
                f"{path}: line {bad_line} is not a valid record but later lines are; "
                "the file is corrupt (move it away to start afresh)"
            )
        else:
            records.append(rec)
        offset = end
    valid = len(data) if bad_at is None else bad_at
    return records, min(valid, len(data))


def read_records(path: str | Path) -> list[dict]:
    """All valid records of a trials.jsonl in file order (torn tail ignored, file untouched)."""
    path = Path(path)
    if not path.exists():
        return []
    records, _ = _parse_lines(path.read_bytes(), path)
    return records


def load_records(out_dir: str | Path) -> list[dict]:
    """The records of a run directory, one per seed (the first if repeated), sorted by seed."""
    out_dir = Path(out_dir)
    path = out_dir / TRIALS_FILE if out_dir.is_dir() or not out_dir.suffix else out_dir
    by_seed: dict[int, dict] = {}
    for rec in read_records(path):
        by_seed.setdefault(rec["seed"], rec)
    return [by_seed[s] for s in sorted(by_seed)]


def _recover(path: Path) -> list[dict]:
    """Truncate a torn tail away (durably) and return the records kept."""
    if not path.exists():
        return []
    data = path.read_bytes()
    records, valid = _parse_lines(data, path)
    if valid < len(data):
        fd = os.open(path, os.O_WRONLY)
        try:
            os.ftruncate(fd, valid)
            os.fsync(fd)
        finally:
            os.close(fd)
    return records


class _JsonlAppender:
    """Appends whole lines: one os.write per line on an O_APPEND fd, then fsync."""

    def __init__(self, path: Path):
        existed = path.exists()
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        if not existed:
            _fsync_dir(path.parent)

    def append(self, line: bytes) -> None:
        assert line.endswith(b"\n") and line.count(b"\n") == 1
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


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


@contextlib.contextmanager
def _exclusive(out_dir: Path):
    """One experiment per run directory at a time (the lock dies with the process)."""
    fd = os.open(out_dir / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ExperimentError(f"{out_dir}: another experiment is writing to this directory") from None
        yield
    finally:
        os.close(fd)


def _prepare_scenario_file(out_dir: Path, yaml_text: str) -> None:
    path = out_dir / SCENARIO_FILE
    if path.exists():
        existing = path.read_text()
        if yaml.safe_load(existing) != yaml.safe_load(yaml_text):
            old, new = yaml.safe_load(existing) or {}, yaml.safe_load(yaml_text) or {}
            diff = ", ".join(_diff_keys(old, new)) or "formatting"
            raise ExperimentError(
                f"{path} holds a different scenario (differs in: {diff}); use another out_dir rather than mixing runs"
            )
        return
    if (out_dir / TRIALS_FILE).exists() and (out_dir / TRIALS_FILE).stat().st_size > 0:
        raise ExperimentError(
            f"{out_dir / TRIALS_FILE} exists without {SCENARIO_FILE}; "
            "cannot tell which scenario it holds (use another out_dir)"
        )
    _write_atomic(path, yaml_text.encode("utf-8"))


def _diff_keys(a, b, prefix: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            out += _diff_keys(a.get(k), b.get(k), f"{prefix}{k}.")
        return out
    return [] if a == b else [prefix.rstrip(".")]


# ---------------------------------------------------------------------------
# Worker side. The state is per worker process: set once by the initializer.

_WORKER: dict = {}


def _init_worker(scenario_yaml: str, trial_fn: Callable | None, out_dir: str | None, in_pool: bool) -> None:
    if in_pool:
        # Ctrl-C is the parent's business: it cancels and stops the pool.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER.clear()
    _WORKER.update(
        scenario=scenario_from_yaml(scenario_yaml),
        trial_fn=trial_fn,
        out_dir=None if out_dir is None else Path(out_dir),
    )


def _trial_fn() -> Callable:
    fn = _WORKER["trial_fn"]
    if fn is None:
        # Imported here, inside the worker: the simulation stack stays out of
        # the parent, and tests can run without it.
        from catchthrow.sim.trial import run_trial

        fn = _WORKER["trial_fn"] = run_trial
    return fn


def trace_relpath(seed: int) -> str:
    """Where a trial's trace goes, relative to the run directory."""
    return f"{TRIALS_DIR}/seed_{seed:06d}/trace.npz"


def _save_trace(out_dir: Path, seed: int, trace: dict) -> str:
    rel = trace_relpath(seed)
    path = out_dir / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".trace.{os.getpid()}.tmp.npz")
    np.savez_compressed(tmp, **{k: np.asarray(v) for k, v in trace.items()})
    os.replace(tmp, path)
    return rel


def sim_error_record(scenario: Scenario, seed: int, message: str, wall_time_s: float | None = None) -> dict:
    """The record of a trial that raised or whose worker died (SPEC §5 fields, nulls)."""
    launch = None
    with contextlib.suppress(Exception):
        from catchthrow.config.launcher import draw_launch

        launch = draw_launch(scenario, seed).to_dict()
    return {
        "seed": int(seed),
        "scenario": scenario.name,
        "planner": scenario.throw.planner,
        "order": scenario.throw.order,
        "mode": scenario.simulation.fidelity,
        "perception": scenario.perception.mode,
        "launch": launch,
        "fsm": [],
        "caught": False,
        "t_c_s": None,
        "q_c": None,
        "qd_c": None,
        "transition_latency_s": None,
        "release": None,
        "landing": None,
        "target_m": scenario.target_position_m().tolist(),
        "landing_error_m": None,
        "success": False,
        "failure": {"reason": "sim_error", "message": message},
        "phases": [],
        "phase_durations_s": {},
        "cycle_time_s": None,
        "c1_joint_velocity_jump": None,
        "peak_ee_accel_mps2": None,
        "gamma": None,
        "max_joint_speed_ratio": None,
        "max_torque_ratio": None,
        "trace_path": None,
        "wall_time_s": wall_time_s,
    }


def _exception_message(exc: BaseException) -> str:
    """`Type: message (at file:line in function)` — no addresses, stable across runs."""
    msg = f"{type(exc).__name__}: {exc}".strip()
    frames = traceback.extract_tb(exc.__traceback__)
    if frames:
        f = frames[-1]
        msg += f" (at {Path(f.filename).name}:{f.lineno} in {f.name})"
    return msg


def _run_seed(seed: int) -> tuple[int, bytes, bool]:
    """One trial in this worker → (seed, JSON line, is_sim_error). Never raises for a trial error."""
    scenario: Scenario = _WORKER["scenario"]
    t0 = time.perf_counter()
    try:
        result = _trial_fn()(scenario, seed)
        if isinstance(result, dict):
            record, trace = dict(result), None
        else:
            record, trace = dict(result.record), getattr(result, "trace", None)
        if record.get("seed") != seed:
            raise ValueError(f"trial for seed {seed} returned a record for seed {record.get('seed')!r}")
        record.setdefault("wall_time_s", time.perf_counter() - t0)
        out_dir = _WORKER["out_dir"]
        if trace is not None and out_dir is not None:
            record["trace_path"] = _save_trace(out_dir, seed, trace)
        elif "trace_path" in record:
            record["trace_path"] = None
        line = record_line(record)
        failed = (record.get("failure") or {}).get("reason") == "sim_error"
    except Exception as exc:  # noqa: BLE001 — any trial error becomes a sim_error record
        record = sim_error_record(scenario, seed, _exception_message(exc), time.perf_counter() - t0)
        line, failed = record_line(record), True
    return seed, line, failed


# ---------------------------------------------------------------------------
# Parent side.


class _Progress:
    """rich.progress bar (done / failed / ETA), or nothing."""

    def __init__(self, enabled: bool, total: int, done: int, ok: int, failed: int, label: str):
        self._bar = None
        self.ok, self.failed = ok, failed
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._bar = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("[green]{task.fields[ok]} ok[/] [red]{task.fields[failed]} failed[/]"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=Console(stderr=True),
            transient=False,
        )
        self._task = self._bar.add_task(label, total=total, completed=done, ok=ok, failed=failed)
        self._bar.start()

    def advance(self, success: bool) -> None:
        if success:
            self.ok += 1
        else:
            self.failed += 1
        if self._bar is not None:
            self._bar.update(self._task, advance=1, ok=self.ok, failed=self.failed)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()


@contextlib.contextmanager
def _interruptible():
    """SIGINT raises KeyboardInterrupt here even if this process inherited it
    ignored (a shell starts background jobs with SIGINT ignored, and Python
    then keeps it so): `kill -INT` stops a backgrounded run cleanly too."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _pool(n: int, init_args: tuple) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(
        max_workers=n,
        mp_context=multiprocessing.get_context(_MP_CONTEXT),
        initializer=_init_worker,
        initargs=(*init_args, True),
    )


def _stop_pool(executor: ProcessPoolExecutor) -> None:
    """Cancel what has not started and stop the workers we started (by process object)."""
    processes = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in processes:
        with contextlib.suppress(Exception):
            p.join(timeout=5.0)


def _run_pooled(seeds: list[int], n_workers: int, init_args: tuple, on_done: Callable, scenario: Scenario) -> None:
    """Run seeds on a pool, at most n_workers in flight, calling on_done(seed, line, failed)."""
    queue = list(seeds)
    while queue:
        broken: list[int] = []
        executor = _pool(min(n_workers, len(queue)), init_args)
        try:
            in_flight: dict[Future, int] = {}
            while queue or in_flight:
                while queue and len(in_flight) < n_workers and not broken:
                    seed = queue.pop(0)
                    try:
                        in_flight[executor.submit(_run_seed, seed)] = seed
                    except BrokenProcessPool:
                        broken.append(seed)
                if not in_flight:
                    break
                done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=lambda f: in_flight[f]):
                    seed = in_flight.pop(fut)
                    try:
                        on_done(*fut.result())
                    except BrokenProcessPool:
                        broken.append(seed)
                    except Exception as exc:  # noqa: BLE001 — e.g. a result that did not unpickle
                        on_done(seed, record_line(sim_error_record(scenario, seed, _exception_message(exc))), True)
        except BaseException:
            _stop_pool(executor)
            raise
        else:
            if broken:
                _stop_pool(executor)
            else:
                executor.shutdown(wait=True)
        # A worker died: which seed did it? Re-run the affected seeds one at a
        # time on a one-worker pool (a new one after each death).
        solo = None
        try:
            for seed in sorted(broken):
                solo = solo or _pool(1, init_args)
                try:
                    result = solo.submit(_run_seed, seed).result()
                except BrokenProcessPool:
                    msg = "worker process died while running this trial (crash in the simulator?)"
                    result = (seed, record_line(sim_error_record(scenario, seed, msg)), True)
                    _stop_pool(solo)
                    solo = None
                on_done(*result)
        except BaseException:
            if solo is not None:
                _stop_pool(solo)
            raise
        if solo is not None:
            solo.shutdown(wait=True)


def _run_inline(seeds: Iterable[int], init_args: tuple, on_done: Callable) -> None:
    _init_worker(*init_args, False)
    for seed in seeds:
        on_done(*_run_seed(seed))


def run_experiment(
    scenario: Scenario | str,
    *,
    trials: int = 150,
    base_seed: int = 300,
    workers: int | None = None,
    out_dir: str | Path,
    trial_fn: Callable | None = None,
    progress: bool = True,
    save_traces: bool = True,
) -> ExperimentSummary:
    """Run (or resume) seeds base_seed … base_seed + trials − 1 into out_dir.

    Args:
        scenario: a Scenario, or the name of a shipped one.
        trials: number of seeds.
        base_seed: the first seed.
        workers: worker processes (None: all cores; 0: run in this process,
            for debugging).
        out_dir: run directory (created); holds scenario.yaml, trials.jsonl
            and, with save_traces, trials/seed_NNNNNN/trace.npz.
        trial_fn: `fn(scenario, seed)` returning an object with `.record`
            (and optionally `.trace`) or a record dict; default
            `catchthrow.sim.trial.run_trial`. Must be picklable (module level).
        progress: show a rich progress bar on stderr.
        save_traces: write each trial's trace next to the results.

    Raises:
        ScenarioError: a value out of range (nothing is written).
        ExperimentError: out_dir holds another scenario, a corrupt
            trials.jsonl, or another experiment is writing to it.
        ExperimentInterrupted: on Ctrl-C, after stopping the workers;
            trials.jsonl stays valid and a re-run resumes.
    """
    if isinstance(scenario, str):
        scenario = load_scenario(scenario_name=scenario)
    # Ranges only: whether to refuse an unreachable target is the loader's call.
    validate(scenario, check_reach=False)  # ScenarioError before anything is written
    if trials < 0:
        raise ExperimentError(f"trials: {trials} is out of range (allowed: ≥ 0)")
    if workers is not None and workers < 0:
        raise ExperimentError(f"workers: {workers} is out of range (allowed: ≥ 0, or None for all cores)")
    t_start = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    yaml_text = dump_scenario(scenario)
    seeds = list(range(base_seed, base_seed + trials))
    wanted = set(seeds)

    with _exclusive(out_dir), _interruptible():
        _prepare_scenario_file(out_dir, yaml_text)
        path = out_dir / TRIALS_FILE
        existing = {}
        for rec in _recover(path):
            existing.setdefault(rec["seed"], rec)
        resumed = {s: r for s, r in existing.items() if s in wanted}
        todo = [s for s in seeds if s not in existing]

        new: dict[int, dict] = {}
        ok0 = sum(1 for r in resumed.values() if r.get("success"))
        bar = _Progress(progress, len(seeds), len(resumed), ok0, len(resumed) - ok0, scenario.name)
        appender = _JsonlAppender(path)

        def on_done(seed: int, line: bytes, _failed: bool) -> None:
            if seed in new or seed in existing:  # never twice (cannot happen; be sure)
                return
            appender.append(line)
            rec = json.loads(line)
            new[seed] = rec
            bar.advance(bool(rec.get("success")))

        init_args = (yaml_text, trial_fn, str(out_dir) if save_traces else None)
        n_workers = (os.cpu_count() or 1) if workers is None else workers
        interrupted = False
        try:
            if todo:
                if n_workers == 0:
                    _run_inline(todo, init_args, on_done)
                else:
                    _run_pooled(todo, n_workers, init_args, on_done, scenario)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            appender.close()
            bar.close()

    done = {**resumed, **new}
    failures = Counter((r.get("failure") or {}).get("reason", "unknown") for r in done.values() if r.get("failure"))
    summary = ExperimentSummary(
        out_dir=out_dir,
        scenario=scenario.name,
        base_seed=base_seed,
        trials=trials,
        n_done=len(done),
        n_new=len(new),
        n_resumed=len(resumed),
        n_success=sum(1 for r in done.values() if r.get("success")),
        n_caught=sum(1 for r in done.values() if r.get("caught")),
        n_sim_error=failures.get("sim_error", 0),
        failures=dict(failures),
        wall_time_s=time.perf_counter() - t_start,
        interrupted=interrupted,
    )
    if interrupted:
        raise ExperimentInterrupted(summary)
    return summary


def strip_wall_clock(record: dict) -> dict:
    """A record without its wall-clock fields (what determinism compares)."""
    return {k: v for k, v in record.items() if k not in WALL_CLOCK_FIELDS}
