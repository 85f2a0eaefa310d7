"""Transition latency: time from grasp confirmation to a ready, checked throw
trajectory (the planner's work at GRASP_SUCCESS), over sampled (q_c, q̇_c).

Usage:
    python benchmarks/transition_latency.py [--samples 1000] [--scenario_name default] [--busy_workers 2 [--busy_nice 19]] [--cold]
    python benchmarks/transition_latency.py --target_m X,Y,Z [--samples 200]   # a target given at run time

Prints p50/p99/max per planner × order (uct, uct_library, uct_online with
cubic / quintic / ruckig, sequential cubic), the cubic build and check
alone, and the share of samples whose throw passes the limit check; Ruckig
alone on the fixed release's boundary problem beside them. The samples are the design's catch states perturbed
(0.05 rad, 5 % of rated speed), seeded by the scenario. With
--busy_workers N, N trial workers run an experiment beside the benchmark
for its whole duration (the condition the paper's 5 ms budget must hold in).
With --cold, the processor's caches are evicted before each sample, as a
trial's single transition finds them.
"""

import argparse
import dataclasses as dc
import gc
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from catchthrow.config import load_scenario
from catchthrow.planning import online_release, ruckig_segment
from catchthrow.planning.design import load_design
from catchthrow.planning.throw import ThrowPlan, plan_sequential_throw, plan_throw, uct_segment
from catchthrow.robot.limits import POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS

ORDERS = ("cubic", "quintic", "ruckig")


def _samples(design, n, rng):
    base = design.catch_states
    out = []
    for k in range(n):
        q_c, qd_c = base[k % len(base)]
        out.append((q_c + rng.normal(scale=0.05, size=7), qd_c + rng.normal(scale=0.05, size=7) * VELOCITY_LIMIT_RADPS))
    return out


# --cold: this many bytes written before each sample, more than the
# processor's caches hold (a trial's transition runs once, after a second of
# simulation has been through them).
_EVICT_BYTES = 64 * 2**20
_EVICT = None


def _evict_caches() -> None:
    global _EVICT
    if _EVICT is None:
        _EVICT = np.zeros(_EVICT_BYTES // 8)
    _EVICT += 1.0


def _time(plan_fn, samples, cold: bool = False, passed=lambda plan: isinstance(plan, ThrowPlan)):
    """(times in ms, how many results `passed`)."""
    times, ok = [], 0
    for q_c, qd_c in samples:
        if cold:
            _evict_caches()
        t0 = time.perf_counter()
        plan = plan_fn(q_c, qd_c)
        times.append(time.perf_counter() - t0)
        ok += bool(passed(plan))
    return np.array(times) * 1e3, ok


def _row(name, t, ok, n):
    print(f"  {name:24s} p50 {np.percentile(t, 50):6.3f} ms  p99 {np.percentile(t, 99):6.3f} ms  "
          f"max {t.max():6.3f} ms  feasible {ok}/{n}")


def _busy(n: int, scenario_name: str, nice: int):
    """Start an experiment with n workers beside the benchmark (at `nice`);
    wait until its trials run."""
    out = tempfile.mkdtemp(prefix="busy_")
    proc = subprocess.Popen(
        [sys.executable, "-m", "catchthrow.cli", "experiment", "--scenario_name", scenario_name,
         "--trials", "400", "--seed", "5000", "--workers", str(n), "--out", os.path.join(out, "run")],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        preexec_fn=(lambda: os.nice(nice)) if nice else None,
    )
    time.sleep(20)  # the workers start and build their diagrams
    return proc


def _run_time_target(scenario, target_m, args) -> int:
    """`uct_library` and `uct_online` (cubic) with the target given at run time: each sample's
    release prepared first (ThrowPlanner.prepare, untimed: it runs before t_c), then the
    transition timed. Also the preparation's own wall time."""
    from catchthrow.config import with_overrides
    from catchthrow.planning.throw_planner import ScenarioThrowPlanner

    rng = np.random.default_rng(scenario.random_seed)
    fixed_design = load_design(scenario)
    samples = _samples(fixed_design, args.samples, rng)
    gc.freeze()
    busy = _busy(args.busy_workers, args.scenario_name, args.busy_nice) if args.busy_workers else None
    try:
        print(f"scenario {scenario.name}, target {target_m} given at run time: {args.samples} samples; "
              f"{args.busy_workers} trial workers busy beside")
        for planner_name in ("uct_library", "uct_online"):
            s = with_overrides(scenario, target={"throw_to_m": target_m}, throw={"planner": planner_name})
            planner = ScenarioThrowPlanner(s, load_design(s))
            planner.warm_up()
            times, prepare, ok = [], [], 0
            for q_c, qd_c in samples:
                t0 = time.perf_counter()
                planner.prepare(q_c, qd_c)
                t1 = time.perf_counter()
                plan = planner.plan(0.0, q_c, qd_c, np.zeros(7))
                times.append(time.perf_counter() - t1)
                prepare.append(t1 - t0)
                ok += isinstance(plan, ThrowPlan)
            _row(f"{planner_name} cubic", np.array(times) * 1e3, ok, len(samples))
            _row("  its preparation", np.array(prepare) * 1e3, ok, len(samples))
    finally:
        if busy is not None:
            busy.terminate()
            busy.wait()
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--scenario_name", default="default")
    ap.add_argument("--busy_workers", type=int, default=0)
    ap.add_argument("--cold", action="store_true",
                    help="evict the processor's caches before each sample (as a trial's one transition finds them)")
    ap.add_argument("--busy_nice", type=int, default=0,
                    help="niceness of the busy workers (19: below the planner, as a real-time planner runs)")
    ap.add_argument("--target_m", default=None,
                    help="X,Y,Z: the Level 3 planners only, throwing to this run-time target (each sample prepared first)")
    args = ap.parse_args()
    scenario = load_scenario(scenario_name=args.scenario_name)
    if args.target_m:
        return _run_time_target(scenario, [float(x) for x in args.target_m.split(",")], args)
    rng = np.random.default_rng(scenario.random_seed)
    designs = {}
    for planner in ("uct", "uct_library", "uct_online"):
        for order in ORDERS:
            s = dc.replace(scenario, throw=dc.replace(scenario.throw, planner=planner, order=order))
            d = load_design(s)
            if d.library is not None:
                online_release.warm_up(d.library, order)
            designs[planner, order] = (s, d)
    fixed_design = designs["uct", "cubic"][1]
    samples = _samples(fixed_design, args.samples, rng)
    gc.freeze()  # as a trial worker does once its simulation stack is loaded
    busy = _busy(args.busy_workers, args.scenario_name, args.busy_nice) if args.busy_workers else None
    try:
        print(f"scenario {scenario.name}: {args.samples} samples of (q_c, q̇_c) around "
              f"{len(fixed_design.catch_states)} design catch states; {args.busy_workers} trial workers busy beside"
              + (f" (nice {args.busy_nice})" if args.busy_workers and args.busy_nice else "")
              + ("; caches evicted before each sample" if args.cold else ""))
        for (planner, order), (s, d) in designs.items():
            t, ok = _time(lambda q, qd, s=s, d=d: plan_throw(s, d, 0.0, q, qd, np.zeros(7)), samples, args.cold)
            _row(f"{planner} {order}", t, ok, len(samples))
        fixed, rest_s = fixed_design.fixed_release, scenario.throw.sequential_rest_s
        t, ok = _time(lambda q, qd: plan_sequential_throw("cubic", 0.0, q, qd, fixed, rest_s), samples, args.cold)
        _row("sequential cubic", t, ok, len(samples))
        # The cubic build and check alone (uct's segment and its exact limit
        # check, no report or classification of a rejected throw).
        def build_and_check(q_c, qd_c):
            traj, _ = uct_segment("cubic", 0.0, q_c, qd_c, fixed)
            return traj.within_limits(POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS)

        t, ok = _time(build_and_check, samples, args.cold, passed=bool)
        _row("cubic build + check", t, ok, len(samples))
        # Ruckig alone, on the fixed release's boundary problem (no conversion, no check).
        q_r, qd_r = np.array(fixed.release.q_r_rad), np.array(fixed.release.qd_r_radps)
        times, durations = [], []
        for q_c, qd_c in samples:
            qd_c = np.clip(qd_c, -0.95 * VELOCITY_LIMIT_RADPS, 0.95 * VELOCITY_LIMIT_RADPS)
            t0 = time.perf_counter()
            try:
                durations.append(ruckig_segment.to_release(q_c, qd_c, np.zeros(7), q_r, qd_r).duration)
            except ruckig_segment.RuckigUnsolved:
                pass
            times.append(time.perf_counter() - t0)
        t = np.array(times) * 1e3
        print(f"  {'Ruckig alone':24s} p50 {np.percentile(t, 50):6.3f} ms  p99 {np.percentile(t, 99):6.3f} ms  "
              f"solved {len(durations)}/{len(samples)}, duration p50 {np.median(durations):.3f} s "
              f"vs the fixed {fixed.release_offset_s:.2f} s")
    finally:
        if busy is not None:
            busy.terminate()
            busy.wait()


if __name__ == "__main__":
    sys.exit(main())
