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


def solve_catch_ik(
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


def min_norm_joint_velocity(q_rad: np.ndarray, v_point_mps: np.ndarray, omega_weight: float = 0.3) -> np.ndarray:
    """q̇ giving the ball point velocity v (exactly) with little rotation and
    the smallest Σ (q̇_j / rated_j)²."""
    J = kinematics.spatial_jacobian(q_rad)
    W = np.diag(VELOCITY_LIMIT_RADPS)
    Jv = J[3:] @ W
    Jw = J[:3] @ W
    # min |x|² + ω² |Jw x|²  s.t. Jv x = v   (x = q̇ / rated)
    H = np.eye(7) + omega_weight**2 * Jw.T @ Jw
    Hinv_JvT = np.linalg.solve(H, Jv.T)
    lam = np.linalg.solve(Jv @ Hinv_JvT, v_point_mps)
    return W @ (Hinv_JvT @ lam)
