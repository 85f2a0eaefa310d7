"""Catch planning: where and when to meet the ball, and the motion there.

Pure math. Given a predicted ball path (eq. 11 from an estimated state) and
the arm's current planned state, pick an intercept time t_i on the path the
arm can reach within its rated limits, solve IK for the ball point p_GB with
the palm facing the oncoming ball (or tilted from it by one of the scenario's
`catch.approach_tilts_deg`), give the gripper a velocity that moves
with the ball (a fraction of the ball's velocity, so q̇_c ≠ 0), and build the
C¹ motion: current state → intercept state → follow-through to rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catchthrow.planning.failure import FailureReason
from catchthrow.planning.hermite import CubicHermiteTrajectory
from catchthrow.planning.prediction import BallPrediction
from catchthrow.robot.ik import min_norm_joint_velocity, solve_catch_ik
from catchthrow.robot.limits import POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS

# Seed for the ready-posture IK: elbow up, hand out towards the launcher side.
_READY_SEED_RAD = np.array([1.0, 0.5, 0.2, -1.3, 0.9, -1.5, 0.0])
SHOULDER_HEIGHT_M = 0.36
# The ball point can be at most ~1.1 m from the shoulder; keep clear of full
# stretch (singular) and of the robot's own body.
MAX_REACH_M = 1.05
MIN_REACH_M = 0.35
MIN_HEIGHT_ABOVE_BASE_M = 0.15
FOLLOW_THROUGH_S = 0.2
# Throw-aware intercept choice: a planned catch whose throw would need more
# than this share of rated joint speed leaves room for tracking error only
# below it; such intercepts lose to any that stays under it.
THROW_RATIO_TARGET = 0.97
THROW_INFEASIBLE_PENALTY = 10.0
# Among otherwise equal intercepts, the palm facing the ball squarely wins.
TILT_PENALTY_PER_RAD = 0.1


@dataclass(frozen=True)
class CatchPlan:
    t_plan_s: float
    t_intercept_s: float
    q_intercept_rad: np.ndarray
    qd_intercept_radps: np.ndarray
    p_intercept_m: np.ndarray  # world
    trajectory: CubicHermiteTrajectory
    peak_speed_ratio: float
    approach_tilt_deg: float = 0.0  # palm tilt from facing the oncoming ball


@dataclass(frozen=True)
class NoCatch:
    reason: FailureReason  # WORKSPACE_BOUNDARY or PERCEPTION_LATENCY
    message: str


def reachable_times(prediction: BallPrediction, base_m, t_from_s: float, t_to_s: float, n: int = 400):
    """Times in [t_from, t_to] at which the predicted ball is in the catch zone."""
    t = np.linspace(t_from_s, t_to_s, n)
    p = prediction.position(t) - np.asarray(base_m)[None, :]
    shoulder = p - np.array([0.0, 0.0, SHOULDER_HEIGHT_M])
    r = np.linalg.norm(shoulder, axis=1)
    ok = (r <= MAX_REACH_M) & (r >= MIN_REACH_M) & (p[:, 2] >= MIN_HEIGHT_ABOVE_BASE_M) & (p[:, 0] > 0.2)
    return t[ok]


def ready_posture(prediction: BallPrediction, base_m, shoulder_distance_m: float) -> np.ndarray:
    """Where the arm waits: ball point on the nominal path where it first
    comes within `shoulder_distance_m` of the shoulder, palm facing the ball.

    Derived from the scenario's nominal launch (not written by hand), so a
    pedestal or a moved launcher moves the ready posture with it.
    """
    base_m = np.asarray(base_m, float)
    t = np.linspace(prediction.t0_s, prediction.t0_s + 2.0, 2001)
    p = prediction.position(t) - base_m[None, :]
    r = np.linalg.norm(p - np.array([0.0, 0.0, SHOULDER_HEIGHT_M]), axis=1)
    inside = np.flatnonzero(r <= shoulder_distance_m)
    i = inside[0] if inside.size else int(np.argmin(r))
    v = prediction.velocity(t[i])
    seed = _READY_SEED_RAD.copy()
    seed[0] = np.arctan2(p[i, 1], p[i, 0])
    ik = solve_catch_ik(p[i], -v / np.linalg.norm(v), seed, seed, max_iterations=400)
    return ik.q_rad


def catch_motion(t_now, q_now, qd_now, t_i, q_i, qd_i, ramp_fraction: float = 0.0):
    """C¹ motion: (t_now, q_now, q̇_now) → (t_i, q_i, q̇_i) → rest FOLLOW_THROUGH_S later.

    `ramp_fraction` a = 0: one cubic Hermite segment to the intercept (its
    speed peaks at 1.5× the mean from rest). a in (0, 0.5]: per joint a
    trapezoidal velocity profile, linear ramps over the first and last a·T
    and a constant cruise between, as three Hermite segments that reproduce
    it exactly (each phase is a quadratic). The cruise speed is
    (Δq/T − a(q̇_now + q̇_i)/2)/(1 − a), so from rest the peak is 1/(1 − a)
    of the mean and the peak acceleration Δq/(a(1 − a)T²), against the
    cubic's 6 Δq/T² (a = 0.25: 1.33× the mean, 5.3 Δq/T²).
    The follow-through decelerates linearly to rest.
    """
    q_now, qd_now = np.asarray(q_now, float), np.asarray(qd_now, float)
    q_end = q_i + qd_i * FOLLOW_THROUGH_S / 2  # linear deceleration to rest
    tail = ([t_i, t_i + FOLLOW_THROUGH_S], [q_i, q_end], [qd_i, np.zeros(7)])
    if ramp_fraction <= 0.0:
        return CubicHermiteTrajectory([t_now] + tail[0], [q_now] + tail[1], [qd_now] + tail[2])
    a = float(ramp_fraction)
    T = t_i - t_now
    v_cruise = ((q_i - q_now) / T - a * (qd_now + qd_i) / 2) / (1 - a)
    t1, q1 = t_now + a * T, q_now + (qd_now + v_cruise) / 2 * (a * T)
    times, qs, qds = [t_now, t1], [q_now, q1], [qd_now, v_cruise]
    if a < 0.5:  # a cruise phase (at a = 0.5 the two ramps meet)
        times.append(t_i - a * T)
        qs.append(q1 + v_cruise * (1 - 2 * a) * T)
        qds.append(v_cruise)
    return CubicHermiteTrajectory(times + tail[0], qs + tail[1], qds + tail[2])


def tilted_axis(approach: np.ndarray, toward: np.ndarray, tilt_rad: float) -> np.ndarray | None:
    """`approach` rotated by tilt_rad in the plane it spans with `toward`
    (positive: towards `toward`); None when that plane is undefined
    (`toward` parallel to `approach`) and the tilt is not zero."""
    if tilt_rad == 0.0:
        return approach
    n = np.cross(approach, toward)
    norm = np.linalg.norm(n)
    if norm < 1e-9 * max(np.linalg.norm(toward), 1e-12):
        return None
    n /= norm
    # Rodrigues with n ⟂ approach.
    return np.cos(tilt_rad) * approach + np.sin(tilt_rad) * np.cross(n, approach)


def plan_catch(
    prediction: BallPrediction,
    *,
    t_now_s: float,
    q_now_rad: np.ndarray,
    qd_now_radps: np.ndarray,
    base_m: np.ndarray,
    ee_velocity_fraction: float,
    min_lead_s: float,
    speed_fraction_max: float,
    intercept_samples: int,
    rng: np.random.Generator,
    q_ready_rad: np.ndarray,
    horizon_s: float = 2.0,
    throw_speed_ratio=None,
    ramp_fraction: float = 0.0,
    approach_tilts_deg=(0.0,),
    throw_state_delay_s: float = 0.0,
) -> CatchPlan | NoCatch:
    """Best reachable intercept from the current planned arm state.

    The score is the catch motion's peak joint-speed ratio (lower is
    gentler), plus a small pull towards the ready posture so intercepts stay
    in the zone the throw is planned from. With `throw_speed_ratio`
    (a function of the catch state (q_c, q̇_c) giving the peak joint-speed
    ratio of the throw that would follow), intercepts whose throw stays
    within rated speed are preferred: a catch that cannot be thrown on is
    chosen only when no other can be reached.

    At every intercept time the palm faces the oncoming ball, or is tilted
    by each of `approach_tilts_deg` from that direction in the plane of the
    approach axis and the shoulder-to-ball line (positive: the wrist moves
    towards the shoulder, folding the elbow). The tilt is the only freedom
    that changes the elbow angle at a given ball point, and so the gap to
    the fixed release state.
    """
    base_m = np.asarray(base_m, float)
    in_zone = reachable_times(prediction, base_m, t_now_s, t_now_s + horizon_s)
    if in_zone.size == 0:
        return NoCatch(FailureReason.WORKSPACE_BOUNDARY, "the predicted ball path never enters the catch zone")
    t_lo = max(in_zone[0], t_now_s + min_lead_s)
    t_hi = in_zone[-1]
    if t_lo > t_hi:
        return NoCatch(
            FailureReason.PERCEPTION_LATENCY,
            f"the ball leaves the catch zone at t = {t_hi:.3f} s, before the earliest reachable intercept "
            f"t = {t_lo:.3f} s (planning at t = {t_now_s:.3f} s)",
        )
    candidates = np.linspace(t_lo, t_hi, intercept_samples)
    best: CatchPlan | None = None
    best_score = np.inf
    worst_reason = FailureReason.WORKSPACE_BOUNDARY
    tilts_rad = np.deg2rad(np.asarray(approach_tilts_deg, float))
    prev_q = [np.asarray(q_ready_rad, float)] * len(tilts_rad)  # warm start per tilt
    shoulder_m = np.array([0.0, 0.0, SHOULDER_HEIGHT_M])
    for t_i in candidates:
        p_world = prediction.position(t_i)
        v_ball = prediction.velocity(t_i)
        facing = -v_ball / np.linalg.norm(v_ball)
        for k, tilt_rad in enumerate(tilts_rad):
            approach = tilted_axis(facing, p_world - base_m - shoulder_m, tilt_rad)
            if approach is None:
                continue
            ik = solve_catch_ik(p_world - base_m, approach, prev_q[k], q_ready_rad, max_iterations=60)
            if not ik.converged:
                # One seeded restart near the ready posture.
                q_try = q_ready_rad + rng.normal(scale=0.3, size=7)
                ik = solve_catch_ik(p_world - base_m, approach, q_try, q_ready_rad, max_iterations=100)
                if not ik.converged:
                    continue
            prev_q[k] = ik.q_rad
            qd_i = min_norm_joint_velocity(ik.q_rad, ee_velocity_fraction * v_ball)
            if np.any(np.abs(qd_i) > speed_fraction_max * VELOCITY_LIMIT_RADPS):
                continue
            traj = catch_motion(t_now_s, q_now_rad, qd_now_radps, t_i, ik.q_rad, qd_i, ramp_fraction)
            violations = traj.limit_violations(POSITION_LIMIT_RAD, speed_fraction_max * VELOCITY_LIMIT_RADPS)
            if violations:
                worst_reason = FailureReason.PERCEPTION_LATENCY  # reachable in space, not in time
                continue
            ratio = traj.peak_speed_ratio(VELOCITY_LIMIT_RADPS)
            score = ratio + 0.05 * float(np.linalg.norm((ik.q_rad - q_ready_rad) / VELOCITY_LIMIT_RADPS))
            score += TILT_PENALTY_PER_RAD * abs(float(tilt_rad))
            if throw_speed_ratio is not None:
                # The throw starts where the grasp is confirmed: at the intercept
                # (eq. 1), or `throw_state_delay_s` later on the follow-through.
                if throw_state_delay_s > 0.0:
                    t_c = t_i + throw_state_delay_s
                    throw_ratio = throw_speed_ratio(traj.position(t_c), traj.velocity(t_c))
                else:
                    throw_ratio = throw_speed_ratio(ik.q_rad, qd_i)
                score += throw_ratio + (THROW_INFEASIBLE_PENALTY if throw_ratio > THROW_RATIO_TARGET else 0.0)
            if score < best_score:
                best_score = score
                best = CatchPlan(
                    t_plan_s=t_now_s,
                    t_intercept_s=float(t_i),
                    q_intercept_rad=ik.q_rad,
                    qd_intercept_radps=qd_i,
                    p_intercept_m=p_world,
                    trajectory=traj,
                    peak_speed_ratio=ratio,
                    approach_tilt_deg=float(np.rad2deg(tilt_rad)),
                )
    if best is None:
        if worst_reason == FailureReason.PERCEPTION_LATENCY:
            return NoCatch(
                FailureReason.PERCEPTION_LATENCY,
                f"every intercept in the catch zone needs more than {speed_fraction_max:.0%} of rated joint "
                f"speed from the state at t = {t_now_s:.3f} s",
            )
        return NoCatch(
            FailureReason.WORKSPACE_BOUNDARY, "no intercept on the predicted path has an IK solution in the limits"
        )
    return best


def plan_catch_for(catch, prediction: BallPrediction, **kwargs) -> CatchPlan | NoCatch:
    """`plan_catch` with the scenario's `Catch` settings."""
    return plan_catch(
        prediction,
        ee_velocity_fraction=catch.ee_velocity_fraction,
        min_lead_s=catch.min_lead_s,
        speed_fraction_max=catch.speed_fraction_max,
        intercept_samples=catch.intercept_samples,
        ramp_fraction=catch.ramp_fraction,
        approach_tilts_deg=tuple(catch.approach_tilts_deg),
        **kwargs,
    )
