"""How many launches the grasp selector can catch, and throw on, per ready posture.

Usage: python benchmarks/ready_posture_sweep.py [--scenario_name default]
       [--distances 0.6 0.7 0.8 0.9] [--seeds 20000:20060]

The ready posture puts the ball point where the nominal ball path first comes
within `catch.ready_shoulder_distance_m` of the shoulder. For each distance
this computes the scenario's throw design (ready posture, fixed release),
plans the first catch (from rest, at the perception delay, throw-aware as in
the trials) for every launch, and counts catches, the reasons for the misses,
and the planned catches whose `uct` throw stays within rated joint speed.
The default seeds are disjoint from the trial seeds (300…) and from the
design's own launches (10000…), so the scenario's value is not chosen on the
trials it is judged by. Pure math, no simulation.
"""

import argparse
import collections

import numpy as np

from catchthrow import intercept
from catchthrow.config import load_scenario, with_overrides
from catchthrow.launcher import draw_launch
from catchthrow.throw_design import load_design
from catchthrow.throw_planning import throw_speed_ratio_fn


def count_catches(scenario, distance_m: float, seeds) -> collections.Counter:
    scenario = with_overrides(scenario, catch={"ready_shoulder_distance_m": distance_m})
    base = scenario.base_position_m()
    design = load_design(scenario)
    q_ready = design.q_ready_rad
    throw_ratio = throw_speed_ratio_fn(scenario, design)
    c = scenario.catch
    counts = collections.Counter()
    for seed in seeds:
        launch = draw_launch(scenario, seed)
        plan = intercept.plan_catch(
            intercept.BallPrediction(0.0, launch.position_m, launch.velocity_mps),
            t_now_s=scenario.perception.delay_s,
            q_now_rad=q_ready,
            qd_now_radps=np.zeros(7),
            base_m=base,
            ee_velocity_fraction=c.ee_velocity_fraction,
            min_lead_s=c.min_lead_s,
            speed_fraction_max=c.speed_fraction_max,
            intercept_samples=c.intercept_samples,
            rng=np.random.default_rng([c.selector_seed, seed, 0]),
            q_ready_rad=q_ready,
            throw_speed_ratio=throw_ratio,
        )
        if isinstance(plan, intercept.CatchPlan):
            counts["caught"] += 1
            if throw_ratio is not None and throw_ratio(plan.q_intercept_rad, plan.qd_intercept_radps) <= 1.0:
                counts["throwable"] += 1
        else:
            counts[plan.reason] += 1
    return counts


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario_name", default="default")
    ap.add_argument("--distances", type=float, nargs="+", default=[0.6, 0.7, 0.8, 0.9])
    ap.add_argument("--seeds", default="20000:20060", help="first:end (end excluded)")
    args = ap.parse_args()
    first, end = (int(x) for x in args.seeds.split(":"))
    scenario = load_scenario(scenario_name=args.scenario_name)
    seeds = range(first, end)
    print(f"scenario {scenario.name}, {len(seeds)} launches (seeds {first}–{end - 1})")
    print(f"{'distance_m':>10} {'caught':>7} {'throwable':>10} {'perception_latency':>19} {'workspace_boundary':>19}")
    for d in args.distances:
        n = count_catches(scenario, d, seeds)
        print(
            f"{d:>10.2f} {n['caught']:>7} {n['throwable']:>10} {n['perception_latency']:>19} "
            f"{n['workspace_boundary']:>19}"
        )


if __name__ == "__main__":
    main()
