"""Transition latency: time from grasp confirmation to a ready, checked throw
trajectory (the planner's work at GRASP_SUCCESS), over sampled (q_c, q̇_c).

Usage: python benchmarks/transition_latency.py [--samples 1000] [--scenario_name default]
Prints p50/p99 per planner (uct cubic / quintic, sequential cubic), and the
share of samples that pass the limit check. Also times Ruckig on the same boundary problem, side by side.
"""

import argparse
import time

import numpy as np

from catchthrow.config import load_scenario
from catchthrow.planning.design import load_design
from catchthrow.planning.throw import ThrowPlan, plan_sequential_throw, plan_uct_throw
from catchthrow.robot.limits import ACCELERATION_LIMIT_RADPS2, VELOCITY_LIMIT_RADPS


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--scenario_name", default="default")
    args = ap.parse_args()
    scenario = load_scenario(scenario_name=args.scenario_name)
    design = load_design(scenario)
    rng = np.random.default_rng(scenario.random_seed)
    base = np.array(design.catch_states)
    samples = []
    for k in range(args.samples):
        q_c, qd_c = base[k % len(base)]
        samples.append((q_c + rng.normal(scale=0.05, size=7), qd_c + rng.normal(scale=0.05, size=7) * VELOCITY_LIMIT_RADPS))
    print(f"scenario {scenario.name}: {args.samples} samples of (q_c, q̇_c) around {len(base)} design catch states")
    fixed, rest_s = design.fixed_release, scenario.throw.sequential_rest_s
    planners = [
        ("uct", "cubic", lambda q, qd: plan_uct_throw("cubic", 0.0, q, qd, fixed)),
        ("uct", "quintic", lambda q, qd: plan_uct_throw("quintic", 0.0, q, qd, fixed)),
        ("sequential", "cubic", lambda q, qd: plan_sequential_throw("cubic", 0.0, q, qd, fixed, rest_s)),
    ]
    for name, order, plan_fn in planners:
        times, ok = [], 0
        for q_c, qd_c in samples:
            t0 = time.perf_counter()
            plan = plan_fn(q_c, qd_c)
            times.append(time.perf_counter() - t0)
            ok += isinstance(plan, ThrowPlan)
        t = np.array(times) * 1e3
        print(f"  {name:10s} {order:8s} p50 {np.percentile(t, 50):.3f} ms  p99 {np.percentile(t, 99):.3f} ms  "
              f"max {t.max():.3f} ms  feasible {ok}/{len(samples)}")
    try:
        from ruckig import InputParameter, Result, Ruckig, Trajectory
    except ImportError:
        print("  ruckig not installed: pip install ruckig")
        return
    fr = design.fixed_release.release
    times, durations = [], []
    otg = Ruckig(7)
    for q_c, qd_c in samples:
        inp = InputParameter(7)
        inp.current_position = list(q_c)
        inp.current_velocity = list(np.clip(qd_c, -VELOCITY_LIMIT_RADPS, VELOCITY_LIMIT_RADPS))
        inp.current_acceleration = [0.0] * 7
        inp.target_position = list(fr.q_r_rad)
        inp.target_velocity = list(fr.qd_r_radps)
        inp.target_acceleration = [0.0] * 7
        inp.max_velocity = list(VELOCITY_LIMIT_RADPS)
        inp.max_acceleration = list(ACCELERATION_LIMIT_RADPS2 * 4)
        inp.max_jerk = [1e4] * 7
        traj = Trajectory(7)
        t0 = time.perf_counter()
        res = otg.calculate(inp, traj)
        times.append(time.perf_counter() - t0)
        if res in (Result.Working, Result.Finished):
            durations.append(traj.duration)
    t = np.array(times) * 1e3
    print(f"  ruckig (time-optimal, same boundary states) p50 {np.percentile(t, 50):.3f} ms  p99 {np.percentile(t, 99):.3f} ms; "
          f"duration p50 {np.percentile(durations, 50):.3f} s vs the fixed 0.45 s ({len(durations)}/{len(samples)} solved)")


if __name__ == "__main__":
    main()
