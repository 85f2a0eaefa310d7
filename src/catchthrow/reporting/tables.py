"""The report's tables: the paper's Tables 3, 4 and 5 with the paper's
values beside this run's, the further metrics, perception, the palm tilts,
and the planner × order table of several runs.

Each table is a list of markdown lines, printed from a summary
(`summary.summarize`); the paper's values are printed, never used.
"""

from __future__ import annotations

from catchthrow.config import Scenario
from catchthrow.records import TrialRecord
from catchthrow.reporting.markdown import fixed, markdown_table, mean_sd, percent, seed_list, wilson_ci
from catchthrow.reporting.summary import TRANSITION_PHASES, summarize

# Failure reasons in the paper's Table 5 order, with the phase they belong to
# and the paper's count (None: not a category in the paper).
FAILURE_ROWS = (
    ("perception_latency", "Perception latency", "Catch", 7),
    ("workspace_boundary", "Workspace boundary", "Catch", 2),
    ("missed_grasp", "Missed grasp (confirmed from the estimate)", "Catch", None),
    ("config_mismatch", "Config mismatch", "Throw", 7),
    ("joint_velocity_limit", "Jt. velocity limit", "Throw", 2),
    ("grasp_slip", "Grasp slip (paper: unclassified)", "—", 1),
    ("bounce_out", "Bounce out (dynamic: left before the grasp held)", "Catch", None),
    ("drop", "Drop (dynamic: fell out of the hand)", "Throw", None),
    ("release_disturbed", "Release disturbed (dynamic: touched after release)", "Release", None),
    ("release_blocked", "Release blocked (dynamic: refused, the hand would meet the ball)", "Release", None),
    ("torque_saturated", "Torque saturated (dynamic)", "Throw", None),
    ("landing_error", "Landing error", "Flight", None),
    ("ball_collision", "Ball collision (a stream: hit by another ball)", "—", None),
    ("controller_lost", "Controller lost (hardware: its commands stopped, the driver held)", "—", None),
    ("sim_error", "Simulation error", "—", None),
)
PAPER_FAILED = 19

# Table 3 of the paper: (mean, SD) in s, or text.
PAPER_TABLE3 = {
    "PRE_GRASP": "0.504 ± 0.031 s",
    "GRASP_ATTEMPT": "0.094 ± 0.018 s",
    "Transition": "< 0.005 s",
    "THROW": "0.251 ± 0.022 s",
    "Active Total": "0.854 s",
    "Post-release": "0.612 ± 0.041 s",
}
PAPER_TABLE4 = {
    "success": "87.3 % (131/150)",
    "catch": "93.3 % (140/150)",
    "throw": "93.6 % (131/140)",
    "landing_error": "41 mm",
    "cycle_time": "0.854 s",
    "transition_latency": "< 5 ms",
    "gamma": "0.31",
}


def table3(s: dict) -> list[str]:
    """Table 3: each phase's duration, mean ± SD over the trials that reached it."""
    ph = s["phases"]
    empty = {"n": 0}

    def row(label, summary, paper, digits=3):
        return [label, mean_sd(summary, digits), str(summary["n"]), paper]

    rows = [
        row("PRE_GRASP", ph.get("PRE_GRASP", empty), PAPER_TABLE3["PRE_GRASP"]),
        row("GRASP_ATTEMPT", ph.get("GRASP_ATTEMPT", empty), PAPER_TABLE3["GRASP_ATTEMPT"]),
        row("Transition (simulated: stop + rest before THROW)", s["transition_gap_s"], PAPER_TABLE3["Transition"]),
    ]
    for name in TRANSITION_PHASES:
        if name in ph:
            rows.append(row(f"  of which {name}", ph[name], "—"))
    tl = s["transition_latency_s"]
    rows.append(
        [
            "Transition latency (wall clock, confirmation → checked throw)",
            mean_sd(tl, 2, 1e3, " ms"),
            str(tl["n"]),
            "< 5 ms",
        ]
    )
    rows.append(row("THROW", ph.get("THROW", empty), PAPER_TABLE3["THROW"]))
    if "RELEASE" in ph:
        rows.append(row("RELEASE (gripper ramp)", ph["RELEASE"], "—"))
    rows.append(
        row("Active Total (cycle time: PRE_GRASP entry → release)", s["cycle_time_s"], PAPER_TABLE3["Active Total"])
    )
    rows.append(row("Post-release", ph.get("POST_RELEASE", empty), PAPER_TABLE3["Post-release"]))
    known = {"PRE_GRASP", "GRASP_ATTEMPT", "THROW", "RELEASE", "POST_RELEASE", *TRANSITION_PHASES}
    for name in sorted(set(ph) - known):
        rows.append(row(name, ph[name], "—"))
    return markdown_table(["Phase", "This run (mean ± SD)", "n trials", "Paper UCT (M)"], rows)


# What the state-written (kinematic) fidelity makes true by construction, beside its numbers.
BY_CONSTRUCTION = {
    "landing_error": "the release velocity is written (eq. 10) and the ball flies eq. (11): 0 by construction",
    "slip": "slip is a rule (m‖a − g‖ > 2μF_grip), not contact",
}


def table4(s: dict, *, mode: str | None = None, idealised: dict | None = None) -> list[str]:
    """Table 4: success, catch and throw rates with their intervals, landing
    error, cycle time, latency, γ. `idealised`: the summary of the same
    planner's state-written (kinematic) run, as a column labelled the paper's
    idealisation, its by-construction numbers marked."""
    le, ct, tl, g = s["landing_error_m"], s["cycle_time_s"], s["transition_latency_s"], s["gamma"]
    rows = [
        ["Overall success", percent(s["success"]), wilson_ci(s["success"]), PAPER_TABLE4["success"]],
        ["Catch rate", percent(s["catch"]), wilson_ci(s["catch"]), PAPER_TABLE4["catch"]],
        ["Throw rate given catch", percent(s["throw"]), wilson_ci(s["throw"]), PAPER_TABLE4["throw"]],
        [
            f"Landing error, mean (caught and thrown, n = {le['n']})",
            fixed(le["mean"], 1, 1e3, " mm"),
            f"median {fixed(le['median'], 1, 1e3, ' mm')}, p95 {fixed(le['p95'], 1, 1e3, ' mm')}",
            PAPER_TABLE4["landing_error"],
        ],
        [
            f"Cycle time, mean (n = {ct['n']})",
            fixed(ct["mean"], 3, 1, " s"),
            f"SD {fixed(ct['sd'], 3, 1, ' s')}",
            PAPER_TABLE4["cycle_time"],
        ],
        [
            f"Transition latency p50 / p99 (wall clock, n = {tl['n']})",
            f"{fixed(tl['median'], 2, 1e3)} / {fixed(tl['p99'], 2, 1e3)} ms",
            f"max {fixed(tl['max'], 2, 1e3, ' ms')}",
            PAPER_TABLE4["transition_latency"],
        ],
        [f"Momentum γ, mean (n = {g['n']})", fixed(g["mean"], 3), f"SD {fixed(g['sd'], 3)}", PAPER_TABLE4["gamma"]],
    ]
    this = "This run" if mode is None else f"This run ({'contact and torque' if mode == 'dynamic' else 'state-written'})"
    header = ["Metric", this, "95 % CI / spread", "Paper UCT (M)"]
    if idealised is None:
        return markdown_table(header, rows)
    i = idealised
    ile = i["landing_error_m"]
    column = [
        percent(i["success"]), percent(i["catch"]), percent(i["throw"]),
        f"{fixed(ile['mean'], 1, 1e3, ' mm')} ¹", fixed(i["cycle_time_s"]["mean"], 3, 1, " s"),
        f"{fixed(i['transition_latency_s']['median'], 2, 1e3)} / {fixed(i['transition_latency_s']['p99'], 2, 1e3)} ms",
        fixed(i["gamma"]["mean"], 3),
    ]
    rows = [row[:3] + [extra] + row[3:] for row, extra in zip(rows, column, strict=True)]
    header = header[:3] + ["State-written (the paper's idealisation)"] + header[3:]
    return markdown_table(header, rows) + [
        "",
        f"¹ In the state-written column {BY_CONSTRUCTION['landing_error']}; {BY_CONSTRUCTION['slip']}. "
        "Its success is the catch and the throw's feasibility alone.",
    ]


def further_metrics(s: dict) -> list[str]:
    """C¹ jump, peak EE acceleration, joint speed and torque ratios, wall time: median and max."""
    def r(label, key, digits, scale=1.0, unit=""):
        x = s[key]
        return [label, str(x["n"]), fixed(x["median"], digits, scale, unit), fixed(x["max"], digits, scale, unit)]

    rows = [
        r("C¹ joint-velocity jump at t_c", "c1_joint_velocity_jump", 4, 1, " rad/s"),
        r("Peak ‖a_EE‖ over the throw", "peak_ee_accel_mps2", 1, 1, " m/s²"),
        r("Max joint speed / rated", "max_joint_speed_ratio", 3),
        r("Max torque / rated (planned throw)", "max_torque_ratio", 3),
        r("Wall time per trial", "wall_time_s", 2, 1, " s"),
    ]
    return markdown_table(["Metric", "n", "median", "max"], rows)


def _palm_tilt_deg(record: TrialRecord) -> float | None:
    return None if record.perception_metrics is None else record.perception_metrics.catch_approach_tilt_deg


def palm_tilt_lines(records: list[TrialRecord]) -> list[str]:
    """How the caught trials' palms were tilted from facing the ball
    (`catch.approach_tilts_deg`), and how many of each were thrown on."""
    caught = [r for r in records if r.caught and _palm_tilt_deg(r) is not None]
    if not caught:
        return []
    parts = []
    for tilt in sorted({float(_palm_tilt_deg(r)) for r in caught}):
        group = [r for r in caught if float(_palm_tilt_deg(r)) == tilt]
        thrown = sum(1 for r in group if r.release is not None)
        parts.append(f"{tilt:+.0f}°: {len(group)} caught, {thrown} thrown")
    return ["", "Palm tilt from facing the oncoming ball, at the catch: " + "; ".join(parts) + "."]


def perception_table(s: dict) -> list[str]:
    """What perception saw and when, and how far off its intercept was."""
    def r(label, key, digits, scale=1.0, unit=""):
        x = s[key]
        return [
            label, str(x["n"]), fixed(x["median"], digits, scale, unit), fixed(x.get("p95"), digits, scale, unit),
            fixed(x["max"], digits, scale, unit),
        ]

    rows = [
        r("Predicted vs true intercept at t_c (caught trials)", "intercept_prediction_error_m", 1, 1e3, " mm"),
        r("Launch → first detection", "perception_t_first_detection_s", 3, 1, " s"),
        r(
            "Launch → usable prediction (camera: published; ground truth: PRE_GRASP entry)",
            "perception_t_usable_prediction_s", 3, 1, " s",
        ),
        r("Frames processed per trial", "perception_frames_seen", 0),
        r("Wall time per frame (render + cloud + fit), median", "perception_frame_wall_ms_p50", 1, 1, " ms"),
    ]
    return [f"Perception mode: {', '.join(f'`{m}`' for m in s['perception_modes'])}.", ""] + markdown_table(
        ["Metric", "n", "median", "p95", "max"], rows
    )


def table5(s: dict) -> list[str]:
    """Table 5: the failures by reason, in the paper's order, with their seeds."""
    rows = []
    listed = set()
    for key, label, phase, paper in FAILURE_ROWS:
        listed.add(key)
        k = s["failures"].get(key, 0)
        rows.append(
            [label, phase, str(k), "—" if paper is None else str(paper), seed_list(s["failure_seeds"].get(key, []))]
        )
    for key in sorted(set(s["failures"]) - listed):
        rows.append([key, "—", str(s["failures"][key]), "—", seed_list(s["failure_seeds"][key])])
    rows.append([f"**Total failed** (of {s['n']})", "", f"**{s['n_failed']}**", f"**{PAPER_FAILED}** (of 150)", ""])
    return markdown_table(["Failure", "Phase", "This run", "Paper (M)", "Seeds"], rows)


def planner_rows(runs: list[tuple[str, Scenario | None, list[TrialRecord]]]) -> list[list[str]]:
    """One row per run: planner × order → success, config_mismatch, cycle
    time, γ, transition latency p99, peak EE acceleration, peak torque / rated."""
    rows = []
    for name, sc, records in runs:
        s = summarize(records)
        n = s["n"]
        mismatch = s["failures"].get("config_mismatch", 0)
        rows.append(
            [
                name,
                "?" if sc is None else sc.throw.planner,
                "?" if sc is None else sc.throw.order,
                "?" if sc is None else sc.perception.mode,
                percent(s["success"]),
                f"{mismatch}/{n}",
                mean_sd(s["cycle_time_s"], 3),
                f"{fixed(s['gamma']['mean'], 3)} ± {fixed(s['gamma']['sd'], 3)}",
                fixed(s["transition_latency_s"]["p99"], 2, 1000, " ms"),
                fixed(s["peak_ee_accel_mps2"]["max"], 1, 1, " m/s²"),
                fixed(s["max_torque_ratio"]["max"], 2),
            ]
        )
    return rows


PLANNER_TABLE_HEADER = [
    "Run", "Planner", "Order", "Perception", "Success", "config_mismatch", "Cycle time (mean ± SD)", "γ (mean ± SD)",
    "Latency p99", "Peak EE accel (max)", "Peak torque / rated (max)",
]

