"""The experiment runner: crash-safe appends, resume, determinism, faults.

Trials here are fake and fast (`fake_trial` derives a SPEC §5-shaped record
from the seed alone), so the tests exercise the runner — process pool,
jsonl writing, torn-line recovery, resume, sim_error handling, SIGKILL and
Ctrl-C — and not the simulator. The fakes are module-level so that spawned
workers can unpickle them (they import this module by name).
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from catchthrow.config import dump_scenario, load_scenario, shipped_scenario_names, with_overrides
from catchthrow.runner import experiment, rundir, worker
from catchthrow.runner.experiment import (
    ExperimentError,
    load_records,
    read_records,
    run_experiment,
    strip_wall_clock,
)
from catchthrow.runner.pool import WorkerPool
from catchthrow.runner.rundir import RunDir, TrialDir, atomic_files_into, atomic_path, atomic_write

TESTS_DIR = Path(__file__).resolve().parent
SRC_DIR = Path(experiment.__file__).resolve().parents[1]
N = 12
BASE = 300


@dataclass
class FakeResult:
    record: dict
    trace: dict


def fake_trial(scenario, seed: int) -> FakeResult:
    """A deterministic record from (scenario, seed); wall-clock fields vary per call."""
    rng = random.Random(seed)
    caught = rng.random() < 0.85
    target = scenario.target_position_m().tolist()
    t_detect, t_c = 0.2, 0.2 + rng.uniform(0.45, 0.55)
    landing = None
    err = None
    release = None
    failure = None
    if caught:
        t_r = t_c + 0.25
        err = rng.uniform(0.0, 0.06)
        release = {"t_r_s": t_r, "q_r": [0.1] * 7, "qd_r": [0.2] * 7}
        landing = {"point_m": [target[0] + err, target[1], target[2] + 0.035], "t_s": t_r + 0.6}
        if err > scenario.target.tolerance_m:
            failure = {"reason": "landing_error", "message": f"{err * 1e3:.1f} mm"}
    else:
        failure = {"reason": "perception_latency", "message": "late"}
    phases = [{"name": "PRE_GRASP", "t_start_s": t_detect, "t_end_s": t_c}] if caught else []
    if caught:
        phases.append({"name": "THROW", "t_start_s": t_c, "t_end_s": t_c + 0.25})
    record = {
        "seed": seed,
        "scenario": scenario.name,
        "planner": scenario.throw.planner,
        "mode": scenario.simulation.fidelity,
        "perception": scenario.perception.mode,
        "launch": {"position_m": [3.8, 0.0, 1.0], "velocity_mps": [-6.0, rng.uniform(-1, 1), 2.5]},
        "fsm": [{"state": "PRE_GRASP", "t_s": t_detect}],
        "caught": caught,
        "t_c_s": t_c if caught else None,
        "q_c": np.full(7, 0.01 * seed) if caught else None,  # numpy: the runner converts
        "qd_c": [0.0] * 7 if caught else None,
        "transition_latency_s": time.perf_counter() % 1e-3,  # wall clock: differs per run
        "release": release,
        "landing": landing,
        "target_m": target,
        "landing_error_m": err,
        "success": caught and failure is None,
        "failure": failure,
        "phases": phases,
        "phase_durations_s": {p["name"]: p["t_end_s"] - p["t_start_s"] for p in phases},
        "cycle_time_s": (t_c + 0.25 - t_detect) if caught else None,
        "c1_joint_velocity_jump": 0.0,
        "peak_ee_accel_mps2": np.float64(rng.uniform(100, 3000)),
        "gamma": rng.uniform(0.2, 0.4) if caught else float("nan"),  # NaN → null
        "max_joint_speed_ratio": rng.uniform(0.5, 0.9),
        "max_torque_ratio": rng.uniform(0.1, 0.3),
        "wall_time_s": time.perf_counter(),
    }
    trace = {"t_s": np.arange(4) * 1e-3, "q_rad": np.full((4, 7), float(seed))}
    return FakeResult(record=record, trace=trace)


def slow_fake_trial(scenario, seed: int) -> FakeResult:
    time.sleep(0.4)  # slow enough that a signal always lands mid-run, even on a loaded machine
    return fake_trial(scenario, seed)


def raising_trial(scenario, seed: int) -> FakeResult:
    if seed == BASE + 3:
        raise RuntimeError("the integrator diverged")
    return fake_trial(scenario, seed)


def crashing_trial(scenario, seed: int) -> FakeResult:
    if seed == BASE + 5:
        os._exit(3)  # the worker dies as in a segfault inside the simulator
    return fake_trial(scenario, seed)


def render_threads_trial(scenario, seed: int) -> FakeResult:
    """A fake trial whose failure message is the worker's rasteriser thread setting."""
    result = fake_trial(scenario, seed)
    result.record["failure"] = {"reason": "perception_latency", "message": os.environ.get("LP_NUM_THREADS")}
    return result


@pytest.fixture(scope="module")
def reference(tmp_path_factory, scenario):
    """An uninterrupted run of N seeds with two workers."""
    out = tmp_path_factory.mktemp("reference")
    summary = run_experiment(
        scenario, trials=N, base_seed=BASE, workers=2, out_dir=out, trial_fn=fake_trial, progress=False
    )
    return out, summary


def _stripped(out_dir) -> list[dict]:
    return [strip_wall_clock(r) for r in load_records(out_dir)]


def _lines(path: Path) -> list[bytes]:
    return path.read_bytes().split(b"\n")


def _assert_valid_jsonl(out_dir: Path, n: int) -> list[dict]:
    data = (out_dir / "trials.jsonl").read_bytes()
    assert data.endswith(b"\n")
    records = [json.loads(line) for line in data.decode().splitlines()]
    seeds = [r["seed"] for r in records]
    assert sorted(seeds) == list(range(BASE, BASE + n)), seeds  # each seed exactly once
    return records


def test_uninterrupted_run_writes_scenario_records_and_traces(reference, scenario):
    out, summary = reference
    assert (out / "scenario.yaml").read_text() == dump_scenario(scenario)
    records = _assert_valid_jsonl(out, N)
    assert summary.n_done == summary.n_new == N and summary.n_resumed == 0 and summary.complete
    assert summary.n_success == sum(r["success"] for r in records)
    loaded = load_records(out)
    assert [r["seed"] for r in loaded] == list(range(BASE, BASE + N))
    for r in loaded:
        assert r["scenario"] == "default"
        if r["caught"]:
            assert r["q_c"] == pytest.approx([0.01 * r["seed"]] * 7)  # numpy array serialised
        else:
            assert r["gamma"] is None  # NaN → null: the file is strict JSON
        trace = np.load(out / r["trace_path"])
        assert np.all(trace["q_rad"] == r["seed"])


def test_workers_1_and_2_give_identical_records(reference, scenario, tmp_path):
    out2, _ = reference
    run_experiment(scenario, trials=N, base_seed=BASE, workers=1, out_dir=tmp_path, trial_fn=fake_trial, progress=False)
    one, two = _stripped(tmp_path), _stripped(out2)
    assert one == two
    # The wall-clock fields were really produced per run (they are what is stripped).
    assert [r["wall_time_s"] for r in load_records(tmp_path)] != [r["wall_time_s"] for r in load_records(out2)]


def test_resume_after_crash_with_torn_line(reference, scenario, tmp_path):
    ref_dir, _ = reference
    ref_lines = [line for line in _lines(ref_dir / "trials.jsonl") if line]
    # A "crashed" run: the scenario file, half the records (in completion
    # order, not seed order), then a torn partial line.
    (tmp_path / "scenario.yaml").write_text(dump_scenario(scenario))
    rng = random.Random(1)
    half = rng.sample(ref_lines, N // 2)
    torn = ref_lines[0] if ref_lines[0] not in half else [x for x in ref_lines if x not in half][0]
    (tmp_path / "trials.jsonl").write_bytes(b"\n".join(half) + b"\n" + torn[: len(torn) // 2])
    assert len(read_records(tmp_path / "trials.jsonl")) == N // 2  # reader ignores the torn tail

    summary = run_experiment(
        scenario, trials=N, base_seed=BASE, workers=2, out_dir=tmp_path, trial_fn=fake_trial, progress=False
    )
    assert summary.n_resumed == N // 2 and summary.n_new == N - N // 2 and summary.n_done == N
    _assert_valid_jsonl(tmp_path, N)
    assert _stripped(tmp_path) == _stripped(ref_dir)

    # A third run has nothing left to do and leaves the file as it is.
    before = (tmp_path / "trials.jsonl").read_bytes()
    again = run_experiment(
        scenario, trials=N, base_seed=BASE, workers=2, out_dir=tmp_path, trial_fn=fake_trial, progress=False
    )
    assert again.n_new == 0 and again.n_resumed == N
    assert (tmp_path / "trials.jsonl").read_bytes() == before


def test_more_trials_extend_a_finished_run(reference, scenario, tmp_path):
    # workers=0 runs in this process: the same records as a pool.
    run_experiment(scenario, trials=5, base_seed=BASE, workers=0, out_dir=tmp_path, trial_fn=fake_trial, progress=False)
    s = run_experiment(
        scenario, trials=N, base_seed=BASE, workers=2, out_dir=tmp_path, trial_fn=fake_trial, progress=False
    )
    assert (s.n_resumed, s.n_new) == (5, N - 5)
    assert _stripped(tmp_path) == _stripped(reference[0])


def test_trial_that_raises_is_a_sim_error_and_the_batch_goes_on(scenario, tmp_path):
    summary = run_experiment(
        scenario, trials=N, base_seed=BASE, workers=2, out_dir=tmp_path, trial_fn=raising_trial, progress=False
    )
    records = {r["seed"]: r for r in _assert_valid_jsonl(tmp_path, N)}
    bad = records[BASE + 3]
    assert bad["failure"]["reason"] == "sim_error"
    assert "RuntimeError: the integrator diverged" in bad["failure"]["message"]
    assert bad["success"] is False and bad["caught"] is False
    assert bad["scenario"] == "default" and bad["planner"] == "uct"
    assert summary.n_sim_error == 1
    good = fake_trial(scenario, BASE + 4).record
    assert records[BASE + 4]["landing_error_m"] == good["landing_error_m"]


def test_worker_that_dies_is_a_sim_error_and_the_batch_goes_on(scenario, tmp_path):
    run_experiment(
        scenario, trials=6, base_seed=BASE, workers=2, out_dir=tmp_path, trial_fn=crashing_trial, progress=False
    )
    data = (tmp_path / "trials.jsonl").read_bytes()
    records = {r["seed"]: r for r in map(json.loads, data.decode().splitlines())}
    assert sorted(records) == list(range(BASE, BASE + 6))
    assert records[BASE + 5]["failure"]["reason"] == "sim_error"
    assert "worker process died" in records[BASE + 5]["failure"]["message"]
    others = [r for s, r in records.items() if s != BASE + 5]
    assert all((r["failure"] or {}).get("reason") != "sim_error" for r in others)


def test_workers_load_the_scenario_they_are_given(scenario, tmp_path):
    seq = with_overrides(scenario, throw={"planner": "sequential"}, target={"tolerance_m": 0.02})
    run_experiment(seq, trials=4, base_seed=BASE, workers=2, out_dir=tmp_path, trial_fn=fake_trial, progress=False)
    for r in load_records(tmp_path):
        assert r["planner"] == "sequential"
        if r["landing_error_m"] is not None and r["landing_error_m"] > 0.02:
            assert r["failure"]["reason"] == "landing_error"


def test_different_scenario_in_same_dir_is_refused(scenario, tmp_path):
    run_experiment(scenario, trials=2, base_seed=BASE, workers=0, out_dir=tmp_path, trial_fn=fake_trial, progress=False)
    before = (tmp_path / "trials.jsonl").read_bytes()
    other = with_overrides(scenario, throw={"planner": "sequential"})
    with pytest.raises(ExperimentError, match="throw.planner"):
        run_experiment(
            other, trials=4, base_seed=BASE, workers=0, out_dir=tmp_path, trial_fn=fake_trial, progress=False
        )
    assert (tmp_path / "trials.jsonl").read_bytes() == before


def test_corrupt_line_in_the_middle_is_refused(scenario, tmp_path):
    run_experiment(scenario, trials=3, base_seed=BASE, workers=0, out_dir=tmp_path, trial_fn=fake_trial, progress=False)
    lines = _lines(tmp_path / "trials.jsonl")
    (tmp_path / "trials.jsonl").write_bytes(lines[0] + b"\n{not json\n" + lines[1] + b"\n")
    with pytest.raises(ExperimentError, match="line 2"):
        run_experiment(
            scenario, trials=3, base_seed=BASE, workers=0, out_dir=tmp_path, trial_fn=fake_trial, progress=False
        )


# --- the run directory (RunDir / TrialDir) -----------------------------------


@pytest.mark.parametrize("name", shipped_scenario_names())
def test_run_dir_reloads_the_scenario_exactly(name, tmp_path):
    """What a run was made with is what comes back: the typed scenario, not a
    file of named scenarios (which silently gave the default one) nor a raw
    dict with defaults of its own."""
    scenario = load_scenario(scenario_name=name, scenario_text="perception: {mode: ground_truth}")
    run = RunDir(tmp_path).create()
    assert run.scenario() is None
    text = run.prepare_scenario(scenario)
    assert text == (tmp_path / "scenario.yaml").read_text() == dump_scenario(scenario)
    assert run.scenario() == scenario
    assert run.prepare_scenario(scenario) == text  # same scenario again: accepted, file as it was
    if name == "pedestal_2p5":
        back = run.scenario()
        assert back.robot.base_height_m == 1.2 and back.target.reference == "base"
        target, base = back.target_position_m(), back.base_position_m()
        assert np.hypot(*(target[:2] - base[:2])) == pytest.approx(2.5)


def test_run_dir_refuses_a_scenario_it_cannot_read(tmp_path):
    (tmp_path / "scenario.yaml").write_text("robot: {no_such_key: 1}\n")
    with pytest.raises(ExperimentError, match="no_such_key"):
        RunDir(tmp_path).scenario()


def test_a_torn_tail_is_ignored_by_readers_and_cut_before_appending(tmp_path):
    run = RunDir(tmp_path).create()
    good = [experiment.record_line({"seed": s, "success": True}) for s in (1, 2)]
    torn = experiment.record_line({"seed": 3, "success": False})[:9]
    run.trials_path.write_bytes(b"".join(good) + torn)
    assert [r["seed"] for r in run.read_records()] == [1, 2]
    assert run.trials_path.read_bytes().endswith(torn)  # a reader leaves the file alone
    assert not run.ends_on_whole_line() and run.line_count() == 2
    assert [r["seed"] for r in run.recover_records()] == [1, 2]
    assert run.trials_path.read_bytes() == b"".join(good)  # exactly the valid prefix, durably
    with run.appender() as out:
        out.append(experiment.record_line({"seed": 3, "success": False}))
    assert [r["seed"] for r in run.read_records()] == [1, 2, 3] and run.ends_on_whole_line()
    with pytest.raises(ValueError):
        with run.appender() as out:
            out.append(b'{"seed": 4}\n{"seed": 5}\n')  # one record, one line


def test_atomic_write_shows_the_old_file_or_the_whole_new_one(tmp_path, monkeypatch):
    path = tmp_path / "report.md"
    atomic_write(path, "old\n")
    # The rename is the commit point: make it fail and nothing of the new file shows.
    real_replace = os.replace

    def failing_replace(src, dst):
        assert Path(dst).read_text() == "old\n"  # at this point the new bytes are all written elsewhere
        raise OSError("disk full")

    monkeypatch.setattr(rundir.os, "replace", failing_replace)
    with pytest.raises(OSError, match="disk full"):
        atomic_write(path, "new " * 1000)
    monkeypatch.setattr(rundir.os, "replace", real_replace)
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.md"]  # no temporary left behind
    atomic_write(path, b"new\n")
    assert path.read_bytes() == b"new\n"

    # A writer that names its own file gets a temporary path with the same suffix.
    with atomic_path(tmp_path / "replay.html") as tmp:
        assert tmp.suffix == ".html" and tmp.parent == tmp_path
        tmp.write_text("<html>half")
        assert not (tmp_path / "replay.html").exists()
    assert (tmp_path / "replay.html").read_text() == "<html>half"
    with pytest.raises(RuntimeError):
        with atomic_path(tmp_path / "replay.html") as tmp:
            tmp.write_text("broken")
            raise RuntimeError("the writer failed")
    assert (tmp_path / "replay.html").read_text() == "<html>half"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html", "report.md"]


def test_files_written_into_a_staging_dir_appear_whole(tmp_path):
    dest = tmp_path / "representative"
    with atomic_files_into(dest) as staging:
        (staging / "fig4_fsm.png").write_bytes(b"png")
        assert not (dest / "fig4_fsm.png").exists()  # nothing shows until the writer is done
    assert (dest / "fig4_fsm.png").read_bytes() == b"png"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["representative"]


def test_trial_dir_round_trip(tmp_path):
    scenario = load_scenario(scenario_name="pedestal_2p5")
    out = TrialDir(tmp_path / "trial").create()
    out.write_scenario(scenario)
    out.write_record({"seed": 300, "success": False, "trace_path": "trace.npz"})
    assert out.save_trace({"t_s": np.arange(3) * 1e-3, "base_height_m": np.array(1.2)}) == "trace.npz"
    assert out.scenario() == scenario
    assert out.read_record() == {"seed": 300, "success": False, "trace_path": "trace.npz"}
    assert (out.path / "record.json").read_text().endswith("}\n")
    trace = out.load_trace()
    assert trace["t_s"].tolist() == [0.0, 0.001, 0.002] and float(trace["base_height_m"]) == 1.2
    assert sorted(p.name for p in out.path.iterdir()) == ["record.json", "scenario.yaml", "trace.npz"]


def test_run_dir_loads_the_trace_a_record_names_and_nothing_outside(tmp_path):
    run = RunDir(tmp_path / "run").create()
    np.savez_compressed(tmp_path / "elsewhere.npz", q_rad=np.zeros((1, 7)))  # a real file outside the run
    rel = run.save_trace(301, {"q_rad": np.ones((2, 7))})
    assert rel == "trials/seed_000301/trace.npz" == RunDir.trace_relpath(301)
    assert run.load_trace_at(rel)["q_rad"].shape == (2, 7)
    assert run.load_trace_at(None) is None
    assert run.load_trace_at("trials/seed_000302/trace.npz") is None  # gone
    assert run.load_trace_at("../elsewhere.npz") is None


def test_stopping_the_pool_terminates_a_running_worker():
    """The crash-safety stop (Ctrl-C, a dead worker) finds the workers through
    public multiprocessing API and kills a trial that would otherwise run on."""
    pool = WorkerPool(1, int)  # int() is a picklable no-op initializer
    try:
        fut = pool.submit(time.sleep, 60.0)
        deadline = time.monotonic() + 30.0
        while not fut.running() and time.monotonic() < deadline:
            time.sleep(0.05)
        workers = pool.worker_processes()
        assert len(workers) == 1 and workers[0].is_alive()
        t0 = time.monotonic()
    finally:
        pool.stop()
    assert time.monotonic() - t0 < 15.0
    assert not workers[0].is_alive()


def test_stopping_the_pool_terminates_a_worker_still_starting_up():
    """A worker that has not finished its initializer yet (Ctrl-C right after
    the start) is the pool's too: it is stopped before it can take a task."""
    pool = WorkerPool(1, time.sleep, (60.0,))  # an initializer that takes a minute
    try:
        pool.submit(time.sleep, 60.0)
        workers = pool.worker_processes()
        assert len(workers) == 1 and workers[0].is_alive()
        assert [p.name for p in workers][0].startswith(pool.name)
        t0 = time.monotonic()
    finally:
        pool.stop()
    assert time.monotonic() - t0 < 15.0
    assert not workers[0].is_alive()


def test_the_runner_uses_no_private_pool_state_and_writes_only_through_rundir():
    runner = Path(experiment.__file__).parent
    for path in sorted(runner.glob("*.py")):
        text = path.read_text()
        assert "._processes" not in text, path.name  # the executor's private worker table
        if path.name not in ("rundir.py", "jsonl.py"):
            for call in ("os.replace(", "os.rename(", "savez", "write_text(", "write_bytes(", "open("):
                assert call not in text, f"{path.name}: {call} (write through runner.rundir)"


def _runner_code(out_dir: Path, n: int) -> str:
    return textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(TESTS_DIR)!r})
        from catchthrow.config import load_scenario
        from catchthrow.runner.experiment import ExperimentInterrupted, run_experiment
        from test_experiment import slow_fake_trial
        if __name__ == "__main__":
            try:
                run_experiment(load_scenario(scenario_name="default"), trials={n}, base_seed={BASE},
                               workers=2, out_dir={str(out_dir)!r}, trial_fn=slow_fake_trial, progress=True)
            except ExperimentInterrupted as e:
                print("INTERRUPTED", e.summary.n_done, flush=True)
                sys.exit(130)
        """
    )


def _start_runner(out_dir: Path, n: int) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC_DIR), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen(
        [sys.executable, "-c", _runner_code(out_dir, n)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group: we can kill it and its workers
    )


def _wait_for_lines(path: Path, k: int, proc: subprocess.Popen, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and path.read_bytes().count(b"\n") >= k:
            return
        if proc.poll() is not None:
            pytest.fail(f"runner exited early: {proc.stderr.read().decode()[-2000:]}")
        time.sleep(0.02)
    pytest.fail(f"no {k} lines in {path} after {timeout_s} s")


def test_sigkill_mid_run_then_resume(reference, scenario, tmp_path):
    proc = _start_runner(tmp_path, N)
    try:
        _wait_for_lines(tmp_path / "trials.jsonl", 4, proc)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and its workers, like a power cut
        proc.wait(timeout=10)
    killed_at = read_records(tmp_path / "trials.jsonl")
    assert 4 <= len(killed_at) < N

    summary = run_experiment(
        scenario, trials=N, base_seed=BASE, workers=2, out_dir=tmp_path, trial_fn=fake_trial, progress=False
    )
    assert summary.n_resumed == len(killed_at)
    _assert_valid_jsonl(tmp_path, N)
    assert _stripped(tmp_path) == _stripped(reference[0])  # same as the uninterrupted run


def _live_processes_after(pgid: int, timeout_s: float) -> list[int]:
    """The processes of the group still running `timeout_s` from now, or none
    as soon as none runs (a group with no process left gets no new one: only a
    member could start it)."""
    deadline = time.monotonic() + timeout_s
    while (alive := _live_processes_in_group(pgid)) and time.monotonic() < deadline:
        time.sleep(0.05)
    return alive


def _live_processes_in_group(pgid: int) -> list[int]:
    """Processes of a process group that still run (zombies waiting for a reaper do not)."""
    alive = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        state, group = fields[0], int(fields[2])
        if group == pgid and state != "Z":
            alive.append(int(stat.parent.name))
    return alive


def test_workers_die_with_a_sigkilled_parent_and_the_run_resumes(reference, scenario, tmp_path):
    """kill -9 of the experiment's process alone (not its group): its workers
    and the resource tracker are gone 5 s later, and a re-run resumes to the
    records of an uninterrupted run."""
    proc = _start_runner(tmp_path, N)
    pgid = proc.pid  # its own session and group
    try:
        _wait_for_lines(tmp_path / "trials.jsonl", 3, proc)
        assert len(_live_processes_in_group(pgid)) >= 3  # the parent, two workers (and the tracker)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        survivors = _live_processes_after(pgid, 5.0)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(pgid, signal.SIGKILL)
    assert survivors == [], f"still running 5 s after the parent was killed: {survivors}"
    run_experiment(scenario, trials=N, base_seed=BASE, workers=2, out_dir=tmp_path, trial_fn=fake_trial, progress=False)
    _assert_valid_jsonl(tmp_path, N)
    assert _stripped(tmp_path) == _stripped(reference[0])


def test_ctrl_c_stops_cleanly_and_leaves_a_valid_file(scenario, tmp_path):
    n = 20
    proc = _start_runner(tmp_path, n)
    try:
        _wait_for_lines(tmp_path / "trials.jsonl", 3, proc)
        os.kill(proc.pid, signal.SIGINT)  # Ctrl-C reaches the parent
        out, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
    assert proc.returncode == 130, err.decode()[-2000:]
    assert b"INTERRUPTED" in out
    data = (tmp_path / "trials.jsonl").read_bytes()
    assert data.endswith(b"\n")
    partial = [json.loads(line) for line in data.decode().splitlines()]
    assert 3 <= len(partial) < n and len({r["seed"] for r in partial}) == len(partial)
    run_experiment(scenario, trials=n, base_seed=BASE, workers=1, out_dir=tmp_path, trial_fn=fake_trial, progress=False)
    _assert_valid_jsonl(tmp_path, n)


@pytest.mark.slow
def test_real_trials_sigkill_resume_and_worker_count_give_the_same_records(tmp_path):
    """The real CLI on real trials: killed mid-run with SIGKILL and re-run
    (2 workers) ends with the same records as an uninterrupted 1-worker run.
    The default scenario's camera (a worker of two renders on one thread, the
    lone worker on two), state-written: what is tested is the run, not the
    fidelity, and the dynamic trial costs twice as much. Four seeds: killed
    after two lines, the other two are mid-trial, and the re-run runs them on
    both workers."""
    n = 4
    cli = [sys.executable, "-m", "catchthrow.cli", "experiment", "--scenario_name", "default",
           "--scenario_text", "simulation: {fidelity: kinematic}", "--trials", str(n), "--seed", "300",
           "--preflight", "0"]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC_DIR), os.environ.get("PYTHONPATH", "")]))
    one, two = tmp_path / "workers1", tmp_path / "workers2_killed"
    subprocess.run(cli + ["--workers", "1", "--out", str(one)], env=env, check=True, capture_output=True, timeout=600)
    proc = subprocess.Popen(
        cli + ["--workers", "2", "--out", str(two)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        _wait_for_lines(two / "trials.jsonl", 2, proc, timeout_s=300)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    killed_at = read_records(two / "trials.jsonl")
    assert 2 <= len(killed_at) < n
    subprocess.run(cli + ["--workers", "2", "--out", str(two)], env=env, check=True, capture_output=True, timeout=600)
    data = (two / "trials.jsonl").read_bytes()
    assert data.endswith(b"\n")
    assert sorted(json.loads(line)["seed"] for line in data.decode().splitlines()) == list(range(300, 300 + n))
    assert _stripped(two) == _stripped(one)


@pytest.mark.slow
def test_ctrl_c_of_the_cli_says_one_line_and_no_traceback(tmp_path):
    """Ctrl-C of `catchthrow experiment`: exit 130, one line saying what was
    saved, no traceback (not even the pool thread's at shutdown), workers gone."""
    exe = Path(sys.executable).with_name("catchthrow")
    proc = subprocess.Popen(
        [str(exe), "experiment", "--preflight", "0", "--scenario_text", "{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}",
         "--trials", "40", "--workers", "2", "--out", str(tmp_path / "run")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
    )
    try:
        _wait_for_lines(tmp_path / "run" / "trials.jsonl", 2, proc, timeout_s=300)
        os.kill(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        survivors = _live_processes_after(proc.pid, 2.0)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    text = err.decode()
    assert proc.returncode == 130, text[-2000:]
    assert "Traceback" not in text and "Exception ignored" not in text, text[-2000:]
    assert [line for line in text.splitlines() if line.startswith("interrupted:")], text[-2000:]
    assert survivors == []
    assert (tmp_path / "run" / "trials.jsonl").read_bytes().endswith(b"\n")


@pytest.mark.parametrize(("cores", "workers", "threads"), [(2, 2, 1), (2, 1, 2), (8, 2, 4), (2, 4, 1), (None, 2, 1)])
def test_the_renderers_threads_share_out_the_cores(monkeypatch, cores, workers, threads):
    monkeypatch.setattr(os, "cpu_count", lambda: cores)
    assert worker.render_threads(workers) == threads


def test_pooled_workers_render_with_their_share_of_the_cores_unless_the_user_says(scenario, tmp_path, monkeypatch):
    monkeypatch.delenv("LP_NUM_THREADS", raising=False)
    run_experiment(
        scenario, trials=4, base_seed=BASE, workers=2, out_dir=tmp_path / "ours", trial_fn=render_threads_trial,
        progress=False,
    )
    seen = {r["failure"]["message"] for r in read_records(tmp_path / "ours" / "trials.jsonl")}
    assert seen == {str(worker.render_threads(2))}
    monkeypatch.setenv("LP_NUM_THREADS", "3")
    run_experiment(
        scenario, trials=4, base_seed=BASE, workers=2, out_dir=tmp_path / "users", trial_fn=render_threads_trial,
        progress=False,
    )
    assert {r["failure"]["message"] for r in read_records(tmp_path / "users" / "trials.jsonl")} == {"3"}
