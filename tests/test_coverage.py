"""`catchthrow coverage`: the planner beside the oracle over a launcher grid."""

import json
import subprocess
import sys

import pytest

from catchthrow.coverage.grid import COVERAGE_SEED_OFFSET, CoverageGrid
from catchthrow.coverage.report import coverage_rows, label_mismatch, load_records, summary

CLI = [sys.executable, "-m", "catchthrow.cli", "coverage"]
# The default launcher's corners at its own muzzle height: the height scenario
# is then the default scenario, whose design the suite has already made.
SMALL_GRID = ["--muzzle_heights_m", "1.0", "--speeds_mps", "6.0,6.6", "--elevations_deg", "21,26",
              "--azimuths_deg", "6,12"]
# Ground truth in the state-written fidelity: the command and its planner-beside-oracle records are
# what is checked here, not the physics (about 1 s a trial).
CHEAP_TRIALS = "{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}"


@pytest.fixture(scope="module")
def coverage_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("coverage") / "cov"
    done = subprocess.run(
        CLI + SMALL_GRID + ["--scenario_text", CHEAP_TRIALS, "--workers", "1", "--out", str(out)],
        capture_output=True, text=True, timeout=900,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return out


def test_every_cell_has_the_planner_and_the_oracle(coverage_dir):
    records = load_records(coverage_dir)
    assert sorted(r.seed for r in records) == list(range(COVERAGE_SEED_OFFSET, COVERAGE_SEED_OFFSET + 8))
    cells = [r.extras["coverage_cell"] for r in records]
    assert {(c["speed_mps"], c["elevation_deg"], c["azimuth_deg"]) for c in cells} == {
        (v, e, a) for v in (6.0, 6.6) for e in (21.0, 26.0) for a in (6.0, 12.0)
    }
    for r, cell in zip(records, cells, strict=True):
        # The trial flew the cell's launch.
        assert r.launch.speed_mps == pytest.approx(cell["speed_mps"])
        assert r.launch.position_m[2] == pytest.approx(1.0)
        assert r.extras["oracle"]["reason"] in ("catchable", "no_intercept", "too_late")


def test_the_summary_counts_the_rows(coverage_dir):
    rows = coverage_rows(load_records(coverage_dir))
    written = json.loads((coverage_dir / "coverage_summary.json").read_text())
    assert written == json.loads(json.dumps(summary(rows)))
    assert written["oracle_catchable"] == sum(r["oracle_catchable"] for r in rows)
    # The oracle is the bound: the planner catches nothing it calls uncatchable.
    assert written["caught_not_catchable"] == 0
    # The default launcher's own corners are mostly catchable, and caught.
    assert written["oracle_catchable"] >= 6 and written["caught_of_catchable"] >= 6
    text = (coverage_dir / "coverage.md").read_text()
    for png in ("coverage_azimuth_deg_vs_elevation_deg.png", "coverage_muzzle_height_m_vs_speed_mps.png"):
        assert (coverage_dir / png).stat().st_size > 10_000 and png in text


def test_a_label_that_contradicts_the_oracle_is_named():
    row = {"caught": False, "planner_failure": "workspace_boundary", "oracle": "too_late"}
    assert "workspace_boundary" in label_mismatch(row)
    assert label_mismatch({**row, "oracle": "no_intercept"}) is None
    assert label_mismatch({**row, "planner_failure": "perception_latency"}) is None
    assert "no intercept" in label_mismatch({**row, "planner_failure": "perception_latency", "oracle": "no_intercept"})
    assert label_mismatch({**row, "caught": True}) is None
    # A launch the oracle reaches in time is not "too late" for the planner either.
    assert "in time" in label_mismatch({**row, "planner_failure": "perception_latency", "oracle": "catchable"})


def test_the_default_grid_spans_the_issues_ranges():
    grid = CoverageGrid()
    assert (min(grid.muzzle_heights_m), max(grid.muzzle_heights_m)) == (0.8, 1.6)
    assert (min(grid.speeds_mps), max(grid.speeds_mps)) == (5.5, 7.5)
    assert (min(grid.elevations_deg), max(grid.elevations_deg)) == (15.0, 30.0)
    assert (min(grid.azimuths_deg), max(grid.azimuths_deg)) == (-15.0, 15.0)
    assert len(grid.muzzle_heights_m) * grid.cells_per_height >= 300


@pytest.mark.parametrize("flag, value", [
    ("--speeds_mps", "6.0,fast"), ("--elevations_deg", "90"), ("--azimuths_deg", "5,5"), ("--muzzle_heights_m", ""),
])
def test_a_bad_grid_is_one_line_and_exit_2(tmp_path, flag, value):
    done = subprocess.run(CLI + [flag, value, "--out", str(tmp_path / "x")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and flag in done.stderr
    assert not (tmp_path / "x").exists()
