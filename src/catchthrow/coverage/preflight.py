"""Said before the run: how many of the scenario's launches can be caught at
all, and how many of those thrown on to its target at all.

A small sample of the scenario's own launches (the first trial seeds) goes
to the two oracles, which are independent of the planners: the catchability
oracle (coverage/catchability.py) for each launch, from the earliest time
the trial's tracker can publish a prediction (`first_prediction_s`), and the
throw oracle (coverage/throw_oracle.py) from the catch state of each
catchable launch's best intercept, to the target the trials throw to. A
share below WARN_BELOW comes with the change that would raise it, read from
the oracles' answers: where the uncatchable balls pass the arm, and why the
throws fail.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from catchthrow.flight.gravity import GRAVITY_MPS2
from catchthrow.robot import kinematics

WARN_BELOW = 0.5
DEFAULT_LAUNCHES = 4
# The catch oracle's intercept times, coarser than its own 10 ms: a sample's
# answer in seconds, not minutes (an uncatchable launch costs the most).
TIME_STEP_S = 0.03
SHOULDER_REACH_M = 1.1  # the ball point's reach from the shoulder (planning.catch's bound)


@dataclass(frozen=True)
class Preflight:
    seeds: list[int]
    catchable: list[bool]
    throwable: list[bool | None]  # None: not asked (the launch is not catchable)
    catch_reasons: list[str]
    throw_reasons: list[str | None]
    warnings: list[str] = field(default_factory=list)

    @property
    def catch_share(self) -> float:
        return sum(self.catchable) / len(self.catchable)

    @property
    def throw_share(self) -> float | None:
        asked = [t for t in self.throwable if t is not None]
        return None if not asked else sum(asked) / len(asked)

    def lines(self) -> list[str]:
        n, c = len(self.catchable), sum(self.catchable)
        t = sum(1 for x in self.throwable if x)
        out = [f"before the run: {c} of {n} sampled launches (seeds {self.seeds[0]}–{self.seeds[-1]}) can be caught "
               f"at all (catch oracle); {t} of those {c} thrown on to the target at all (throw oracle)"]
        return out + [f"warning: {w}" for w in self.warnings]

    def to_dict(self) -> dict:
        return {
            "seeds": self.seeds, "catchable": self.catchable, "throwable": self.throwable,
            "catch_reasons": self.catch_reasons, "throw_reasons": self.throw_reasons,
            "catch_share": self.catch_share, "throw_share": self.throw_share, "warnings": self.warnings,
        }


def _path(p0, v0) -> np.ndarray:
    t = np.linspace(0.0, 3.0, 3001)
    path = p0[None, :] + v0[None, :] * t[:, None] + 0.5 * GRAVITY_MPS2 * t[:, None] ** 2
    return path[path[:, 2] > 0.0]


def _pass_direction(p0, v0, shoulder_m, ready_point_m) -> str:
    """Where a launch's path comes closest to the shoulder, as the change
    that would bring it nearer: 'above' / 'below' / 'beside' / 'short', or,
    for a path within reach, 'left' / 'right' / 'high' / 'low' of where the
    arm waits (the ready posture's ball point)."""
    path = _path(p0, v0)
    if len(path) == 0:
        return "short"
    k = int(np.argmin(np.linalg.norm(path - shoulder_m, axis=1)))
    d = path[k] - shoulder_m
    if np.linalg.norm(d) <= SHOULDER_REACH_M:
        off = path[int(np.argmin(np.linalg.norm(path - ready_point_m, axis=1)))] - ready_point_m
        if abs(off[1]) >= abs(off[2]):
            return "left" if off[1] > 0 else "right"
        return "high" if off[2] > 0 else "low"
    if k == len(path) - 1 and path[k][0] > shoulder_m[0]:
        return "short"
    if abs(d[1]) > max(abs(d[2]), 0.3):
        return "beside"
    return "above" if d[2] > 0 else "below"


_CATCH_ADVICE = {
    "above": "they pass above the arm's reach: a flatter launch (lower elevation) or a slower ball",
    "below": "they pass below the arm's reach: a steeper elevation or a faster ball",
    "beside": "they pass beside the arm: an azimuth aimed at the robot",
    "short": "they land short of the arm: a faster ball or a steeper elevation",
}
_LATE = ("they come within reach, but the arm cannot get there from where it waits in time: aim them {} "
         "(or give the ball more flight time: a launcher farther away, a higher arc)")
_CATCH_ADVICE |= {
    "left": _LATE.format("further right of the robot (+y is left; azimuth smaller)"),
    "right": _LATE.format("further left of the robot (+y is left; azimuth larger)"),
    "high": _LATE.format("lower (elevation smaller, or a slower ball)"),
    "low": _LATE.format("higher (elevation larger, or a faster ball)"),
}


def first_prediction_s(scenario) -> float:
    """The earliest the trial's tracker can publish a prediction after launch: the
    min_detections-th frame (camera, mocap) plus its processing delay, or the ground truth's
    delay. A lower bound (a noisy track may take longer): the sample errs towards catchable."""
    p = scenario.perception
    if p.mode == "camera":
        return (p.min_detections - 1) / p.frame_rate_hz + p.processing_delay_s
    if p.mode == "mocap":
        return (p.min_detections - 1) / p.mocap_rate_hz + p.mocap_latency_s
    return p.delay_s


def preflight(scenario, seeds, *, oracle_seed: int | None = None) -> Preflight:
    """The two oracles on the launches of `seeds` (the scenario's own draws)."""
    from catchthrow.config.launcher import draw_launch
    from catchthrow.coverage.catchability import catchability
    from catchthrow.coverage.grid import cone_half_angle_deg
    from catchthrow.coverage.throw_oracle import throwability
    from catchthrow.planning.design import load_design

    base = scenario.base_position_m()
    q_ready = load_design(scenario).q_ready_rad
    aim = scenario.landing_aim_m()
    tail_s = scenario.throw.final_offset_s - scenario.throw.release_offset_s
    shoulder = base + np.array([0.0, 0.0, kinematics.MDH_D_M[0]])
    ready_point = kinematics.point_position(q_ready) + base
    catchable, throwable, catch_reasons, throw_reasons, passes = [], [], [], [], []
    for seed in seeds:
        launch = draw_launch(scenario, seed)
        answer = catchability(
            launch.position_m, launch.velocity_mps, base_m=base, q_ready_rad=q_ready,
            t_first_prediction_s=first_prediction_s(scenario),
            ee_velocity_fraction=scenario.catch.ee_velocity_fraction,
            cone_half_angle_deg=cone_half_angle_deg(scenario), time_step_s=TIME_STEP_S,
        )
        catchable.append(answer.catchable)
        catch_reasons.append(answer.reason)
        if not answer.catchable:
            passes.append(_pass_direction(np.asarray(launch.position_m), np.asarray(launch.velocity_mps), shoulder,
                                          ready_point))
            throwable.append(None)
            throw_reasons.append(None)
            continue
        throw = throwability(
            answer.best.q_rad, answer.best.qd_radps, aim, base_m=base, tail_s=tail_s,
            seed=scenario.random_seed if oracle_seed is None else oracle_seed,
        )
        throwable.append(throw.throwable)
        throw_reasons.append(throw.reason)
    result = Preflight(list(seeds), catchable, throwable, catch_reasons, throw_reasons)
    result.warnings.extend(_warnings(result, passes, scenario))
    return result


def _warnings(p: Preflight, passes: list[str], scenario) -> list[str]:
    out = []
    if p.catch_share < WARN_BELOW:
        common = max(sorted(set(passes)), key=passes.count)
        out.append(f"only {p.catch_share:.0%} of the launches can be caught; most of the others: {_CATCH_ADVICE[common]}")
    share = p.throw_share
    if share is not None and share < WARN_BELOW:
        failed = [r for r in p.throw_reasons if r not in (None, "throwable")]
        target = scenario.target_position_m()
        distance = float(np.hypot(*(target[:2] - scenario.base_position_m()[:2])))
        if failed and all(r in ("beyond_range", "beyond_speed") for r in failed):
            why = (f"no release within {0.95:.0%} of rated joint speed lands {distance:.2f} m from the base: "
                   "a target closer to the robot")
        else:
            why = "a target closer to the robot, or nearer the bearing the balls are caught at"
        out.append(f"only {share:.0%} of the catchable launches can be thrown on to the target: {why}")
    return out


def cached_preflight(scenario, seeds) -> Preflight:
    """`preflight`, kept in the design cache (the design's own file cache,
    `planning.design._cached`: atomic, and computed once by processes that
    ask at the same time): keyed by the design's key (every design input and
    the design code), the run-time target, the seeds, the first prediction's
    time and the oracles' code, so a resumed or repeated run asks once."""
    import hashlib
    import json
    from pathlib import Path

    from catchthrow.planning.design import _cached, cache_dir, code_fingerprint_of_source, design_key

    h = hashlib.sha256()
    h.update(design_key(scenario).encode())
    h.update(json.dumps([list(scenario.target.throw_to_m), [int(s) for s in seeds], first_prediction_s(scenario)]).encode())
    here = Path(__file__).parent
    for name in ("preflight.py", "catchability.py", "throw_oracle.py"):
        h.update(code_fingerprint_of_source((here / name).read_text()).encode())
    return _cached(
        cache_dir() / f"preflight_{h.hexdigest()[:16]}.json", scenario, True,
        lambda: preflight(scenario, list(seeds)),
        lambda result: {"preflight": result.to_dict()},
        lambda d: Preflight(*(d["preflight"][k] for k in (
            "seeds", "catchable", "throwable", "catch_reasons", "throw_reasons", "warnings"))),
    )
