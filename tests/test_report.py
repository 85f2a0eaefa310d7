"""The report: Tables 3–5 and the side-by-side, from a hand-made trials.jsonl.

The records below are made by hand with round numbers, so every expected
value is worked out here in the comments, not taken from the code under test.
They are typed trial records (`TrialRecord`), written to trials.jsonl as
`to_json_dict` lays them out and read back by the report as `from_json` does.
"""

from __future__ import annotations

import base64
import dataclasses
import json
import math
import re
import struct
from pathlib import Path

import numpy as np
import pytest
import yaml

from catchthrow.config import dump_scenario, load_scenario
from catchthrow.planning.failure import FailureReason
from catchthrow.records import (
    FailureRecord,
    LandingRecord,
    PerceptionRecord,
    PhaseRecord,
    ReleaseRecord,
    TrialRecord,
)
from catchthrow.reporting import report as report_module
from catchthrow.reporting import stats
from catchthrow.reporting.report import write_report
from catchthrow.reporting.representative import representative_record
from catchthrow.reporting.summary import compare, summarize
from catchthrow.runner.rundir import RunDir

TARGET = (1.3, 0.0, 0.0)
# The real runs below: ground truth in the state-written fidelity (the report, not the physics, is checked).
GROUND_TRUTH_KINEMATIC = "{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}"
TOL = 0.041
T_PRE_GRASP_S = 0.1  # when every hand-made trial's PRE_GRASP begins


def load_records(run_dir) -> list[TrialRecord]:
    return RunDir(run_dir).trial_records()


def _record(seed, **fields) -> TrialRecord:
    """A trial record of the default scenario with `fields` set (nothing else measured)."""
    what = {"scenario": "default", "planner": "uct", "order": "cubic", "mode": "kinematic", "perception": "ground_truth"}
    return TrialRecord(seed=seed, **{**what, "target_m": TARGET, "launch": None, **fields})


def _phases(durations: list[tuple[str, float]]) -> tuple[PhaseRecord, ...]:
    """Phases one after another from T_PRE_GRASP_S, each lasting its duration (s)."""
    out, t = [], T_PRE_GRASP_S
    for name, duration in durations:
        out.append(PhaseRecord(name, t, t + duration))
        t += duration
    return tuple(out)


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
    durations = []
    if pre is not None:
        durations.append(("PRE_GRASP", pre))
    if rest is not None:
        durations += [("DECELERATE", rest[0]), ("REST", rest[1])]
    if throw is not None:
        durations.append(("THROW", throw))
    if post is not None:
        durations.append(("POST_RELEASE", post))
    point = None
    if err is not None and landing:
        point = LandingRecord((TARGET[0] + err * 0.6, TARGET[1] - err * 0.8, 0.035), 2.0)
    return _record(
        seed,
        caught=caught,
        transition_latency_s=latency,
        landing=point,
        landing_error_m=err,
        success=success,
        failure=None if reason is None else FailureRecord(FailureReason(reason), f"{reason} in seed {seed}"),
        phases=_phases(durations),
        cycle_time_s=cycle,
        gamma=gamma,
        c1_joint_velocity_jump=0.0 if caught else None,
        wall_time_s=1.0,
    )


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


def _write_run(run_dir, records, *, tolerance_m=TOL, planner="uct", torn=b"", fidelity="kinematic"):
    run_dir.mkdir(parents=True, exist_ok=True)
    scen = {
        "name": "default",
        "throw": {"planner": planner, "order": "cubic"},
        "simulation": {"fidelity": fidelity},
        "perception": {"mode": "ground_truth"},
        "target": {"tolerance_m": tolerance_m},
    }
    (run_dir / "scenario.yaml").write_text(yaml.safe_dump(scen))
    # Completion order is not seed order.
    order = sorted(records, key=lambda r: (r.seed * 7) % 11)
    lines = [r.to_json_dict() for r in order]
    assert [TrialRecord.from_json(json.loads(json.dumps(line))) for line in lines] == order  # whole typed records
    (run_dir / "trials.jsonl").write_bytes(b"".join(json.dumps(line).encode() + b"\n" for line in lines) + torn)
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
        b = dataclasses.replace(r, planner="sequential", gamma=0.0 if r.gamma is not None else None)
        if r.cycle_time_s is not None:
            b = dataclasses.replace(b, cycle_time_s=r.cycle_time_s + 0.4 + extra[r.seed])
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
    mean_b = np.mean([RECORDS[s - 1].cycle_time_s + 0.4 + extra[s] for s in range(1, 8)])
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

    # Ground truth, state-written: the report is what is checked here, not the physics (about 1 s a trial).
    scenario = load_scenario(scenario_name="default", scenario_text=GROUND_TRUTH_KINEMATIC)
    run_experiment(scenario, trials=3, base_seed=300, workers=0, out_dir=tmp_path, progress=False)
    records = {r.seed: r for r in load_records(tmp_path)}
    md = write_report(tmp_path).read_text()
    rep = representative_record(list(records.values()))
    assert rep is not None
    # Whatever the outcomes, the rule picks one seed, and the section is drawn
    # for it (every branch of the rule is exercised on hand-made records in
    # test_representative_record_prefers_a_success_then_a_catch_then_any_trial).
    assert rep.seed == _expected_representative_seed(records.values())
    assert "## Representative trial" in md
    assert f"Seed {rep.seed} (" in md
    links = re.findall(r"\]\((representative/[^)]+)\)", md)
    assert "representative/replay.html" in links
    figs = [x for x in links if x.endswith(".png")]
    assert len(figs) == 5
    for rel in figs:
        assert (tmp_path / rel).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<html" in (tmp_path / "representative" / "replay.html").read_text()[:2000].lower()


def _expected_representative_seed(records) -> int | None:
    """The rule, restated: lowest-seed success, else lowest-seed catch, else lowest seed (with a trace)."""
    with_trace = [r for r in records if r.trace_path]
    for group in ([r for r in with_trace if r.success], [r for r in with_trace if r.caught], with_trace):
        if group:
            return min(r.seed for r in group)
    return None


def test_representative_record_prefers_a_success_then_a_catch_then_any_trial():
    def r(seed, success=False, caught=False, trace=True):
        return _record(seed, success=success, caught=caught, trace_path=f"t{seed}.npz" if trace else None)

    # A success beats lower-seed catches; the lowest success wins; no trace, no pick.
    assert representative_record([r(1, caught=True), r(5, True, True), r(3, True, True), r(2, True, True, False)]).seed == 3
    # No success (e.g. pedestal_2p5, every catch a config_mismatch): the lowest catch.
    assert representative_record([r(1), r(4, caught=True), r(2, caught=True)]).seed == 2
    # Nothing caught: the lowest seed with a trace.
    assert representative_record([r(7), r(6, trace=False), r(9)]).seed == 7
    assert representative_record([r(1, trace=False)]) is None and representative_record([]) is None


def _fake_trace(n: int = 40, base_height_m: float = 1.2) -> dict:
    t = np.arange(n) * 1e-3
    ball = np.column_stack([3.0 - 6.0 * t, np.zeros(n), 2.2 + 2.0 * t - 4.9 * t**2])
    return {
        "t_s": t,
        "q_rad": np.zeros((n, 7)),
        "qd_radps": np.zeros((n, 7)),
        "ee_p_m": np.tile([0.5, 0.0, 1.9], (n, 1)),
        "ee_v_mps": np.zeros((n, 3)),
        "ball_p_m": ball,
        "ball_v_mps": np.gradient(ball, t, axis=0),
        "base_height_m": np.array(base_height_m),
    }


def _write_real_layout_run(run_dir: Path, scenario, records: list[TrialRecord], traces: dict[int, dict]) -> Path:
    """A run directory as run_experiment lays it out (dumped scenario, traces under trials/), by hand."""
    run_dir.mkdir(parents=True)
    (run_dir / "scenario.yaml").write_text(dump_scenario(scenario))
    for seed, trace in traces.items():
        path = run_dir / "trials" / f"seed_{seed:06d}" / "trace.npz"
        path.parent.mkdir(parents=True)
        np.savez_compressed(path, **trace)
    (run_dir / "trials.jsonl").write_text("".join(json.dumps(r.to_json_dict()) + "\n" for r in records))
    return run_dir


@pytest.fixture
def captured_replays(monkeypatch):
    """Stand in for the Meshcat replay (no Drake diagram): record which scenario it was handed."""
    import catchthrow.reporting.replay as replay

    calls = []

    def fake_replay(scenario, trace, out_html, **kw):
        calls.append(scenario)
        Path(out_html).write_text("<html>fake replay</html>")
        return Path(out_html)

    monkeypatch.setattr(replay, "write_replay_html", fake_replay)
    return calls


def test_the_replay_of_a_pedestal_run_gets_the_runs_own_scenario(tmp_path, captured_replays):
    """The report replays a run in the world it was run in. It once reloaded
    scenario.yaml as a file of *named* scenarios, which silently gave the
    default one: a pedestal_2p5 run was replayed on a floor-mounted robot
    with the wrong target. Every catch of pedestal_2p5 fails as
    config_mismatch, so the representative trial is a failed one: it is drawn
    all the same."""
    scenario = load_scenario(scenario_name="pedestal_2p5", scenario_text="perception: {mode: ground_truth}")
    target = tuple(scenario.target_position_m().tolist())
    records = [
        dataclasses.replace(
            _rec(seed, caught=True, success=False, pre=0.5, reason="config_mismatch"), scenario="pedestal_2p5",
            target_m=target, trace_path=f"trials/seed_{seed:06d}/trace.npz",
        )
        for seed in (300, 301)
    ]
    run = _write_real_layout_run(tmp_path / "run", scenario, records, {300: _fake_trace(), 301: _fake_trace()})
    md = write_report(run).read_text()

    (replayed,) = captured_replays
    assert replayed == scenario  # exactly the run's scenario, not the default nor a partial one
    assert replayed.name == "pedestal_2p5" and replayed.robot.base_height_m == 1.2
    assert replayed.target.reference == "base"
    base = replayed.base_position_m()
    assert np.hypot(*(replayed.target_position_m()[:2] - base[:2])) == pytest.approx(2.5)
    assert "# catchthrow report: pedestal_2p5 / uct" in md
    assert "perception `ground_truth`; success tolerance 41 mm." in md
    assert "Seed 300 (failed: config_mismatch): the lowest seed" in md
    assert "Replay: [representative/replay.html](representative/replay.html)." in md
    figs = re.findall(r"\]\((representative/fig[^)]+\.png)\)", md)
    assert len(figs) == 5
    for rel in figs:
        assert (run / rel).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_run_without_its_scenario_gets_figures_but_no_replay(tmp_path, captured_replays):
    """Without scenario.yaml the run's world is unknown: no replay of a stand-in world."""
    scenario = load_scenario(scenario_name="pedestal_2p5")
    records = [dataclasses.replace(_rec(300, caught=True, success=False, reason="config_mismatch"), trace_path="t.npz")]
    run = _write_real_layout_run(tmp_path / "run", scenario, records, {})
    np.savez_compressed(run / "t.npz", **_fake_trace())
    (run / "scenario.yaml").unlink()
    md = write_report(run).read_text()
    assert captured_replays == []
    assert "tolerance assumed 41 mm" in md
    assert "Seed 300 (failed: config_mismatch)" in md and "No replay" in md
    assert len(list((run / "representative").glob("fig*.png"))) == 5
    assert not (run / "representative" / "replay.html").exists()


def test_the_report_reads_a_run_only_through_rundir():
    """One reader of run directories (runner.rundir.RunDir): no file access of
    the report's own, in any of the modules that write its sections, and no
    private helper of the runner."""
    from catchthrow.reporting import header, landing, markdown, representative, side_by_side, summary, tables

    modules = (report_module, header, landing, markdown, representative, side_by_side, summary, tables)
    sources = {m.__name__: Path(m.__file__).read_text() for m in modules}
    for name, source in sources.items():
        for forbidden in ("open(", "read_text(", "read_bytes(", "np.load(", "yaml.", "write_text(", "load_scenario("):
            assert forbidden not in source, (name, forbidden)
    source = "\n".join(sources.values())
    imports = re.findall(r"^from catchthrow\.runner\S* import \(?([^)]*?)\)?$", source, flags=re.M | re.S)
    assert imports and not any(name.strip().startswith("_") for group in imports for name in group.split(","))


def _meshcat_messages(html: str) -> list[bytes]:
    """The scene messages a Meshcat static HTML inlines (msgpack, base64)."""
    return [base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)", html)]


def _set_transform_translation(messages: list[bytes], path: bytes) -> np.ndarray:
    """The translation of the last set_transform of `path` (a 4×4 column-major matrix of float64)."""
    (msg,) = [m for m in messages if b"set_transform" in m and path in m][-1:]
    i = msg.index(b"matrix\xdc\x00\x10") + len(b"matrix\xdc\x00\x10")
    values = [struct.unpack(">d", msg[i + 9 * k + 1 : i + 9 * k + 9])[0] for k in range(16)]
    return np.array(values[12:15])


@pytest.mark.slow
def test_report_of_a_real_pedestal_run_replays_the_pedestal_and_the_base_referenced_target(tmp_path, monkeypatch):
    """A real pedestal_2p5 run (2 ground-truth trials) and its report: the
    replay and the figures of the representative trial show the 1.2 m
    pedestal and the target 2.5 m from the base — not the default world."""
    import catchthrow.reporting.plots as plots
    import catchthrow.reporting.replay as replay
    import catchthrow.reporting.representative as representative
    from catchthrow.runner.experiment import run_experiment

    scenario = load_scenario(scenario_name="pedestal_2p5", scenario_text="perception: {mode: ground_truth}")
    run_experiment(scenario, trials=2, base_seed=300, workers=0, out_dir=tmp_path, progress=False)
    records = load_records(tmp_path)

    replayed, drawn = [], []
    real_replay, real_figures = replay.write_replay_html, plots.trial_figures

    def spy_replay(scen, trace, out_html, **kw):
        replayed.append(scen)
        return real_replay(scen, trace, out_html, **kw)

    def spy_figures(record, trace, out_dir):
        drawn.append((record, trace))
        return real_figures(record, trace, out_dir)

    monkeypatch.setattr(replay, "write_replay_html", spy_replay)
    monkeypatch.setattr(plots, "trial_figures", spy_figures)
    monkeypatch.setattr(representative, "trial_figures", spy_figures)
    md = write_report(tmp_path).read_text()

    # The representative section is drawn even when no trial succeeded.
    expected = _expected_representative_seed(records)
    assert expected is not None and f"Seed {expected} (" in md and "## Representative trial" in md
    rep = next(r for r in records if r.seed == expected)
    if not any(r.success for r in records):
        assert f"Seed {expected} (failed: {rep.failure_reason})" in md

    # The scenario handed to the replay is the run's own.
    (scen,) = replayed
    assert scen == scenario and scen.robot.base_height_m == 1.2
    target, base = scen.target_position_m(), scen.base_position_m()
    assert np.hypot(*(target[:2] - base[:2])) == pytest.approx(2.5)
    # The figures: the trial's trace on the pedestal, its record's target 2.5 m from the base.
    ((fig_record, fig_trace),) = drawn
    assert fig_record.seed == expected and float(fig_trace["base_height_m"]) == 1.2
    assert np.hypot(*(np.asarray(fig_record.target_m)[:2] - base[:2])) == pytest.approx(2.5)

    # The replay HTML itself: a 1.2 m pedestal box under the robot, the target disc where the scenario puts it.
    html = (tmp_path / "representative" / "replay.html").read_text()
    messages = _meshcat_messages(html)
    (pedestal,) = [m for m in messages if b"set_object" in m and b"pedestal_visual" in m]
    assert b"BoxGeometry" in pedestal and b"depth\xcb" + struct.pack(">d", 1.2) in pedestal
    assert _set_transform_translation(messages, b"/pedestal_visual") == pytest.approx([0.0, 0.0, 0.6])
    assert _set_transform_translation(messages, b"/target_visual") == pytest.approx(target + [0.0, 0.0, 0.001])


@pytest.mark.slow
def test_side_by_side_of_real_runs_draws_both_planners_and_the_sweep(tmp_path):
    from catchthrow.config import load_scenario, with_overrides
    from catchthrow.runner.experiment import run_experiment

    base = load_scenario(scenario_name="default", scenario_text=GROUND_TRUTH_KINEMATIC)  # about 1 s a trial
    runs = {
        "uct": base,
        "seq_300": with_overrides(base, throw={"planner": "sequential", "sequential_rest_s": 0.3}),
        "seq_050": with_overrides(base, throw={"planner": "sequential", "sequential_rest_s": 0.05}),
    }
    for name, scenario in runs.items():
        run_experiment(scenario, trials=2, base_seed=301, workers=0, out_dir=tmp_path / name, progress=False)
    md = write_report(tmp_path / "uct", vs=[tmp_path / "seq_300", tmp_path / "seq_050"]).read_text()
    assert "## Sweep: cycle-time reduction" in md
    sweep_part = md[md.index("## Sweep: cycle-time reduction") :].split("\n## ")[0]
    sweep = [line for line in sweep_part.splitlines() if line.startswith("| `seq_")]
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
    from catchthrow.flight import ballistics
    from catchthrow.reporting.landing import eq11_landing_residual_m

    p_r, v0 = (0.3, 0.7, 0.7), (0.8, -0.9, 1.6)
    point, t_land = ballistics.landing(p_r, v0, 0.035)
    q = (0.0,) * 7
    release = ReleaseRecord(t_r_s=1.0, q_r=q, qd_r=q, p_r_m=p_r, v0_planned_mps=v0, ball_velocity_mps=v0)
    rec = _record(1, caught=True, release=release, landing=LandingRecord(tuple(point), 1.0 + t_land))
    assert eq11_landing_residual_m([rec, _record(2, release=None)], 0.035) == (pytest.approx(0.0, abs=1e-12), 1)
    off = dataclasses.replace(rec, landing=LandingRecord(tuple(np.asarray(point) + [0.002, 0, 0]), 1.0 + t_land))
    worst, n = eq11_landing_residual_m([rec, off], 0.035)
    assert n == 2 and worst == pytest.approx(0.002, abs=1e-9)


def test_palm_tilt_line_counts_caught_and_thrown_per_tilt():
    from catchthrow.reporting.tables import palm_tilt_lines

    q, p = (0.0,) * 7, (0.5, 0.0, 1.0)
    release = ReleaseRecord(t_r_s=1.0, q_r=q, qd_r=q, p_r_m=p, v0_planned_mps=p, ball_velocity_mps=p)

    def rec(seed, caught, tilt_deg, released):
        return _record(seed, caught=caught, perception_metrics=PerceptionRecord(catch_approach_tilt_deg=tilt_deg),
                       release=release if released else None)

    recs = [rec(1, True, 20.0, True), rec(2, True, 20.0, False), rec(3, True, 0.0, True), rec(4, False, None, False)]
    (line,) = [x for x in palm_tilt_lines(recs) if x]
    assert line.endswith("+0°: 1 caught, 1 thrown; +20°: 2 caught, 1 thrown.")
    assert palm_tilt_lines([_record(5, caught=False)]) == []


def test_planner_table_counts_each_runs_records(tmp_path):
    """One row per run: its planner and order from scenario.yaml, success and
    config_mismatch counted from its records."""
    a = _write_run(tmp_path / "uct", RECORDS)
    b_records = list(RECORDS)
    b_records[0] = _rec(1, caught=True, success=False, reason="config_mismatch")
    b_records[1] = _rec(2, caught=True, success=False, reason="config_mismatch")
    b = _write_run(tmp_path / "online", b_records, planner="uct_online")
    md = write_report(a, vs=b).read_text()
    assert "## Planner × order" in md
    ra, rb = _row(md, "`uct` (this run)"), _row(md, "`online`")
    n = len(RECORDS)
    k_a = sum(r.success for r in RECORDS)
    k_b = sum(r.success for r in b_records)
    assert ra[1:4] == ["uct", "cubic", "ground_truth"] and rb[1] == "uct_online"
    assert f"({k_a}/{n})" in ra[4] and f"({k_b}/{n})" in rb[4]
    mismatch_a = sum(r.failure_reason == "config_mismatch" for r in RECORDS)
    assert ra[5] == f"{mismatch_a}/{n}"
    assert rb[5] == f"{mismatch_a + 2 - sum(r.failure_reason == 'config_mismatch' for r in RECORDS[:2])}/{n}"


def test_table_4_of_a_dynamic_run_has_the_state_written_run_as_a_labelled_column(tmp_path):
    """A dynamic run reported beside the same planner's kinematic run: Table 4
    gains the state-written column, labelled as the paper's idealisation, its
    by-construction landing error marked; without one, no such column."""
    import dataclasses as dc

    dynamic = [dc.replace(r, mode="dynamic") for r in RECORDS]
    kinematic = [dc.replace(r, landing_error_m=0.0 if r.landing_error_m is not None else None) for r in RECORDS]
    dyn = _write_run(tmp_path / "dynamic", dynamic, fidelity="dynamic")
    kin = _write_run(tmp_path / "state_written", kinematic)
    text = write_report(dyn, vs=[kin]).read_text()
    table = text.split("## Table 4")[1].split("Further metrics")[0]
    header = next(line for line in table.splitlines() if line.startswith("| Metric"))
    assert "This run (contact and torque)" in header and "State-written (the paper's idealisation)" in header
    row = _row(table, "Landing error, mean")
    assert row[1] == "35.7 mm"  # the dynamic run's seven landings: (10 + 20 + 30 + 40 + 20 + 30 + 100) / 7
    assert row[3] == "0.0 mm ¹" and "0 by construction" in table
    assert "`state_written`, the same planner's run" in text
    alone = write_report(_write_run(tmp_path / "alone", dynamic, fidelity="dynamic")).read_text()
    assert "State-written" not in alone.split("## Table 4")[1].split("Further metrics")[0]
