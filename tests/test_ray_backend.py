"""The Ray backend on a real local Ray instance, with real trials
(ground-truth perception in the state-written fidelity, about 1 s each: what
is checked is the backend, not the physics): the same records and traces as
the local backend, and a worker SIGKILLed mid-trial costing that trial a
retry, never a duplicate, a lost line or a sim_error.

Each test starts its own Ray instance (no fixed ports: Ray picks free ones,
so tests can run side by side under pytest-xdist) and shuts it down.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from catchthrow.cli import main
from catchthrow.config import load_scenario
from catchthrow.planning.design import load_design
from catchthrow.runner import ray_backend
from catchthrow.runner.experiment import ExperimentError, read_records, run_experiment, strip_wall_clock
from catchthrow.runner.ray_backend import ray_session
from catchthrow.runner.rundir import RunDir

ray = pytest.importorskip("ray", reason="the ray extra (make installs it: pip install -e '.[dev,ray]')")

GROUND_TRUTH = "{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}"
SWEEP = f"""\
name: ray_test
scenario_text: "{GROUND_TRUTH}"
trials: 2
seed: 300
cells:
  - {{label: uct}}
  - {{label: sequential, overrides: "throw: {{planner: sequential, sequential_rest_s: 0.1}}"}}
"""
KILLED_SEED = 301


@pytest.fixture(autouse=True)
def no_ray_left_running():
    yield
    if ray.is_initialized():
        ray.shutdown()


def test_ray_sweep_gives_the_local_backends_records_and_traces(tmp_path, monkeypatch):
    # The local workers with OpenBLAS's default threads (conftest pins one), Ray's with one (Ray sets
    # OMP_NUM_THREADS=1): the same records across BLAS thread counts too.
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    sweep_file = tmp_path / "sweep.yaml"
    sweep_file.write_text(SWEEP)
    local, on_ray = tmp_path / "local", tmp_path / "ray"
    # The local backend on one worker (its records do not depend on the worker count: test_experiment.py).
    assert main(["sweep", str(sweep_file), "--out", str(local), "--workers", "1"]) == 0
    assert main(["sweep", str(sweep_file), "--out", str(on_ray), "--workers", "2", "--backend", "ray"]) == 0
    assert not ray.is_initialized()  # the instance the backend started is shut down
    for label in ("uct", "sequential"):
        a, b = RunDir(local / "cells" / label), RunDir(on_ray / "cells" / label)
        assert a.scenario_text() == b.scenario_text()
        records_a, records_b = a.checked_records(), b.checked_records()
        assert [r.seed for r in records_b] == [300, 301]
        assert [strip_wall_clock(r.to_json_dict()) for r in records_b] == [
            strip_wall_clock(r.to_json_dict()) for r in records_a
        ]
        for rec_a, rec_b in zip(records_a, records_b, strict=True):
            trace_a, trace_b = a.load_trace(rec_a), b.load_trace(rec_b)
            assert trace_b is not None and sorted(trace_b) == sorted(trace_a)
            for key in trace_a:
                assert np.array_equal(trace_a[key], trace_b[key]), (label, rec_a.seed, key)
    assert (on_ray / "sweep.md").is_file()


class PidMarkingTrial:
    """The real trial, which first leaves `<seed>.<pid>.<attempt>` in a marker
    directory. The first attempt at KILLED_SEED then runs the real trial over
    and over (for a minute at most) so that the test's SIGKILL lands in the
    middle of a simulation; any other attempt runs it once."""

    def __init__(self, marker_dir: Path):
        self.marker_dir = str(marker_dir)

    def __call__(self, scenario, seed: int):
        from catchthrow.sim.trial import run_trial

        attempt = len(list(Path(self.marker_dir).glob(f"{seed}.*"))) + 1
        (Path(self.marker_dir) / f"{seed}.{os.getpid()}.{attempt}").touch()
        if seed == KILLED_SEED and attempt == 1:
            deadline = time.monotonic() + 60.0
            while time.monotonic() < deadline:
                run_trial(scenario, seed)
        return run_trial(scenario, seed)


def _wait_for_marker(marker_dir: Path, seed: int, runner: threading.Thread, timeout_s: float = 240.0) -> int:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = sorted(marker_dir.glob(f"{seed}.*"))
        if found:
            return int(found[0].name.split(".")[1])
        assert runner.is_alive(), "the run ended before the trial to kill started"
        time.sleep(0.02)
    pytest.fail(f"seed {seed} never started in {timeout_s} s")


def test_a_worker_killed_mid_trial_costs_a_retry_not_a_line(tmp_path):
    scenario = load_scenario(scenario_name="default", scenario_text=GROUND_TRUTH)
    load_design(scenario)  # in the cache, for the backend to send to its workers
    markers, out = tmp_path / "markers", tmp_path / "run"
    markers.mkdir()
    # Ray workers cannot import this test module: send the trial function by value.
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    outcome: dict = {}

    def run():
        try:
            outcome["summary"] = run_experiment(
                scenario, trials=4, base_seed=300, workers=2, out_dir=out, trial_fn=PidMarkingTrial(markers),
                progress=False, backend="ray",
            )
        except BaseException as e:  # noqa: BLE001 — reported by the test below
            outcome["error"] = e

    try:
        with ray_session(workers=2):
            runner = threading.Thread(target=run)
            runner.start()
            pid = _wait_for_marker(markers, KILLED_SEED, runner)
            time.sleep(0.5)  # well inside a simulation
            os.kill(pid, signal.SIGKILL)
            runner.join(timeout=300)
            assert not runner.is_alive(), "the run did not finish after the kill"
    finally:
        ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert "error" not in outcome, outcome.get("error")
    summary = outcome["summary"]
    assert summary.complete and summary.n_new == 4 and summary.n_sim_error == 0
    records = read_records(out)  # every line, in file order: a duplicate would show
    assert sorted(r["seed"] for r in records) == [300, 301, 302, 303]
    assert all((r.get("failure") or {}).get("reason") != "sim_error" for r in records)
    attempts = sorted(markers.glob(f"{KILLED_SEED}.*"), key=lambda p: int(p.name.split(".")[2]))
    assert len(attempts) == 2, attempts  # killed once, retried once
    assert attempts[0].name.split(".")[1] == str(pid) != attempts[1].name.split(".")[1]
    for rec in records:
        assert RunDir(out).load_trace_at(rec["trace_path"]) is not None, rec["seed"]


def test_a_worker_with_other_code_than_the_drivers_stops_the_run_in_one_line(tmp_path, monkeypatch):
    """Another commit on a node would give other records: the task refuses, the run stops, nothing is recorded."""
    scenario = load_scenario(scenario_name="default", scenario_text=GROUND_TRUTH)
    monkeypatch.setattr(ray_backend, "package_fingerprint", lambda: "another-commit")  # the driver's side only
    out = tmp_path / "run"
    with pytest.raises(ExperimentError) as e:
        run_experiment(scenario, trials=2, base_seed=300, workers=2, out_dir=out, progress=False, backend="ray")
    assert len(str(e.value).splitlines()) == 1 and "other catchthrow code" in str(e.value)
    assert "resumes" in str(e.value)
    assert not RunDir(out).has_records() or read_records(out) == []
