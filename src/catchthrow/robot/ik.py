"""Inverse kinematics for catching: put the ball point p_GB on a position with
the palm facing a given direction. Damped least squares on the MDH model with
a null-space pull towards a preferred posture. Pure numpy.

Five task constraints (3 position + 2 for the approach axis y_G) on a 7-joint
arm leave two redundant degrees of freedom, which the posture term resolves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catchthrow.robot import kinematics
from catchthrow.robot.limits import POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS

IK_MARGIN_RAD = np.deg2rad(3.0)
# A solve whose normalised error has not fallen below STALL_RATIO of its value
# STALL_WINDOW iterations earlier is abandoned as not converging.
STALL_WINDOW = 10
STALL_RATIO = 0.5


@dataclass(frozen=True)
class IkResult:
    q_rad: np.ndarray
    position_error_m: float
    axis_error_rad: float
    converged: bool


def _orthonormal_complement(y: np.ndarray) -> np.ndarray:
    """2x3 rows spanning the plane orthogonal to unit vector y."""
    a = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = kinematics.cross3(y, a)
    e1 /= np.linalg.norm(e1)
    e2 = kinematics.cross3(y, e1)
    return np.stack([e1, e2])


# Solves already made, by their exact inputs (`solve_catch_ik`), the most recent last.
_SOLVED: dict[tuple, IkResult] = {}
SOLVED_SIZE = 4096


def solve_catch_ik(p_target_base_m, approach_axis, q_seed_rad, q_posture_rad, **options) -> IkResult:
    """`_solve_catch_ik` (below), answered from the solves already made when
    its inputs are the same bit for bit. It is a function of its inputs, so
    the answer is the one it would compute. The throw design asks for the
    same solves twice: its two passes plan the same launches' catches, and
    differ only in how they rank them."""
    key = (
        np.asarray(p_target_base_m, float).tobytes(),
        np.asarray(approach_axis, float).tobytes(),
        np.asarray(q_seed_rad, float).tobytes(),
        np.asarray(q_posture_rad, float).tobytes(),
        tuple(sorted(options.items())),
    )
    found = _SOLVED.pop(key, None)
    if found is None:
        found = _solve_catch_ik(p_target_base_m, approach_axis, q_seed_rad, q_posture_rad, **options)
        if len(_SOLVED) >= SOLVED_SIZE:
            _SOLVED.pop(next(iter(_SOLVED)))
    _SOLVED[key] = found
    return IkResult(found.q_rad.copy(), found.position_error_m, found.axis_error_rad, found.converged)


def forget_solves() -> None:
    """Empty the solves `solve_catch_ik` answers from (a benchmark that runs
    a seed twice times the second run as a first one)."""
    _SOLVED.clear()


def _solve_catch_ik(
    p_target_base_m: np.ndarray,
    approach_axis: np.ndarray,
    q_seed_rad: np.ndarray,
    q_posture_rad: np.ndarray,
    *,
    max_iterations: int = 150,
    position_tolerance_m: float = 1e-3,
    axis_tolerance_rad: float = 1e-2,
    posture_gain: float = 0.05,
    damping: float = 1e-3,
) -> IkResult:
    """q with point_position(q) = p_target and gripper +y along approach_axis.

    All positions in the robot base frame. Joint limits (less a 3° margin)
    are enforced by clamping each step. `max_iterations` is an upper bound:
    a solve whose error stops falling (`STALL_WINDOW`, `STALL_RATIO`) ends
    early as not converged. The tolerances (1 mm, 0.6°) are far
    inside the catch's ε_c = 50 mm; the damped null-space posture pull leaves
    a steady residual of ~0.2 mm, so a tighter tolerance rejects good
    solutions.
    """
    y_des = np.asarray(approach_axis, float)
    y_des = y_des / np.linalg.norm(y_des)
    lim = POSITION_LIMIT_RAD - IK_MARGIN_RAD
    q = np.clip(np.asarray(q_seed_rad, float).copy(), -lim, lim)
    W = VELOCITY_LIMIT_RADPS  # scale joints by their speed: fast joints move more
    pos_err = axis_err = np.inf
    err_window_start = np.inf
    for k in range(max_iterations):
        X_0G, p, J = kinematics.gripper_pose_point_and_jacobian(q)
        y = X_0G[:3, 1]
        e_p = p_target_base_m - p
        rot = kinematics.cross3(y, y_des)  # rotation that brings y onto y_des (small angle)
        pos_err = float(np.linalg.norm(e_p))
        axis_err = float(np.arccos(np.clip(y @ y_des, -1.0, 1.0)))
        if pos_err < position_tolerance_m and axis_err < axis_tolerance_rad:
            return IkResult(q, pos_err, axis_err, True)
        if k % STALL_WINDOW == 0:
            # Give up on a stalled solve (target out of reach, joint at its
            # clamp): warm-started solves converge in 2-3 steps, and the
            # failing ones were 90 % of the selector's time (profiled).
            err = pos_err / position_tolerance_m + axis_err / axis_tolerance_rad
            if err > STALL_RATIO * err_window_start:
                break
            err_window_start = err
        S = _orthonormal_complement(y)
        A = np.vstack([J[3:], S @ J[:3]]) * W[None, :]
        e = np.concatenate([e_p, S @ rot])
        AAt = A @ A.T + damping * np.eye(5)
        # Task step A⁺e plus the posture pull r projected on the null space,
        # (I − A⁺A) r, from one solve.
        r = posture_gain * (q_posture_rad - q) / W
        sol = np.linalg.solve(AAt, np.column_stack([e, A @ r]))
        dq = W * (A.T @ (sol[:, 0] - sol[:, 1]) + r)
        step = np.max(np.abs(dq))
        if step > 0.5:
            dq *= 0.5 / step
        q = np.clip(q + dq, -lim, lim)
    return IkResult(q, pos_err, axis_err, False)


# Below this ratio of its smallest to largest singular value the 3×3 system
# of `min_norm_joint_velocity` is taken as rank-deficient (a stretched arm).
SINGULAR_RATIO = 1e-12


def min_norm_joint_velocity(q_rad: np.ndarray, v_point_mps: np.ndarray, omega_weight: float = 0.3) -> np.ndarray:
    """q̇ giving the ball point velocity v with little rotation and the
    smallest Σ (q̇_j / rated_j)²: exactly v wherever the arm can move its
    point in every direction; at a stretched arm (elbow and wrist straight,
    where it cannot move the point along itself) the closest velocity it can
    make there."""
    J = kinematics.spatial_jacobian(q_rad)
    W = np.diag(VELOCITY_LIMIT_RADPS)
    Jv = J[3:] @ W
    Jw = J[:3] @ W
    # min |x|² + ω² |Jw x|²  s.t. Jv x = v   (x = q̇ / rated)
    H = np.eye(7) + omega_weight**2 * Jw.T @ Jw
    Hinv_JvT = np.linalg.solve(H, Jv.T)
    A = Jv @ Hinv_JvT
    sigma = np.linalg.svd(A, compute_uv=False)
    if sigma[-1] > SINGULAR_RATIO * sigma[0]:
        lam = np.linalg.solve(A, v_point_mps)
    else:
        # Rank 2: the exact solve divides by zero, or (a rounding away from it)
        # returns a huge q̇; which of the two depends on the CPU's BLAS. The
        # least-squares multipliers, cut at the same ratio, do not.
        lam = np.linalg.lstsq(A, v_point_mps, rcond=SINGULAR_RATIO)[0]
    return W @ (Hinv_JvT @ lam)


def solve_cone_ik(
    p_target_base_m: np.ndarray,
    facing: np.ndarray,
    cone_half_angle_rad: float,
    q_seed_rad: np.ndarray,
    q_nominal_rad: np.ndarray,
    *,
    position_tolerance_m: float = 1e-3,
    max_iterations: int = 60,
) -> np.ndarray | None:
    """The configuration nearest to q_nominal (rated-speed weighted: the
    joints' travel times) with the ball point p_GB at p_target and the palm
    axis (gripper +y) within `cone_half_angle_rad` of `facing`, inside the
    rated position limits less IK_MARGIN_RAD; None when the solve finds none.

    scipy's SLSQP from q_seed: the position as an equality constraint, the
    cone as one inequality (y · facing ≥ cos of the half angle), both with
    the analytic gradients of `kinematics.gripper_pose_point_and_jacobian`.
    The axis is the freedom `solve_catch_ik` fixes; the catch planner's
    time-optimal search uses it where its tilts reach no intercept in time.
    """
    from scipy.optimize import minimize

    p_target = np.asarray(p_target_base_m, float)
    f = np.asarray(facing, float) / np.linalg.norm(facing)
    q_nominal = np.asarray(q_nominal_rad, float)
    w = 1.0 / VELOCITY_LIMIT_RADPS**2
    cos_cone = float(np.cos(cone_half_angle_rad))
    lim = POSITION_LIMIT_RAD - IK_MARGIN_RAD
    cache: dict = {}

    def fk(q):
        key = q.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = kinematics.gripper_pose_point_and_jacobian(q)
        return cache[key]

    def position(q):
        return fk(q)[1] - p_target

    def position_jacobian(q):
        return fk(q)[2][3:]

    def cone(q):
        return np.array([fk(q)[0][:3, 1] @ f - cos_cone])

    def cone_jacobian(q):
        X, _, J = fk(q)
        # d(y·f)/dq_j = f · (ω_j × y) = ω_j · (y × f)
        return (kinematics.cross3(X[:3, 1], f) @ J[:3])[None, :]

    result = minimize(
        lambda q: float(np.sum(w * (q - q_nominal) ** 2)),
        np.clip(np.asarray(q_seed_rad, float), -lim, lim),
        jac=lambda q: 2.0 * w * (q - q_nominal),
        method="SLSQP",
        bounds=list(zip(-lim, lim, strict=True)),
        constraints=[
            {"type": "eq", "fun": position, "jac": position_jacobian},
            {"type": "ineq", "fun": cone, "jac": cone_jacobian},
        ],
        options={"maxiter": max_iterations, "ftol": 1e-9},
    )
    q = result.x
    if np.linalg.norm(position(q)) > position_tolerance_m or cone(q)[0] < -1e-6 or np.any(np.abs(q) > lim + 1e-9):
        return None
    return q


def branch_seeds(q_ready, p_base_m) -> list[np.ndarray]:
    """IK starts covering the arm's branches near a ball point: the ready
    posture, turned towards the point (joint 1), and each with the wrist
    flipped (q5 + π, −q6, q7 + π) and the shoulder flipped (q1 + π, −q2,
    q3 + π); a start outside the limits is clipped by the solve."""
    q_ready = np.asarray(q_ready, float)
    turned = q_ready.copy()
    turned[0] = float(np.arctan2(p_base_m[1], p_base_m[0]))
    out = [q_ready, turned]
    for q in (q_ready, turned):
        wrist = q.copy()
        wrist[4], wrist[5], wrist[6] = _wrap(q[4] + np.pi), -q[5], _wrap(q[6] + np.pi)
        shoulder = q.copy()
        shoulder[0], shoulder[1], shoulder[2] = _wrap(q[0] + np.pi), -q[1], _wrap(q[2] + np.pi)
        out += [wrist, shoulder]
    return out


def _wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)
