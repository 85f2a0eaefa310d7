"""Fast evaluation of a throw from a catch state to a release state.

Pure math. The Hermite throw (t_c, q_c, q̇_c) → (t_c + Δt_r, q_r, q̇_r) →
(t_c + Δt_r + tail, q_r + q̇_r tail/2, 0) is linear in its knot values,
joint by joint with the same scalar weights, so its position, velocity and
acceleration at fixed sample times are

    y(τ) = b_qc(τ) q_c + b_qdc(τ) q̇_c + b_qr(τ) q_r + b_qdr(τ) q̇_r

with four scalar basis functions per derivative. `ThrowBasis` samples them
once per (order, Δt_r, tail); evaluating a throw is then a few small matrix
products (microseconds), which is what lets the online release planner try
many release states and release times inside the paper's 5 ms budget.

The throw's **load** is one number: the largest of |q̇_j|/q̇max_j and
THROW_SPEED_FRACTION·|q̈_j|/THROW_ACCELERATION_LIMIT_j over the samples, so
a throw is within its limits when its load ≤ THROW_SPEED_FRACTION (and its
positions within the rated limits). The acceleration bound stands in for
the torque limits here; the inverse-dynamics audit of every planned throw is
in the trial record (`max_torque_ratio`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from catchthrow.planning.hermite import TRAJECTORY_ORDERS
from catchthrow.robot import kinematics
from catchthrow.robot.limits import (
    POSITION_LIMIT_RAD,
    THROW_ACCELERATION_LIMIT_RADPS2,
    THROW_SPEED_FRACTION,
    VELOCITY_LIMIT_RADPS,
)

# Samples of the throw segment and of the tail to rest. Cubic accelerations
# are linear on each segment, so the knots (always sampled) hold their peaks;
# velocities and positions peak inside and are caught to well under 1 % at
# this density (the full check of the final trajectory is exact to 1e-4).
THROW_SAMPLES = 16
TAIL_SAMPLES = 5
_BEFORE_S = 1e-9  # "just before t_r": evaluates the throw segment, not the tail


@dataclass(frozen=True)
class ThrowBasis:
    """Scalar basis functions (n_tau, 4) for position, velocity, acceleration."""

    release_offset_s: float
    tail_s: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def evaluate(self, q_c, qd_c, q_r, qd_r) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, velocities, accelerations), each (n_tau, 7)."""
        knots = np.stack([q_c, qd_c, q_r, qd_r])  # (4, 7)
        return self.position @ knots, self.velocity @ knots, self.acceleration @ knots

    def load(self, q_c, qd_c, q_r, qd_r) -> tuple[float, bool]:
        """(the throw's load, whether its positions stay within the rated limits)."""
        p, v, a = self.evaluate(q_c, qd_c, q_r, qd_r)
        load = max(
            float(np.max(np.abs(v) / VELOCITY_LIMIT_RADPS)),
            THROW_SPEED_FRACTION * float(np.max(np.abs(a) / THROW_ACCELERATION_LIMIT_RADPS2)),
        )
        return load, bool(np.all(np.abs(p) <= POSITION_LIMIT_RAD))


def levels_load(bases: list[ThrowBasis], q_c, qd_c, q_r, qd_r) -> tuple[np.ndarray, np.ndarray]:
    """`ThrowBasis.load` for L bases (release times) × E release states in
    one evaluation: (loads (L, E), within the position limits (L, E))."""
    B = {name: np.stack([getattr(b, name) for b in bases]) for name in ("position", "velocity", "acceleration")}
    fixed = np.stack([q_c, qd_c])  # (2, 7)
    q_r, qd_r = np.atleast_2d(q_r), np.atleast_2d(qd_r)

    def at(b):  # (L, n_tau, 4) → (L, E, n_tau, 7)
        shared = b[:, :, :2] @ fixed  # (L, n_tau, 7)
        return (
            shared[:, None]
            + b[:, None, :, 2:3] * q_r[None, :, None, :]
            + b[:, None, :, 3:4] * qd_r[None, :, None, :]
        )

    p, v, a = at(B["position"]), at(B["velocity"]), at(B["acceleration"])
    load = np.maximum(
        np.max(np.abs(v) / VELOCITY_LIMIT_RADPS, axis=(2, 3)),
        THROW_SPEED_FRACTION * np.max(np.abs(a) / THROW_ACCELERATION_LIMIT_RADPS2, axis=(2, 3)),
    )
    return load, np.all(np.abs(p) <= POSITION_LIMIT_RAD, axis=(2, 3))


@functools.lru_cache(maxsize=4096)
def throw_basis(order: str, release_offset_s: float, tail_s: float) -> ThrowBasis:
    """The sampled basis of a throw of this order and timing (cached)."""
    cls = TRAJECTORY_ORDERS[order]
    # Both sides of t_r: a cubic's acceleration jumps there (the C¹ spike).
    tau = np.concatenate(
        [
            np.linspace(0.0, release_offset_s - _BEFORE_S, THROW_SAMPLES),
            release_offset_s + np.linspace(0.0, tail_s, TAIL_SAMPLES),
        ]
    )
    times = [0.0, release_offset_s, release_offset_s + tail_s]
    columns = {0: [], 1: [], 2: []}
    # Unit knot values of (q_c, q̇_c, q_r, q̇_r), one at a time (q_f follows q_r, q̇_r).
    for unit in np.eye(4):
        qc, qdc, qr, qdr = unit
        traj = cls(times, [[qc], [qr], [qr + qdr * tail_s / 2]], [[qdc], [qdr], [0.0]])
        for d, fn in ((0, traj.position), (1, traj.velocity), (2, traj.acceleration)):
            columns[d].append(fn(tau)[:, 0])
    return ThrowBasis(
        release_offset_s=release_offset_s,
        tail_s=tail_s,
        position=np.stack(columns[0], axis=1),
        velocity=np.stack(columns[1], axis=1),
        acceleration=np.stack(columns[2], axis=1),
    )


def null_space(q_r) -> np.ndarray:
    """(7, 4) orthonormal basis of the joint velocities that leave the ball's
    release velocity unchanged: J_v(q_r) N = 0 (eq. 10's redundancy)."""
    J = kinematics.translational_jacobian(np.asarray(q_r, float))
    _, _, vt = np.linalg.svd(J)
    return vt[3:].T


def least_loaded_velocity(basis: ThrowBasis, q_c, qd_c, q_r, qd_r, *, iterations: int = 12) -> tuple[np.ndarray, float]:
    """The q̇_r' = q̇_r + N z, with J_v(q_r) q̇_r' = J_v(q_r) q̇_r (the same ball
    velocity, so the same landing, exactly), that minimises the throw's load.

    The load is a maximum of terms affine in z. It is minimised through its
    log-sum-exp smoothing by damped Newton steps in the 4-D null space, with a
    rising sharpness; the best z by the true maximum is kept. Returns
    (q̇_r', its load).
    """
    q_c, qd_c, q_r, qd_r = (np.asarray(x, float) for x in (q_c, qd_c, q_r, qd_r))
    N = null_space(q_r)
    _, v0, a0 = basis.evaluate(q_c, qd_c, q_r, qd_r)
    scale_v = 1.0 / VELOCITY_LIMIT_RADPS
    scale_a = THROW_SPEED_FRACTION / THROW_ACCELERATION_LIMIT_RADPS2
    # Terms r = r0 + M z: ± velocity and ± acceleration ratios, every sample and joint.
    bv, ba = basis.velocity[:, 3], basis.acceleration[:, 3]  # weight of q̇_r at each sample
    r0 = np.concatenate([(v0 * scale_v).ravel(), (a0 * scale_a).ravel()])
    Mv = (bv[:, None, None] * (N * scale_v[:, None])[None, :, :]).reshape(-1, N.shape[1])
    Ma = (ba[:, None, None] * (N * scale_a[:, None])[None, :, :]).reshape(-1, N.shape[1])
    r0 = np.concatenate([r0, -r0])
    M = np.vstack([Mv, Ma])
    M = np.vstack([M, -M])
    # Only terms near the peak can become it within the steps taken here (the
    # caller re-evaluates the full load of the answer).
    keep = r0 >= r0.max() - 0.35
    r0, M = r0[keep], M[keep]

    def true_load(z):
        return float(np.max(r0 + M @ z))

    z = np.zeros(N.shape[1])
    best_z, best = z, true_load(z)
    for k in range(iterations):
        sharpness = 30.0 * 2.0 ** (k / 2)
        r = r0 + M @ z
        w = np.exp(sharpness * (r - r.max()))
        w /= w.sum()
        g = M.T @ w
        Mw = M * w[:, None]
        H = sharpness * (M.T @ Mw - np.outer(g, g)) + 1e-9 * np.eye(len(z))
        step = -np.linalg.solve(H, g)
        for _ in range(6):  # backtrack on the true maximum
            trial = z + step
            value = true_load(trial)
            if value < best:
                break
            step = step / 2
        z = z + step
        value = true_load(z)
        if value < best:
            best_z, best = z, value
    return qd_r + N @ best_z, best
