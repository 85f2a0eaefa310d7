"""Pure forward kinematics and Jacobians of the KUKA LBR iiwa 14 R820.

Modified Denavit-Hartenberg (Craig) convention, the paper's Table 2. Row i of
the table holds (alpha_{i-1}, a_{i-1}, theta_i, d_i) and the transform from
frame i-1 to frame i is

    T_{i-1,i} = Rot_x(alpha_{i-1}) Trans_x(a_{i-1}) Rot_z(theta_i) Trans_z(d_i).

Frame 0 is the robot base (on the floor or the pedestal top), frame 7 is the
media flange (d7 = 0.126 m from the wrist centre). The gripper frame G is
rigidly attached to frame 7 by X_7G (see `GRIPPER_MOUNT`), and the held ball
sits at p_GB = [0, 0.08, 0] m in G (eq. 10).

No Drake here: this module is numpy only so that planners can call it in the
5 ms transition budget. The Drake model in `catchthrow/models` is generated
from the same table and checked against this module in the tests.
"""

from __future__ import annotations

import math

import numpy as np

NUM_JOINTS = 7

# Table 2 of the paper (alpha_{i-1} in rad, a_{i-1} = 0, d_i in m).
MDH_ALPHA_RAD = np.array(
    [0.0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, np.pi / 2]
)
MDH_A_M = np.zeros(NUM_JOINTS)
MDH_D_M = np.array([0.36, 0.0, 0.42, 0.0, 0.40, 0.0, 0.126])

# Gripper frame G in flange frame 7: G's +y axis (finger direction, towards
# the held ball) is the flange's +z axis; G's x axis (finger travel) is the
# flange's y axis. The 0.069 m offset puts the held ball 0.275 m from the
# wrist centre, as on the Drake manipulation station's iiwa + WSG 50.
GRIPPER_OFFSET_M = 0.069
R_7G = np.array(
    [
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    ]
)
GRIPPER_MOUNT = np.eye(4)
GRIPPER_MOUNT[:3, :3] = R_7G
GRIPPER_MOUNT[:3, 3] = [0.0, 0.0, GRIPPER_OFFSET_M]

# Ball centre in G when held (eq. 10).
P_GB_M = np.array([0.0, 0.08, 0.0])


def _mdh_transform(alpha_rad: float, a_m: float, theta_rad: float, d_m: float) -> np.ndarray:
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    ct, st = np.cos(theta_rad), np.sin(theta_rad)
    return np.array(
        [
            [ct, -st, 0.0, a_m],
            [st * ca, ct * ca, -sa, -sa * d_m],
            [st * sa, ct * sa, ca, ca * d_m],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


_COS_ALPHA = [math.cos(a) for a in MDH_ALPHA_RAD]
_SIN_ALPHA = [math.sin(a) for a in MDH_ALPHA_RAD]


def link_poses(q_rad: np.ndarray) -> np.ndarray:
    """Poses X_0i of frames 1..7 in the base frame, shape (7, 4, 4).

    Same product as `_mdh_transform`, with the constant alpha terms hoisted
    and scalar trigonometry (planners call this in tight loops)."""
    poses = np.empty((NUM_JOINTS, 4, 4))
    X = np.eye(4)
    T = np.zeros((4, 4))
    T[3, 3] = 1.0
    for i, theta in enumerate(np.asarray(q_rad, dtype=float).tolist()):
        ca, sa, d = _COS_ALPHA[i], _SIN_ALPHA[i], MDH_D_M[i]
        ct, st = math.cos(theta), math.sin(theta)
        T[0, 0], T[0, 1], T[0, 3] = ct, -st, MDH_A_M[i]
        T[1, 0], T[1, 1], T[1, 2], T[1, 3] = st * ca, ct * ca, -sa, -sa * d
        T[2, 0], T[2, 1], T[2, 2], T[2, 3] = st * sa, ct * sa, ca, ca * d
        X = X @ T
        poses[i] = X
    return poses


def flange_pose(q_rad: np.ndarray) -> np.ndarray:
    """X_07, the flange frame in the base frame (4x4)."""
    return link_poses(q_rad)[-1]


def gripper_pose(q_rad: np.ndarray) -> np.ndarray:
    """X_0G, the gripper frame in the base frame (4x4)."""
    return flange_pose(q_rad) @ GRIPPER_MOUNT


def point_position(q_rad: np.ndarray, p_GP_m: np.ndarray = P_GB_M) -> np.ndarray:
    """Position in the base frame of a point fixed in the gripper frame."""
    X = gripper_pose(q_rad)
    return X[:3, :3] @ np.asarray(p_GP_m, dtype=float) + X[:3, 3]


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a × b for (..., 3) arrays, without np.cross's axis handling
    (which dominated the IK's profile)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for two 3-vectors (scalar arithmetic: cheaper than np.cross)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def gripper_pose_point_and_jacobian(q_rad: np.ndarray, p_GP_m: np.ndarray = P_GB_M):
    """(X_0G, p, J) from one forward pass: the gripper pose, the position of a
    point fixed in G, and its 6x7 geometric Jacobian [J_w; J_v]."""
    poses = link_poses(q_rad)
    X_0G = poses[-1] @ GRIPPER_MOUNT
    p = X_0G[:3, :3] @ np.asarray(p_GP_m, dtype=float) + X_0G[:3, 3]
    z = poses[:, :3, 2]  # (7, 3) joint axes
    o = poses[:, :3, 3]  # (7, 3) joint origins
    J = np.empty((6, NUM_JOINTS))
    J[:3] = z.T
    J[3:] = cross_rows(z, p - o).T
    return X_0G, p, J


def spatial_jacobian(q_rad: np.ndarray, p_GP_m: np.ndarray = P_GB_M) -> np.ndarray:
    """6x7 geometric Jacobian [J_w; J_v] of a point fixed in G, base frame.

    Column i is [z_i; z_i x (p - o_i)] for revolute joint i with axis z_i
    through o_i (both from the MDH frames).
    """
    return gripper_pose_point_and_jacobian(q_rad, p_GP_m)[2]


def translational_jacobian(q_rad: np.ndarray, p_GP_m: np.ndarray = P_GB_M) -> np.ndarray:
    """J_v(q), 3x7: velocity of a point fixed in G is J_v(q) q̇ (eq. 10)."""
    return spatial_jacobian(q_rad, p_GP_m)[3:]


def point_velocity(
    q_rad: np.ndarray, qd_radps: np.ndarray, p_GP_m: np.ndarray = P_GB_M
) -> np.ndarray:
    """v = J_v(q) q̇ in m/s (eq. 10)."""
    return translational_jacobian(q_rad, p_GP_m) @ np.asarray(qd_radps, dtype=float)


def wrist_centre(q_rad: np.ndarray) -> np.ndarray:
    """Position of the wrist centre (origin of frames 5 and 6), base frame."""
    return link_poses(q_rad)[4, :3, 3]
