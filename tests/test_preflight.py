"""Said before the run (the two oracles on a sample of launches), and `catchthrow throw-coverage`."""

import json
import subprocess
import sys

import pytest

from catchthrow.config import load_scenario
from catchthrow.coverage.preflight import WARN_BELOW, preflight


def test_the_default_scenario_is_said_to_be_catchable_and_throwable():
    result = preflight(load_scenario(scenario_name="default"), range(300, 304))
    assert result.catch_share >= WARN_BELOW and result.throw_share >= WARN_BELOW
    assert not result.warnings
    assert "before the run: 4 of 4" in result.lines()[0] or "before the run: 3 of 4" in result.lines()[0]


def test_a_mostly_uncatchable_scenario_is_warned_of_with_the_way_to_raise_it():
    """The default launcher seen by a 4 Hz camera: the first prediction comes 0.77 s after the launch,
    when no catch can be reached in time (the design is the shipped one: perception is not a design
    input). The issue's launcher aimed straight at the robot (muzzle 1.1 m, ±4°) gives 0 of 4 too
    (docs/throw-coverage.md), but needs a design of its own first (a minute)."""
    result = preflight(load_scenario(scenario_text="perception: {frame_rate_hz: 4.0}"), range(300, 304))
    assert result.catch_share < WARN_BELOW
    assert set(result.catch_reasons) <= {"too_late", "no_intercept"}
    (warning,) = result.warnings
    assert "can be caught" in warning, warning
    assert "more flight time" in warning or "aim them" in warning or "elevation" in warning, warning


def test_a_target_no_throw_reaches_is_warned_of_before_the_run():
    scenario = load_scenario(scenario_text="target: {throw_to_m: [2.6, 0.0, 0.0]}")
    result = preflight(scenario, range(300, 302))
    assert result.throw_share == 0.0
    assert any("target closer" in w for w in result.warnings), result.warnings


def test_the_experiment_says_it_before_the_first_trial(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "catchthrow.cli", "experiment", "--trials", "1", "--preflight", "2", "--workers", "1",
         "--scenario_text", "{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}",
         "--out", str(tmp_path / "run")],
        capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    first = done.stderr.strip().splitlines()[0]
    assert first.startswith("catchthrow experiment: before the run: ") and "of 2 sampled launches" in first


@pytest.fixture(scope="module")
def throw_coverage_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("throw_coverage") / "tc"
    done = subprocess.run(
        [sys.executable, "-m", "catchthrow.cli", "throw-coverage", "--distances_m", "1.3,2.6", "--bearings_deg", "0,30",
         "--heights_m", "0", "--catch_states", "2", "--out", str(out)],
        capture_output=True, text=True, timeout=900,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return out


def test_throw_coverage_labels_every_pair_against_the_oracle(throw_coverage_dir):
    rows = [json.loads(line) for line in (throw_coverage_dir / "pairs.jsonl").read_text().splitlines()]
    assert len(rows) == 2 * 2 * 2
    for r in rows:
        thrown, throwable = r["planner"] == "thrown", r["oracle"] == "throwable"
        assert r["label"] == {(True, True): "thrown", (True, False): "oracle_miss", (False, True): "planner",
                              (False, False): "physics"}[(thrown, throwable)]
        if r["distance_m"] > 2.5:  # beyond what rated speed throws: refused by both, before any search
            assert r["oracle"] == "beyond_speed" and not thrown
        else:
            assert throwable and thrown, r
    text = (throw_coverage_dir / "throw_coverage.md").read_text()
    assert "| all | 8 | 4 (50%) | 100.0% |" in text
    assert (throw_coverage_dir / "throw_coverage_plane_0m.png").stat().st_size > 10_000
