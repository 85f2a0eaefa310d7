"""The report: Tables 3–5 and the side-by-side, from a hand-made trials.jsonl.

The records below are written by hand with round numbers, so every expected
value is worked out here in the comments, not taken from the code under test.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
import yaml

from catchthrow.reporting import stats
from catchthrow.reporting.report import compare, representative_record, summarize, write_report
from catchthrow.runner.experiment import load_records

TARGET = [1.3, 0.0, 0.0]
TOL = 0.041


def _rec(
    seed,
    *,
    caught,
    success,
    err=None,
    cycle=None,
    pre=None,
    throw=None,
    post=None,
    gamma=None,
    latency=None,
    reason=None,
    rest=None,
    landing=True,
):
    phases = {}
    if pre is not None:
        phases["PRE_GRASP"] = pre
    if rest is not None:
        phases["DECELERATE"] = rest[0]
        phases["REST"] = rest[1]
    if throw is not None:
        phases["THROW"] = throw
    if post is not None:
        phases["POST_RELEASE"] = post
    point = None
    if err is not None and landing:
        point = {"point_m": [TARGET[0] + err * 0.6, TARGET[1] - err * 0.8, 0.035], "t_s": 2.0}
    return {
        "seed": seed,
        "scenario": "default",
        "planner": "uct",
        "mode": "kinematic",
        "perception": "ground_truth",
        "caught": caught,
        "transition_latency_s": latency,
        "landing": point,
        "target_m": TARGET,
        "landing_error_m": err,
        "success": success,
        "failure": None if reason is None else {"reason": reason, "message": f"{reason} in seed {seed}"},
        "phases": [],
        "phase_durations_s": phases,
        "cycle_time_s": cycle,
        "gamma": gamma,
        "c1_joint_velocity_jump": 0.0 if caught else None,
        "peak_ee_accel_mps2": None,
        "max_joint_speed_ratio": None,
        "max_torque_ratio": None,
        "wall_time_s": 1.0,
    }


# Ten trials: six successes, one landing miss, one throw failure, two catch failures.
RECORDS = [
    _rec(1, caught=True, success=True, err=0.010, cycle=0.80, pre=0.5, throw=0.25, post=0.60, gamma=0.2, latency=0.001),
    _rec(2, caught=True, success=True, err=0.020, cycle=0.82, pre=0.5, throw=0.25, post=0.60, gamma=0.3, latency=0.002),
    _rec(3, caught=True, success=True, err=0.030, cycle=0.84, pre=0.5, throw=0.25, post=0.62, gamma=0.4, latency=0.003),
    _rec(4, caught=True, success=True, err=0.040, cycle=0.86, pre=0.5, throw=0.25, post=0.62, gamma=0.3, latency=0.004),
    _rec(5, caught=True, success=True, err=0.020, cycle=0.88, pre=0.6, throw=0.25, post=0.64, gamma=0.2, latency=0.005),
    _rec(6, caught=True, success=True, err=0.030, cycle=0.90, pre=0.6, throw=0.25, post=0.64, gamma=0.4, latency=0.006),
    _rec(
        7,
        caught=True,
        success=False,
        err=0.100,
        cycle=0.85,
        pre=0.6,
        throw=0.25,
        post=0.66,
        gamma=0.3,
        latency=0.007,
        reason="landing_error",
    ),
    _rec(8, caught=True, success=False, pre=0.6, latency=0.008, reason="config_mismatch"),
    _rec(9, caught=False, success=False, reason="perception_latency"),
    _rec(10, caught=False, success=False, reason="sim_error"),
]


def _write_run(run_dir, records, *, tolerance_m=TOL, planner="uct", torn=b""):
    run_dir.mkdir(parents=True, exist_ok=True)
    scen = {
        "name": "default",
        "throw": {"planner": planner, "order": "cubic"},
        "simulation": {"fidelity": "kinematic"},
        "perception": {"mode": "ground_truth"},
        "target": {"tolerance_m": tolerance_m},
    }
    (run_dir / "scenario.yaml").write_text(yaml.safe_dump(scen))
    # Completion order is not seed order.
    order = sorted(records, key=lambda r: (r["seed"] * 7) % 11)
    (run_dir / "trials.jsonl").write_bytes(b"".join(json.dumps(r).encode() + b"\n" for r in order) + torn)
    return run_dir


def _row(text: str, first_cell: str) -> list[str]:
    for line in text.splitlines():
        if line.startswith("| " + first_cell):
            return [c.strip() for c in line.strip().strip("|").split("|")]
    raise AssertionError(f"no row starting {first_cell!r}")


# --- stats ------------------------------------------------------------------


def test_wilson_interval_against_hand_computation():
    # 6/10 at z = 1.96: centre (6 + 1.9208) / 13.8416 = 0.57225;
    # half-width 1.96 / 13.8416 · sqrt(2.4 + 0.9604) = 0.25957 → [0.3127, 0.8318].
    lo, hi = stats.wilson_interval(6, 10)
    assert lo == pytest.approx(0.3127, abs=1e-4)
    assert hi == pytest.approx(0.8318, abs=1e-4)
    # The paper's 131/150: [0.8106, 0.9174].
    lo, hi = stats.wilson_interval(131, 150)
    assert (lo, hi) == pytest.approx((0.8106, 0.9174), abs=1e-4)
    # Edges: 0/n starts at 0 and n/n ends at 1; n = 0 is undefined.
    assert stats.wilson_interval(0, 5)[0] == 0.0 and stats.wilson_interval(5, 5)[1] == 1.0
    assert all(math.isnan(x) for x in stats.wilson_interval(0, 0))
    with pytest.raises(ValueError):
        stats.wilson_interval(3, 2)


def test_summaries_ignore_none_and_match_numpy():
    xs = [0.3, None, 1.2, float("nan"), 0.7, 2.5, None, 0.1]
    clean = [0.3, 1.2, 0.7, 2.5, 0.1]
    assert stats.mean(xs) == pytest.approx(np.mean(clean))
    assert stats.sd(xs) == pytest.approx(np.std(clean, ddof=1))
    assert stats.median(xs) == pytest.approx(np.median(clean))
    for p in (0, 5, 50, 95, 99, 100):
        assert stats.percentile(xs, p) == pytest.approx(np.percentile(clean, p))
    assert math.isnan(stats.mean([None, None])) and math.isnan(stats.sd([1.0]))


def test_student_t_quantiles_against_tables():
    # Printed t tables: t_{0.975} for 1, 6, 10, 30 degrees of freedom.
    for dof, t in ((1, 12.7062), (6, 2.4469), (10, 2.2281), (30, 2.0423)):
        assert stats.t_ppf(0.975, dof) == pytest.approx(t, abs=1e-4)
    assert stats.t_ppf(0.025, 6) == pytest.approx(-2.4469, abs=1e-4)


# --- report -----------------------------------------------------------------


def test_summary_numbers_from_hand_made_records():
    s = summarize(RECORDS)
    assert (s["success"]["k"], s["success"]["n"]) == (6, 10)
    assert (s["catch"]["k"], s["catch"]["n"]) == (8, 10)
    assert (s["throw"]["k"], s["throw"]["n"]) == (6, 8)
    assert (s["success"]["lo"], s["success"]["hi"]) == pytest.approx((0.3127, 0.8318), abs=1e-4)
    # Landing error over caught-and-thrown trials (seeds 1–7): 10 20 30 40 20 30 100 mm.
    le = s["landing_error_m"]
    assert le["n"] == 7
    assert le["mean"] == pytest.approx(0.250 / 7)
    assert le["median"] == pytest.approx(0.030)
    assert le["p95"] == pytest.approx(0.040 + 0.7 * 0.060)  # sorted[5] + 0.7 (sorted[6] − sorted[5])
    assert s["cycle_time_s"]["mean"] == pytest.approx(5.95 / 7)
    # PRE_GRASP over the 8 caught trials: four 0.5, four 0.6 → 0.55 ± sqrt(8 · 0.05² / 7).
    pg = s["phases"]["PRE_GRASP"]
    assert pg["n"] == 8 and pg["mean"] == pytest.approx(0.55)
    assert pg["sd"] == pytest.approx(math.sqrt(8 * 0.05**2 / 7))
    assert s["phases"]["THROW"]["n"] == 7 and s["phases"]["THROW"]["mean"] == pytest.approx(0.25)
    assert s["phases"]["POST_RELEASE"]["mean"] == pytest.approx(4.38 / 7)
    assert s["transition_gap_s"]["n"] == 7 and s["transition_gap_s"]["mean"] == 0.0
    # Latency p50 over 1..8 ms: 4.5 ms; p99: 7 + 0.93 = 7.93 ms.
    assert s["transition_latency_s"]["median"] == pytest.approx(0.0045)
    assert s["transition_latency_s"]["p99"] == pytest.approx(0.00793)
    assert s["gamma"]["mean"] == pytest.approx(2.1 / 7)
    assert s["failures"] == {"landing_error": 1, "config_mismatch": 1, "perception_latency": 1, "sim_error": 1}
    assert s["n_failed"] == 4


def test_report_tables_on_hand_made_jsonl(tmp_path):
    # A torn last line (a crash mid-write) must not count.
    run = _write_run(tmp_path / "run", RECORDS, torn=b'{"seed": 11, "caught": tr')
    path = write_report(run)
    assert path == run / "report.md"
    md = path.read_text()

    # Table 4.
    row = _row(md, "Overall success")
    assert row[1] == "60.0 % (6/10)" and row[2] == "[31.3, 83.2] %" and row[3] == "87.3 % (131/150)"
    lo, hi = stats.wilson_interval(8, 10)
    assert _row(md, "Catch rate")[1:3] == ["80.0 % (8/10)", f"[{lo * 100:.1f}, {hi * 100:.1f}] %"]
    assert _row(md, "Throw rate given catch")[1] == "75.0 % (6/8)"
    le = _row(md, "Landing error, mean")
    assert le[1] == "35.7 mm" and le[2] == "median 30.0 mm, p95 82.0 mm" and le[3] == "41 mm"
    assert _row(md, "Cycle time, mean")[1] == "0.850 s"
    assert _row(md, "Transition latency p50 / p99")[1] == "4.50 / 7.93 ms"
    assert _row(md, "Momentum γ, mean")[1] == "0.300"

    # Table 3.
    assert _row(md, "PRE_GRASP")[1:4] == ["0.550 ± 0.053 s", "8", "0.504 ± 0.031 s"]
    assert _row(md, "THROW")[1:4] == ["0.250 ± 0.000 s", "7", "0.251 ± 0.022 s"]
    # Post-release 0.60 0.60 0.62 0.62 0.64 0.64 0.66: mean 4.38 / 7 = 0.6257,
    # SD sqrt(0.0029714 / 6) = 0.0223.
    assert _row(md, "Post-release")[1:3] == ["0.626 ± 0.022 s", "7"]
    # Cycle 0.80 … 0.90 and 0.85: mean 0.85, SD sqrt(0.007 / 6) = 0.0342.
    assert _row(md, "Active Total")[1] == "0.850 ± 0.034 s"

    # Table 5: counts per reason, paper beside.
    assert _row(md, "Config mismatch")[1:5] == ["Throw", "1", "7", "8"]
    assert _row(md, "Perception latency")[1:5] == ["Catch", "1", "7", "9"]
    assert _row(md, "Workspace boundary")[2] == "0"
    assert _row(md, "Landing error |")[2:5] == ["1", "—", "7"]
    assert _row(md, "Simulation error")[2] == "1"
    assert _row(md, "**Total failed**")[2] == "**4**"

    # Figures: the scatter is a real PNG; hand-made records have no traces, so no representative trial.
    assert (run / "landing_scatter.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "![Landing points relative to the target](landing_scatter.png)" in md
    assert "Representative trial" not in md
    assert "Side by side" not in md


def test_side_by_side_on_common_seeds(tmp_path):
    a = _write_run(tmp_path / "uct", RECORDS)
    # The baseline: same seeds 1–9 (seed 10 missing, seed 11 extra), every
    # released trial 0.4 s slower plus a known spread.
    extra = {1: 0.00, 2: 0.01, 3: -0.01, 4: 0.02, 5: -0.02, 6: 0.03, 7: -0.03}
    base = []
    for r in RECORDS[:9]:
        b = dict(r, planner="sequential", gamma=0.0 if r["gamma"] is not None else None)
        if r["cycle_time_s"] is not None:
            b["cycle_time_s"] = r["cycle_time_s"] + 0.4 + extra[r["seed"]]
        base.append(b)
    base.append(_rec(11, caught=False, success=False, reason="workspace_boundary"))
    b_dir = _write_run(tmp_path / "seq", base, planner="sequential")

    c = compare(load_records(a), load_records(b_dir))
    assert c["common_seeds"] == list(range(1, 10)) and c["n_paired"] == 7
    diffs = [-(0.4 + extra[s]) for s in range(1, 8)]  # A − B
    m, sd = np.mean(diffs), np.std(diffs, ddof=1)
    half = 2.4469 * sd / math.sqrt(7)  # t_{0.975, 6} from a printed table
    assert c["cycle_diff_s"]["mean"] == pytest.approx(m)
    assert (c["cycle_diff_s"]["lo"], c["cycle_diff_s"]["hi"]) == pytest.approx((m - half, m + half), abs=1e-5)
    mean_b = np.mean([RECORDS[s - 1]["cycle_time_s"] + 0.4 + extra[s] for s in range(1, 8)])
    assert c["cycle_reduction_pct"]["mean"] == pytest.approx(-m / mean_b * 100)
    assert (c["a"]["success"]["k"], c["a"]["success"]["n"]) == (6, 9)

    md = write_report(a, vs=b_dir).read_text()
    assert "## Side by side: A = default / uct vs B = default / sequential" in md
    assert "9 seeds both runs hold" in md
    row = _row(md, "Cycle time reduction")
    assert row[3].startswith(f"{-m / mean_b * 100:.1f} %")
    assert _row(md, "Cycle time, mean (paired seeds)")[1:3] == [f"{5.95 / 7:.3f} s", f"{mean_b:.3f} s"]
    assert _row(md, "Momentum γ, mean |")[1:3] == ["0.300", "0.000"]
    assert "Scenarios differ in: `throw.planner`." in md
    assert list(a.glob("landing_scatter_vs_*.png"))


def test_report_of_an_empty_or_missing_run(tmp_path):
    with pytest.raises(FileNotFoundError):
        write_report(tmp_path / "nothing")
    run = tmp_path / "empty"
    run.mkdir()
    (run / "trials.jsonl").write_text("")
    md = write_report(run).read_text()
    assert _row(md, "Overall success")[1] == "— (0/0)"
    assert "tolerance assumed 41 mm" in md


@pytest.mark.slow
def test_report_draws_the_representative_trial_from_a_real_run(tmp_path):
    from catchthrow.config import load_scenario
    from catchthrow.runner.experiment import run_experiment

    scenario = load_scenario(scenario_name="default")
    run_experiment(scenario, trials=3, base_seed=300, workers=0, out_dir=tmp_path, progress=False)
    records = {r["seed"]: r for r in load_records(tmp_path)}
    md = write_report(tmp_path).read_text()
    rep = representative_record(list(records.values()))
    assert rep is not None
    successes = sorted(s for s, r in records.items() if r["success"])
    if successes:
        assert rep["seed"] == successes[0]
    assert f"Seed {rep['seed']} (" in md
    links = re.findall(r"\]\((representative/[^)]+)\)", md)
    assert "representative/replay.html" in links
    figs = [x for x in links if x.endswith(".png")]
    assert len(figs) == 5
    for rel in figs:
        assert (tmp_path / rel).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<html" in (tmp_path / "representative" / "replay.html").read_text()[:2000].lower()


@pytest.mark.slow
def test_side_by_side_of_real_runs_draws_both_planners_and_the_sweep(tmp_path):
    from catchthrow.config import load_scenario, with_overrides
    from catchthrow.runner.experiment import run_experiment

    base = with_overrides(load_scenario(scenario_name="default"), perception={"mode": "ground_truth"})
    runs = {
        "uct": base,
        "seq_300": with_overrides(base, throw={"planner": "sequential", "sequential_rest_s": 0.3}),
        "seq_050": with_overrides(base, throw={"planner": "sequential", "sequential_rest_s": 0.05}),
    }
    for name, scenario in runs.items():
        run_experiment(scenario, trials=2, base_seed=301, workers=0, out_dir=tmp_path / name, progress=False)
    md = write_report(tmp_path / "uct", vs=[tmp_path / "seq_300", tmp_path / "seq_050"]).read_text()
    assert "## Sweep: cycle-time reduction" in md
    sweep = [line for line in md.splitlines() if line.startswith("| `seq_")]
    assert [row.split("|")[3].strip() for row in sweep] == ["300 ms", "50 ms"]
    assert md.count("## Side by side") == 2
    for name in ("seq_300", "seq_050"):
        png = tmp_path / "uct" / f"fig5_ee_velocity_vs_{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"]({png.name})" in md
    # Seed 301 is thrown by both planners: a paired cycle time, the baseline's longer by its stop and rest.
    c = compare(load_records(tmp_path / "uct"), load_records(tmp_path / "seq_300"))
    assert c["n_paired"] >= 1 and c["cycle_diff_s"]["mean"] < -0.3


def test_eq11_landing_check_finds_a_landing_that_disagrees():
    from catchthrow.planning import ballistics
    from catchthrow.reporting.report import eq11_landing_residual_m

    p_r, v0 = [0.3, 0.7, 0.7], [0.8, -0.9, 1.6]
    point, _ = ballistics.landing(p_r, v0, 0.035)
    rec = {"release": {"p_r_m": p_r, "ball_velocity_mps": v0}, "landing": {"point_m": list(point)}, "target_m": [1.3, 0, 0]}
    assert eq11_landing_residual_m([rec, {"release": None}], 0.035) == (pytest.approx(0.0, abs=1e-12), 1)
    off = dict(rec, landing={"point_m": list(np.asarray(point) + [0.002, 0, 0])})
    worst, n = eq11_landing_residual_m([rec, off], 0.035)
    assert n == 2 and worst == pytest.approx(0.002, abs=1e-9)


def test_palm_tilt_line_counts_caught_and_thrown_per_tilt():
    from catchthrow.reporting.report import palm_tilt_lines

    recs = [
        {"caught": True, "catch_approach_tilt_deg": 20.0, "release": {"t_r_s": 1.0}},
        {"caught": True, "catch_approach_tilt_deg": 20.0, "release": None},
        {"caught": True, "catch_approach_tilt_deg": 0.0, "release": {"t_r_s": 1.0}},
        {"caught": False, "catch_approach_tilt_deg": None, "release": None},
    ]
    (line,) = [x for x in palm_tilt_lines(recs) if x]
    assert line.endswith("+0°: 1 caught, 1 thrown; +20°: 2 caught, 1 thrown.")
    assert palm_tilt_lines([{"caught": False}]) == []
