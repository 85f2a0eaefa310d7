"""The ball point's motion for a whole trace at once: `kinematics.point_position`
and `kinematics.point_velocity` for N joint states, the products batched over
the rows (the simulation monitor's trace, a few thousand samples a trial).

Pure numpy, the same Modified Denavit-Hartenberg table as robot/kinematics.py
(which the offline design reads, and whose code is part of its cache key:
this module is not).
"""

from __future__ import annotations

import math

import numpy as np

from catchthrow.robot import kinematics

_COS_ALPHA = [math.cos(a) for a in kinematics.MDH_ALPHA_RAD]
_SIN_ALPHA = [math.sin(a) for a in kinematics.MDH_ALPHA_RAD]


def point_states(
    q_rad: np.ndarray, qd_radps: np.ndarray, p_GP_m: np.ndarray = kinematics.P_GB_M
) -> tuple[np.ndarray, np.ndarray]:
    """(p, v) of a point fixed in G for N joint states (N, 7) at once, (N, 3)
    each, in the base frame."""
    q = np.asarray(q_rad, dtype=float).reshape(-1, kinematics.NUM_JOINTS)
    qd = np.asarray(qd_radps, dtype=float).reshape(-1, kinematics.NUM_JOINTS)
    n = len(q)
    X = np.broadcast_to(np.eye(4), (n, 4, 4))
    T = np.zeros((n, 4, 4))
    T[:, 3, 3] = 1.0
    z, o = np.empty((kinematics.NUM_JOINTS, n, 3)), np.empty((kinematics.NUM_JOINTS, n, 3))
    for i in range(kinematics.NUM_JOINTS):
        ca, sa, d = _COS_ALPHA[i], _SIN_ALPHA[i], kinematics.MDH_D_M[i]
        ct, st = np.cos(q[:, i]), np.sin(q[:, i])
        T[:, 0, 0], T[:, 0, 1], T[:, 0, 3] = ct, -st, kinematics.MDH_A_M[i]
        T[:, 1, 0], T[:, 1, 1], T[:, 1, 2], T[:, 1, 3] = st * ca, ct * ca, -sa, -sa * d
        T[:, 2, 0], T[:, 2, 1], T[:, 2, 2], T[:, 2, 3] = st * sa, ct * sa, ca, ca * d
        X = X @ T
        z[i], o[i] = X[:, :3, 2], X[:, :3, 3]
    X_0G = X @ kinematics.GRIPPER_MOUNT
    p = X_0G[:, :3, :3] @ np.asarray(p_GP_m, dtype=float) + X_0G[:, :3, 3]
    # v = Σ_i q̇_i z_i × (p − o_i): the Jacobian's translational rows times q̇.
    v = np.einsum("in,inj->nj", qd.T, kinematics.cross_rows(z, p[None] - o))
    return p, v
