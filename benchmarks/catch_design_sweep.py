"""How many launches the grasp selector can catch, and throw on, per setting.

Usage:
    python benchmarks/catch_design_sweep.py --vary catch.ready_shoulder_distance_m=0.6,0.7,0.8,0.9
    python benchmarks/catch_design_sweep.py --vary catch.ramp_fraction=0,0.2,0.25,0.33 \\
        --set 'catch.approach_tilts_deg=[0]' --t_plan_s 0.031 0.125

For each value of the varied key (on top of the scenario and any `--set`)
this computes the scenario's throw design (ready posture, fixed release),
plans the first catch for every launch from rest in the ready posture at each
planning time (`--t_plan_s`: the ground-truth delay 0.031 s, and 0.125 s,
when the camera's first usable prediction reaches the selector), throw-aware
as in the trials, and counts catches, the reasons for the misses, and the
planned catches whose `uct` throw stays within rated joint speed. Values are
YAML (a number, a list). The default seeds (20000–20059) are disjoint from
the trial seeds (300…) and from the design's own launches (10000…), so a
scenario value is not chosen on the trials it is judged by. Pure math, no
simulation; the exact launch state is the prediction.
"""

import argparse
import collections
import time

import numpy as np
import yaml

from catchthrow.config import load_scenario, with_overrides
from catchthrow.config.launcher import draw_launch
from catchthrow.planning import catch as catch_planner
from catchthrow.planning.design import load_design
from catchthrow.planning.throw import throw_speed_ratio_fn


def _override(scenario, key: str, value):
    section, field = key.split(".", 1)
    return with_overrides(scenario, **{section: {field: value}})


def count_catches(scenario, seeds, t_plan_s: float) -> collections.Counter:
    base = scenario.base_position_m()
    design = load_design(scenario)
    q_ready = design.q_ready_rad
    throw_ratio = throw_speed_ratio_fn(scenario, design)
    c = scenario.catch
    counts = collections.Counter()
    for seed in seeds:
        launch = draw_launch(scenario, seed)
        start = time.perf_counter()
        plan = catch_planner.plan_catch_for(
            c,
            catch_planner.BallPrediction(0.0, launch.position_m, launch.velocity_mps),
            t_now_s=t_plan_s,
            q_now_rad=q_ready,
            qd_now_radps=np.zeros(7),
            base_m=base,
            rng=np.random.default_rng([c.selector_seed, seed, 0]),
            q_ready_rad=q_ready,
            throw_speed_ratio=throw_ratio,
        )
        counts["plan_ms"] += 1e3 * (time.perf_counter() - start)
        if isinstance(plan, catch_planner.CatchPlan):
            counts["caught"] += 1
            if throw_ratio is not None and throw_ratio(plan.q_intercept_rad, plan.qd_intercept_radps) <= 1.0:
                counts["throwable"] += 1
        else:
            counts[plan.reason] += 1
    return counts


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario_name", default="default")
    ap.add_argument("--vary", required=True, help="section.key=v1,v2,... (values are YAML)")
    ap.add_argument("--set", action="append", default=[], help="section.key=value applied to every row")
    ap.add_argument("--t_plan_s", type=float, nargs="+", default=[0.031, 0.125])
    ap.add_argument("--seeds", default="20000:20060", help="first:end (end excluded)")
    args = ap.parse_args()
    first, end = (int(x) for x in args.seeds.split(":"))
    scenario = load_scenario(scenario_name=args.scenario_name)
    for item in args.set:
        key, value = item.split("=", 1)
        scenario = _override(scenario, key, yaml.safe_load(value))
    key, values = args.vary.split("=", 1)
    # Split on commas outside brackets so list values can be varied.
    values = yaml.safe_load(f"[{values}]")
    seeds = range(first, end)
    print(f"scenario {scenario.name}, {len(seeds)} launches (seeds {first}–{end - 1}), set {args.set or '—'}")
    print(f"{key:>32} {'t_plan_s':>8} {'caught':>7} {'throwable':>10} {'perception_latency':>19} "
          f"{'workspace_boundary':>19} {'plan_ms_mean':>12}")
    for value in values:
        varied = _override(scenario, key, value)
        for t_plan in args.t_plan_s:
            n = count_catches(varied, seeds, t_plan)
            print(
                f"{str(value):>32} {t_plan:>8.3f} {n['caught']:>7} {n['throwable']:>10} "
                f"{n['perception_latency']:>19} {n['workspace_boundary']:>19} {n['plan_ms'] / len(seeds):>12.1f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
