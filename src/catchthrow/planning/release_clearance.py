"""Release clearance: does the hand, after letting go, meet its own ball?

Pure math. After t_r the ball flies by eq. (11) from where the hand let it
go, with the velocity eq. (10) gives it, while the hand follows the throw's
tail to rest. Seen from the gripper frame G the ball drifts: the hand
decelerates and turns, the ball does not, so it drifts roughly along the
hand's velocity at release. Thrown sideways through the fingers (the
release velocity along the closing axis x of G) it meets a finger tens of
milliseconds later, and the contact changes its flight
(`release_disturbed`, decimetres off the target). `ball_clearance_m` checks
it when the throw is planned; `turn_for_clearance` re-plans a blocked throw
by turning the wrist (joint 7) before t_r, so that the ball leaves over the
fingers (±z of G) rather than through them. The ball point p_GB lies on
joint 7's axis, so the turn moves neither the release point nor the
release velocity: the landing stays exactly as planned.

The gripper's shapes are wsg50.sdf's collision boxes
(`robot.models.wsg_collision_boxes`), the fingers at the opening the
release ramp commands; the check starts when the fingers are fully open.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from catchthrow.flight.gravity import GRAVITY_MPS2
from catchthrow.planning.hermite import CubicHermiteTrajectory, QuinticHermiteTrajectory, add_trajectories
from catchthrow.planning.release import throw_trajectory
from catchthrow.planning.throw import ThrowPlan
from catchthrow.robot import kinematics, models
from catchthrow.robot.limits import POSITION_LIMIT_RAD

# Dynamic fidelity: fingers commanded open let go of the squeezed ball about
# 3.5-4 ms later, while the hand already decelerates after the release knot
# (and, before it, still accelerates: the cubic's q̈(t_r⁻)), so the opening
# starts this much before t_r. Chosen on calibration seeds 1000-1011 (ground
# truth, uct_online), disjoint from the trial seeds: median landing error
# 6.6 / 6.3 / 6.0 / 14.5 mm and release velocity error 0.018 / 0.012 /
# 0.018 / 0.035 m/s with a 3.0 / 3.5 / 4.0 / 4.5 ms lead (at 4.5 ms the ball
# leaves one plant step before t_r, while the arm still accelerates).
RELEASE_LEAD_S = 0.0035
# The ball must pass the gripper's shapes with at least this gap (m): the
# arm tracks its reference to a few millimetres at the hand, and the sensed
# hold point is known to about a millimetre.
CLEARANCE_MARGIN_M = 0.004
# Samples of the check after the fingers are open (s): the ball moves about
# 4 mm relative to the hand per step at the drift speeds seen.
CHECK_STEP_S = 0.002


@dataclass(frozen=True)
class Clearance:
    gap_m: float  # the smallest distance between the ball's surface and the gripper's shapes (< 0: they meet)
    t_s: float | None  # when the ball came closest (None: no sample to check)
    shape: str | None  # which link ("wsg_body", "left_finger", "right_finger")

    @property
    def clear(self) -> bool:
        return self.gap_m >= CLEARANCE_MARGIN_M


def _sphere_box_gap_m(p_m: np.ndarray, radius_m: float, centre_m: np.ndarray, size_m: np.ndarray) -> np.ndarray:
    """Distance from spheres (N, 3) to an axis-aligned box, less the radius (N,)."""
    outside = np.maximum(np.abs(p_m - centre_m) - size_m / 2, 0.0)
    return np.linalg.norm(outside, axis=1) - radius_m


def _wrist_poses(traj, ts) -> np.ndarray:
    """X_06 (link 6 in the base frame) at the times ts, (N, 4, 4): the part
    of the gripper pose that a turn of joint 7 leaves alone."""
    return np.stack([kinematics.link_poses(q)[5] for q in traj.position(ts)])


def _gripper_poses(X_06: np.ndarray, q7_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R_0G (N, 3, 3), p_0G (N, 3)) from X_06 and joint 7's angles (MDH row 7, then the gripper mount)."""
    ca, sa, d = np.cos(kinematics.MDH_ALPHA_RAD[6]), np.sin(kinematics.MDH_ALPHA_RAD[6]), kinematics.MDH_D_M[6]
    ct, st = np.cos(q7_rad), np.sin(q7_rad)
    n = len(q7_rad)
    T = np.zeros((n, 4, 4))
    T[:, 0, 0], T[:, 0, 1] = ct, -st
    T[:, 1, 0], T[:, 1, 1], T[:, 1, 2], T[:, 1, 3] = st * ca, ct * ca, -sa, -sa * d
    T[:, 2, 0], T[:, 2, 1], T[:, 2, 2], T[:, 2, 3] = st * sa, ct * sa, ca, ca * d
    T[:, 3, 3] = 1.0
    X = X_06 @ T @ kinematics.GRIPPER_MOUNT
    return X[:, :3, :3], X[:, :3, 3]


def _check_times(throw: ThrowPlan, open_after_s: float) -> np.ndarray:
    t_r = throw.t_release_s
    t_end = max(throw.trajectory.end_time_s, t_r + open_after_s)
    return np.arange(t_r + open_after_s, t_end + 1e-9, CHECK_STEP_S)


def ball_clearance_m(
    throw: ThrowPlan, base_m, ball_radius_m: float, open_width_m: float, open_after_s: float, *, X_06=None,
) -> Clearance:
    """The ball's closest approach to the gripper's shapes from `open_after_s`
    after t_r (the fingers fully open at `open_width_m`) to the end of the
    throw, the ball flying by eq. (11) from the held point `throw.p_G_ball_m`
    at q_r with the velocity J_v(q_r) q̇_r there (eq. 10). `X_06`: link 6's
    poses at the check times, when known (`_wrist_poses`)."""
    traj = throw.trajectory
    t_r = throw.t_release_s
    q_r, qd_r = traj.state(t_r)
    base = np.asarray(base_m, float)
    p_r = kinematics.point_position(q_r, throw.p_G_ball_m) + base
    v_r = kinematics.point_velocity(q_r, qd_r, throw.p_G_ball_m)
    ts = _check_times(throw, open_after_s)
    tau = (ts - t_r)[:, None]
    ball_W = p_r + v_r * tau + 0.5 * GRAVITY_MPS2 * tau**2
    if X_06 is None:
        X_06 = _wrist_poses(traj, ts)
    R, p = _gripper_poses(X_06, traj.position(ts)[:, 6])
    ball_G = np.einsum("nji,nj->ni", R, ball_W - base - p)
    best = Clearance(np.inf, None, None)
    half = open_width_m / 2
    for link, (centre, size) in models.wsg_collision_boxes().items():
        shift = {"left_finger": -half, "right_finger": half}.get(link, 0.0)
        gaps = _sphere_box_gap_m(ball_G, ball_radius_m, centre + [shift, 0.0, 0.0], size)
        i = int(np.argmin(gaps))
        if gaps[i] < best.gap_m:
            best = Clearance(float(gaps[i]), float(ts[i]), link)
    return best


def fingers_open_after_s(release_ramp_s: float) -> float:
    """From t_r to the fingers fully open: they start opening RELEASE_LEAD_S before t_r, for Δt_g."""
    return release_ramp_s - RELEASE_LEAD_S


def throw_clears(
    q_c, qd_c, q_r, qd_r, release_offset_s: float, tail_s: float, base_m, ball_radius_m: float, open_width_m: float,
    open_after_s: float, velocity_limit_radps,
) -> bool:
    """Whether the ball of the cubic throw from the catch state (q_c, q̇_c)
    through the release (q_r, q̇_r) at `release_offset_s`, then to rest
    q̇_r tail_s / 2 further, clears the hand after release, as planned or
    with the FSM's turn of the wrist (`turn_for_clearance`, from the catch):
    how a release state built for landing alone is judged before a planner
    is offered it."""
    q_c, qd_c, q_r, qd_r = (np.asarray(v, float) for v in (q_c, qd_c, q_r, qd_r))
    t_r = release_offset_s
    traj = throw_trajectory(CubicHermiteTrajectory, 0.0, q_c, qd_c, q_r, qd_r, t_r, t_r + tail_s)
    throw = ThrowPlan(trajectory=traj, t_start_s=0.0, t_release_s=t_r, q_r_rad=q_r, qd_r_radps=qd_r,
                      qd_start_radps=qd_c, phases=[])
    cleared, _, _ = turn_for_clearance(throw, 0.0, base_m, ball_radius_m, open_width_m, open_after_s,
                                       velocity_limit_radps)
    return cleared is not None


def entry_clears_for(scenario, tail_s: float):
    """`throw_clears` of a library entry (planning.release_library.LibraryEntry)
    with the scenario's ball, gripper and throw speed limit."""
    from catchthrow.planning.throw import throw_velocity_limit_radps

    base, g = scenario.base_position_m(), scenario.gripper
    open_after_s = fingers_open_after_s(g.release_ramp_s)
    limit = throw_velocity_limit_radps(scenario)

    def clears(entry) -> bool:
        return throw_clears(entry.q_c_rad, entry.qd_c_radps, entry.q_r_rad, entry.qd_r_radps, entry.release_offset_s,
                            tail_s, base, scenario.ball.radius_m, g.open_width_m, open_after_s, limit)

    return clears


def _turn(throw: ThrowPlan, t_from_s: float, turn_rad: float, qd_r7_radps: float):
    """The throw with joint 7 turned by `turn_rad` at t_r and moving at
    `qd_r7_radps` there: a joint-7 correction from rest at zero at t_from_s,
    then to rest with the throw's own tail rule (q̇·tail/2 further)."""
    traj = throw.trajectory
    t_r, t_end = throw.t_release_s, traj.end_time_s
    d_qd = qd_r7_radps - traj.velocity(t_r)[6]
    z = np.zeros(7)
    dq, dqd = z.copy(), z.copy()
    dq[6], dqd[6] = turn_rad, d_qd
    order_cls = QuinticHermiteTrajectory if traj.coefficients.shape[1] == 6 else CubicHermiteTrajectory
    correction = order_cls([t_from_s, t_r, t_end], [z, dq, dq + dqd * (t_end - t_r) / 2], [z, dqd, z])
    q_r = throw.q_r_rad.copy()
    q_r[6] += turn_rad
    qd_r = throw.qd_r_radps.copy()
    qd_r[6] = qd_r7_radps
    return replace(throw, trajectory=add_trajectories(traj, correction), q_r_rad=q_r, qd_r_radps=qd_r)


# The wrist turns tried (deg, smallest first, both ways) and joint 7's speed at t_r (rad/s; None: as planned).
TURNS_DEG = tuple(sign * a for a in range(5, 95, 5) for sign in (1, -1))
TURN_END_SPEEDS_RADPS = (None, 0.0, 1.0, -1.0, 2.0, -2.0)


def turn_for_clearance(
    throw: ThrowPlan, t_from_s: float, base_m, ball_radius_m: float, open_width_m: float, open_after_s: float,
    velocity_limit_radps,
) -> tuple[ThrowPlan | None, Clearance, float]:
    """(the throw, its clearance, the turn in rad): the throw itself when the
    ball clears the hand; else the smallest wrist turn from `t_from_s` on
    (TURNS_DEG, with joint 7's speed at t_r from TURN_END_SPEEDS_RADPS) that
    clears it and keeps joint 7 within its rated position and
    `velocity_limit_radps`; (None, the first check, 0) when none does."""
    X_06 = _wrist_poses(throw.trajectory, _check_times(throw, open_after_s))  # a turn leaves links 1-6 alone
    first = ball_clearance_m(throw, base_m, ball_radius_m, open_width_m, open_after_s, X_06=X_06)
    if first.clear or not t_from_s < throw.t_release_s:
        return (throw if first.clear else None), first, 0.0
    qd_r7 = float(throw.trajectory.velocity(throw.t_release_s)[6])
    for turn_deg in TURNS_DEG:
        for end_speed in TURN_END_SPEEDS_RADPS:
            turned = _turn(throw, t_from_s, np.radians(turn_deg), qd_r7 if end_speed is None else end_speed)
            if turned.trajectory.exact_limit_violations(POSITION_LIMIT_RAD, velocity_limit_radps):
                continue
            check = ball_clearance_m(turned, base_m, ball_radius_m, open_width_m, open_after_s, X_06=X_06)
            if check.clear:
                return turned, check, float(np.radians(turn_deg))
    return None, first, 0.0
