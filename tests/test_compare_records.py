"""The checker behind every "same records before and after" claim can fail."""

import importlib.util
import json
from pathlib import Path

import numpy as np

_SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "dev" / "compare_records.py"


def _checker():
    spec = importlib.util.spec_from_file_location("compare_records", _SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run(root: Path, landing_error_m: float, q_rad: np.ndarray, wall_time_s: float) -> Path:
    run = root / "run"
    (run / "trials" / "seed_000300").mkdir(parents=True)
    record = {"seed": 300, "landing_error_m": landing_error_m, "wall_time_s": wall_time_s,
              "trace_path": "trials/seed_000300/trace.npz"}
    (run / "trials.jsonl").write_text(json.dumps(record) + "\n")
    np.savez(run / "trials" / "seed_000300" / "trace.npz", q_rad=q_rad)
    return root


def test_the_checker_finds_a_changed_field_and_a_changed_trace_and_ignores_the_clock(tmp_path):
    check = _checker()
    q = np.linspace(0.0, 1.0, 21).reshape(3, 7)
    before = _run(tmp_path / "a", 0.01, q, wall_time_s=1.0)
    assert check.compare(before, _run(tmp_path / "b", 0.01, q.copy(), wall_time_s=2.0)) == 0
    assert check.compare(before, _run(tmp_path / "c", 0.01 + 1e-15, q, wall_time_s=1.0)) == 1
    moved = q.copy()
    moved[1, 3] += 1e-13
    assert check.compare(before, _run(tmp_path / "d", 0.01, moved, wall_time_s=1.0)) == 1
    assert check.compare(before, _run(tmp_path / "e", 0.01, moved, wall_time_s=1.0), (1e-9, 1e-9)) == 0
    # Relative and absolute tolerances are separate: 1e-6 relative alone does
    # not accept a change of 1e-13 in a value near 0 (q[0, 0] is 0).
    near_zero = q.copy()
    near_zero[0, 0] += 1e-13
    assert check.compare(before, _run(tmp_path / "f", 0.01, near_zero, wall_time_s=1.0), (1e-6, 0.0)) == 1
    assert check.compare(before, _run(tmp_path / "g", 0.01, near_zero, wall_time_s=1.0), (1e-6, 1e-9)) == 0


def test_the_checker_lists_a_trial_whose_outcome_changed(tmp_path, capsys):
    check = _checker()
    q = np.zeros((3, 7))
    before = _run(tmp_path / "a", 0.01, q, wall_time_s=1.0)
    after = _run(tmp_path / "b", 0.01, q, wall_time_s=1.0)
    line = json.loads((after / "run" / "trials.jsonl").read_text())
    line["failure"] = {"reason": "landing_error"}
    (after / "run" / "trials.jsonl").write_text(json.dumps(line) + "\n")
    assert check.compare(before, after, (1e-6, 1e-9)) == 1
    out = capsys.readouterr().out
    assert "1 outcome(s) changed" in out and "run seed 300" in out and "landing_error" in out
