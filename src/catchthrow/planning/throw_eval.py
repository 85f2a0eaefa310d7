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
from dataclasses import dataclass, field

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


# Each sample's |value| times these is its share of its limit: (3, 1, 7) for
# position, velocity and acceleration (the last as its term of the load).
_LIMIT_SCALE = np.stack(
    [1.0 / POSITION_LIMIT_RAD, 1.0 / VELOCITY_LIMIT_RADPS, THROW_SPEED_FRACTION / THROW_ACCELERATION_LIMIT_RADPS2]
)[:, None, :]


@dataclass(frozen=True)
class ThrowBasis:
    """Scalar basis functions (n_tau, 4) for position, velocity, acceleration."""

    release_offset_s: float
    tail_s: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    # (3, n_tau, 4): the three above, stacked, for one product per evaluation.
    stacked: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "stacked", np.stack([self.position, self.velocity, self.acceleration]))

    def evaluate(self, q_c, qd_c, q_r, qd_r) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, velocities, accelerations), each (n_tau, 7)."""
        knots = np.stack([q_c, qd_c, q_r, qd_r])  # (4, 7)
        return self.position @ knots, self.velocity @ knots, self.acceleration @ knots

    def load(self, q_c, qd_c, q_r, qd_r) -> tuple[float, bool]:
        """(the throw's load, whether its positions stay within the rated limits)."""
        shares = np.abs(self.stacked @ np.array([q_c, qd_c, q_r, qd_r])) * _LIMIT_SCALE  # (3, n_tau, 7)
        peak = shares.max(axis=(1, 2))
        return float(max(peak[1], peak[2])), bool(peak[0] <= 1.0)


def _shares_peak(stacked: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """Peak share of each limit, one product: stacked (..., 3, n_tau, 4)
    with knots (..., 4, 7) (broadcast) → (..., 3) (position, velocity,
    acceleration)."""
    n_tau = stacked.shape[-2]
    shares = np.abs(stacked.reshape(*stacked.shape[:-3], 3 * n_tau, 4) @ knots)  # (..., 3 n_tau, 7)
    shares = shares.reshape(*shares.shape[:-2], 3, n_tau, 7) * _LIMIT_SCALE
    return shares.max(axis=(-2, -1))


def _knots(q_c, qd_c, q_r, qd_r) -> np.ndarray:
    """(E, 4, 7) knot values: the shared catch state with E release states."""
    q_r = np.atleast_2d(q_r)
    knots = np.empty((len(q_r), 4, 7))
    knots[:, 0], knots[:, 1], knots[:, 2], knots[:, 3] = q_c, qd_c, q_r, qd_r
    return knots


def levels_load(bases: list[ThrowBasis] | np.ndarray, q_c, qd_c, q_r, qd_r) -> tuple[np.ndarray, np.ndarray]:
    """`ThrowBasis.load` for L bases (release times) × E release states in
    one evaluation: (loads (L, E), within the position limits (L, E)).
    `bases` may be given stacked by derivative, (3, L, n_tau, 4) (`stacked_bases`)."""
    by_derivative = bases if isinstance(bases, np.ndarray) else _by_derivative([b.stacked for b in bases])
    q_r = np.atleast_2d(q_r)
    E, (_, L, n_tau, _) = len(q_r), by_derivative.shape
    knots = np.empty((4, E, 7))
    knots[0], knots[1], knots[2], knots[3] = q_c, qd_c, q_r, qd_r
    # Each derivative's limit shares folded into its knots: (3, 4, E·7).
    scaled = (knots[None] * _LIMIT_SCALE[:, None]).reshape(3, 4, E * 7)
    # Into a reused buffer: a fresh array this size is fresh pages each call.
    shares = _workspace((3, L * n_tau, E * 7))
    np.matmul(by_derivative.reshape(3, L * n_tau, 4), scaled, out=shares)
    np.abs(shares, out=shares)
    shares = shares.reshape(3, L, n_tau, E * 7)
    # Over the samples first (a middle axis, vectorised along E·7), then the joints.
    peak = shares.max(axis=2).reshape(3, L, E, 7).max(axis=3)  # (3, L, E)
    return np.maximum(peak[1], peak[2]), peak[0] <= 1.0


_WORKSPACES: dict[tuple[int, ...], np.ndarray] = {}


def _workspace(shape: tuple[int, ...]) -> np.ndarray:
    """A scratch array of this shape, reused across calls (one planner per
    process evaluates at a time; the caller reduces it before returning)."""
    buffer = _WORKSPACES.get(shape)
    if buffer is None:
        buffer = _WORKSPACES[shape] = np.empty(shape)
    return buffer


def _by_derivative(stacked: list[np.ndarray]) -> np.ndarray:
    """(3, L, n_tau, 4), contiguous, from L bases' (3, n_tau, 4)."""
    return np.ascontiguousarray(np.stack(stacked, axis=1))


def pair_loads(stacked: np.ndarray, q_c, qd_c, q_r, qd_r) -> tuple[np.ndarray, np.ndarray]:
    """Loads of E throws, the e-th with basis stacked[e] (E, 3, n_tau, 4) and
    release state (q_r[e], q̇_r[e]): (loads (E,), within the position limits (E,))."""
    peak = _shares_peak(stacked, _knots(q_c, qd_c, q_r, qd_r))  # (E, 3)
    return np.maximum(peak[:, 1], peak[:, 2]), peak[:, 0] <= 1.0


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
    position, velocity, acceleration = (np.stack(columns[d], axis=1) for d in (0, 1, 2))
    return ThrowBasis(
        release_offset_s=release_offset_s,
        tail_s=tail_s,
        position=position,
        velocity=velocity,
        acceleration=acceleration,
    )


@functools.lru_cache(maxsize=1024)
def stacked_bases(order: str, release_offsets_s: tuple[float, ...], tail_s: float) -> np.ndarray:
    """(3, L, n_tau, 4): the bases of these release times, stacked by
    derivative for `levels_load` (cached)."""
    return _by_derivative([throw_basis(order, o, tail_s).stacked for o in release_offsets_s])


def null_space(q_r) -> np.ndarray:
    """(7, 4) orthonormal basis of the joint velocities that leave the ball's
    release velocity unchanged: J_v(q_r) N = 0 (eq. 10's redundancy).
    Cached per release configuration (the library's recur)."""
    return _null_space(np.asarray(q_r, float).tobytes())


@functools.lru_cache(maxsize=1024)
def _null_space(q_r_bytes: bytes) -> np.ndarray:
    J = kinematics.translational_jacobian(np.frombuffer(q_r_bytes))
    _, _, vt = np.linalg.svd(J)
    N = vt[3:].T
    N.setflags(write=False)
    return N


# The backtracking fractions of a Newton step in `least_loaded_velocity`.
_BACKTRACK = 0.5 ** np.arange(6)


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

    z = np.zeros(N.shape[1])
    r = r0.copy()  # r0 + M z
    best_z, best = z, float(r.max())
    damping = 1e-9 * np.eye(len(z))
    for k in range(iterations):
        sharpness = 30.0 * 2.0 ** (k / 2)
        w = np.exp(sharpness * (r - r.max()))
        w /= w.sum()
        g = M.T @ w
        H = sharpness * (M.T @ (M * w[:, None]) - g[:, None] * g[None, :]) + damping
        step = -np.linalg.solve(H, g)
        # Backtrack on the true maximum: the step, then halved up to 5 times,
        # all evaluated at once; the first that improves (else 1/64 of it).
        d = M @ step
        values = (r[None, :] + _BACKTRACK[:, None] * d[None, :]).max(axis=1)
        improving = np.flatnonzero(values < best)
        fraction = _BACKTRACK[improving[0]] if improving.size else _BACKTRACK[-1] / 2
        z = z + fraction * step
        r = r0 + M @ z
        value = float(r.max())
        if value < best:
            best_z, best = z, value
    return qd_r + N @ best_z, best
