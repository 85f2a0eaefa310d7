"""`catchthrow throw-coverage`: the throw planner against the throw oracle,
over a grid of targets and a set of catch states.

Targets: TARGET_DISTANCES_M from the base's vertical axis × bearings
TARGET_BEARINGS_DEG from the base's +x axis (the line to the launcher) × the
floor and a raised table (TARGET_HEIGHTS_M). Catch states: evenly spaced
among the scenario design's own (what the grasp selector produces for the
scenario's launcher). For each (catch state, target) pair:

- the oracle (coverage/throw_oracle.py) says whether any throw lands there;
- the scenario's Level 3 planner (`uct_online`) is given the target at run
  time (`target.throw_to_m`), prepares for the catch state as when a catch
  is committed (ThrowPlanner.prepare), and plans from it, as at t_c;
- the label: `thrown` (the planner throws), `physics` (the planner refuses
  and the oracle finds no throw either), `planner` (the planner refuses
  where the oracle has a witness), or `oracle_miss` (the planner throws
  where the oracle found none: the oracle's search is not a proof).

Rows go to `pairs.jsonl`; `report.md`, the table, and one heat map per
target height are drawn from them (coverage.throw_report).
"""

from __future__ import annotations

import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TARGET_DISTANCES_M = (1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
TARGET_BEARINGS_DEG = (-90.0, -60.0, -30.0, 0.0, 30.0, 60.0, 90.0)
TARGET_HEIGHTS_M = (0.0, 0.4)
CATCH_STATES = 6


@dataclass(frozen=True)
class ThrowCoverageGrid:
    distances_m: tuple[float, ...] = TARGET_DISTANCES_M
    bearings_deg: tuple[float, ...] = TARGET_BEARINGS_DEG
    heights_m: tuple[float, ...] = TARGET_HEIGHTS_M
    catch_states: int = CATCH_STATES

    def targets_m(self, base_m) -> list[tuple[float, float, float]]:
        """(x, y, z) target centres, world frame."""
        out = []
        for z in self.heights_m:
            for d in self.distances_m:
                for b in self.bearings_deg:
                    a = math.radians(b)
                    out.append((float(base_m[0] + d * math.cos(a)), float(base_m[1] + d * math.sin(a)), float(z)))
        return out


def catch_states_of(scenario, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    from catchthrow.planning.design import load_design

    states = load_design(scenario).catch_states
    if not states:
        return []
    picks = sorted({round(k * (len(states) - 1) / max(count - 1, 1)) for k in range(count)})
    return [(np.asarray(states[i][0], float), np.asarray(states[i][1], float)) for i in picks]


def _label(thrown: bool, throwable: bool) -> str:
    if thrown:
        return "thrown" if throwable else "oracle_miss"
    return "planner" if throwable else "physics"


def target_rows(scenario_yaml: str, target_m: tuple[float, float, float], states: list, seed: int) -> list[dict]:
    """Every catch state's row for one target (one worker's share)."""
    from catchthrow.config import scenario_from_yaml, with_overrides
    from catchthrow.coverage.throw_oracle import throwability
    from catchthrow.planning.design import load_design
    from catchthrow.planning.throw import ThrowPlan
    from catchthrow.planning.throw_planner import ScenarioThrowPlanner

    scenario = with_overrides(
        scenario_from_yaml(scenario_yaml), target={"throw_to_m": list(target_m)}, throw={"planner": "uct_online"}
    )
    planner = ScenarioThrowPlanner(scenario, load_design(scenario))
    base, aim = scenario.base_position_m(), scenario.landing_aim_m()
    tail_s = scenario.throw.final_offset_s - scenario.throw.release_offset_s
    distance = round(float(np.hypot(target_m[0] - base[0], target_m[1] - base[1])), 9)
    bearing = math.degrees(math.atan2(target_m[1] - base[1], target_m[0] - base[0]))
    rows = []
    for k, (q_c, qd_c) in enumerate(states):
        q_c, qd_c = np.asarray(q_c, float), np.asarray(qd_c, float)
        answer = throwability(q_c, qd_c, aim, base_m=base, tail_s=tail_s, seed=seed)
        planner.prepare(q_c, qd_c)  # as when the catch is committed: the planned catch state, before t_c
        plan = planner.plan(0.0, q_c, qd_c, np.zeros(7))
        thrown = isinstance(plan, ThrowPlan)
        rows.append({
            "target_m": list(target_m), "distance_m": distance, "bearing_deg": round(bearing, 6),
            "height_m": float(target_m[2]), "catch_state": k, "oracle": answer.reason, "oracle_margin": answer.margin,
            "oracle_order": None if answer.witness is None else answer.witness.order,
            "planner": "thrown" if thrown else plan.reason.value, "label": _label(thrown, answer.throwable),
        })
    return rows


def run_throw_coverage(scenario, grid: ThrowCoverageGrid, out_dir, *, workers: int = 1) -> Path:
    """All pairs into OUT/pairs.jsonl (with the scenario beside it); returns the file."""
    from catchthrow.config import dump_scenario

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "scenario.yaml").write_text(dump_scenario(scenario))
    states = [(q.tolist(), qd.tolist()) for q, qd in catch_states_of(scenario, grid.catch_states)]
    targets = grid.targets_m(scenario.base_position_m())
    text = dump_scenario(scenario)
    rows: list[dict] = []
    if workers <= 1:
        for t in targets:
            rows += target_rows(text, t, states, scenario.random_seed)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for part in pool.map(target_rows, [text] * len(targets), targets, [states] * len(targets),
                                 [scenario.random_seed] * len(targets)):
                rows += part
    path = out / "pairs.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


def summary(rows: list[dict]) -> dict:
    n = len(rows)
    feasible = [r for r in rows if r["oracle"] == "throwable"]
    thrown_of_feasible = sum(r["label"] == "thrown" for r in feasible)
    labels = {k: sum(r["label"] == k for r in rows) for k in ("thrown", "planner", "physics", "oracle_miss")}
    return {
        "pairs": n, "oracle_feasible": len(feasible), "oracle_share": len(feasible) / n if n else 0.0,
        "planner_thrown": sum(r["planner"] == "thrown" for r in rows),
        "planner_share_of_feasible": thrown_of_feasible / len(feasible) if feasible else None,
        "labels": labels,
    }
