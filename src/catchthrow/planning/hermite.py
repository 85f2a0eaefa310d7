"""Piecewise Hermite joint trajectories: cubic (C¹, eqs. 3–9) and quintic (C²).

A trajectory is given by knots (t_k, q_k, q̇_k) (and q̈_k for the quintic).
Evaluation is vectorised over time and joints. No Drake here.
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass, field

import numpy as np


def _as_knots(times_s, positions, velocities, accelerations=None):
    t = np.asarray(times_s, dtype=float)
    q = np.atleast_2d(np.asarray(positions, dtype=float))
    qd = np.atleast_2d(np.asarray(velocities, dtype=float))
    if t.ndim != 1 or len(t) < 2:
        raise ValueError("need at least two knot times")
    if np.any(np.diff(t) <= 0):
        raise ValueError("knot times must be strictly increasing")
    if q.shape != (len(t), q.shape[1]) or qd.shape != q.shape:
        raise ValueError("positions and velocities must be (num_knots, num_joints)")
    if accelerations is None:
        qdd = None
    else:
        qdd = np.atleast_2d(np.asarray(accelerations, dtype=float))
        if qdd.shape != q.shape:
            raise ValueError("accelerations must be (num_knots, num_joints)")
    return t, q, qd, qdd


@dataclass(frozen=True)
class LimitViolation:
    """Where and by how much a trajectory leaves a joint limit."""

    kind: str  # "position" or "velocity" (or "acceleration")
    joint: int  # 0-based joint index
    segment: int  # 0-based segment index
    t_s: float  # time of the worst excess
    value: float  # the trajectory's value there (rad or rad/s)
    limit: float  # the limit it exceeds (positive magnitude)
    excess: float  # |value| - limit (> 0)

    def describe(self) -> str:
        unit = {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s²"}[self.kind]
        return (
            f"joint {self.joint + 1} {self.kind} {self.value:+.3f} {unit} exceeds "
            f"±{self.limit:.3f} {unit} by {self.excess:.3f} {unit} at t = {self.t_s:.3f} s "
            f"(segment {self.segment})"
        )


# d^m/dτ^m τ^p = p!/(p−m)! τ^(p−m): the factor for each (m, p), p ≤ 5.
_DERIVATIVE_FACTORS = [[float(np.prod(np.arange(p - m + 1, p + 1))) if p >= m else 0.0 for p in range(6)] for m in range(3)]


def _cubic_critical_taus(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where each cubic piece's velocity vanishes (two roots, or one for a
    quadratic piece) and where its velocity peaks (the vertex), as τ from
    the piece's start, unclipped; 0 where there is none. c: (K, 4, J)."""
    c1, c2, c3 = c[:, 1], c[:, 2], c[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        # velocity c1 + 2 c2 τ + 3 c3 τ² = 0; velocity vertex at τ = -c2 / (3 c3)
        a, b = 3 * c3, 2 * c2
        disc = np.sqrt(np.maximum(b * b - 4 * a * c1, 0.0))
        big = np.abs(a) > 1e-12
        r1 = np.where(big, (-b + disc) / (2 * a), np.where(np.abs(b) > 1e-12, -c1 / b, 0.0))
        r2 = np.where(big, (-b - disc) / (2 * a), 0.0)
        vertex = np.where(np.abs(c3) > 1e-12, -c2 / (3 * c3), 0.0)
    return r1, r2, vertex


@functools.lru_cache(maxsize=1024)
def _sample_powers(durations_bytes: bytes, n: int, P: int) -> np.ndarray:
    """(K, n, P): τ**p at n evenly spaced samples of each piece (durations
    (K,) as bytes), for `_within_sampled` (cached: a throw's pieces have the
    durations of a few release times)."""
    T = np.frombuffer(durations_bytes)
    tau = np.linspace(0.0, 1.0, n)[None, :] * T[:, None]  # (K, n)
    powers = tau[:, :, None] ** np.arange(P)
    powers.setflags(write=False)
    return powers


@dataclass(frozen=True)
class _PiecewisePolynomial:
    """Shared evaluation of a piecewise polynomial with per-segment coefficients.

    coefficients[k, p, j] multiplies τ**p on segment k for joint j, with
    τ = t - t_k in seconds (not normalised), so derivatives are direct.
    """

    times_s: np.ndarray
    coefficients: np.ndarray = field(repr=False)

    @property
    def start_time_s(self) -> float:
        return float(self.times_s[0])

    @property
    def end_time_s(self) -> float:
        return float(self.times_s[-1])

    @property
    def num_joints(self) -> int:
        return self.coefficients.shape[2]

    def _segment_and_tau(self, t_s):
        t = np.clip(np.asarray(t_s, dtype=float), self.times_s[0], self.times_s[-1])
        k = np.clip(np.searchsorted(self.times_s, t, side="right") - 1, 0, len(self.times_s) - 2)
        return k, t - self.times_s[k]

    def _segment_at(self, t: float) -> tuple[int, float]:
        """(segment, τ) of one time, clamped to the trajectory."""
        times = self._scalar_times()
        t = min(max(t, times[0]), times[-1])
        k = min(max(bisect.bisect_right(times, t) - 1, 0), len(times) - 2)
        return k, t - times[k]

    def _scalar_times(self) -> list[float]:
        """The knot times as plain floats (bisect on a list: no numpy scalars per step)."""
        times = self.__dict__.get("_times_list")
        if times is None:
            times = self.times_s.tolist()
            object.__setattr__(self, "_times_list", times)
        return times

    def _scaled(self, derivative: int) -> list[np.ndarray]:
        """Per derivative, the coefficients times their derivative factors:
        [p] (K, J) for p = derivative … P−1 (computed once per trajectory:
        the same products the per-call Horner formed, so the same values)."""
        cache = self.__dict__.get("_scaled_cache")
        if cache is None:
            cache = {}
            object.__setattr__(self, "_scaled_cache", cache)
        scaled = cache.get(derivative)
        if scaled is None:
            c = self.coefficients
            scaled = cache[derivative] = [
                _DERIVATIVE_FACTORS[derivative][p] * c[:, p] for p in range(derivative, c.shape[1])
            ]
        return scaled

    def _horner(self, k: int, tau: float, derivative: int) -> np.ndarray:
        scaled = self._scaled(derivative)
        out = scaled[-1][k]
        for row in reversed(scaled[:-1]):  # Horner in τ
            out = out * tau + row[k]
        return out if len(scaled) > 1 else out.copy()

    def _eval_scalar(self, t: float, derivative: int) -> np.ndarray:
        """Fast path for one time (the simulator asks every 1 ms)."""
        k, tau = self._segment_at(t)
        return self._horner(k, tau, derivative)

    def state(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(q(t), q̇(t)) at one time, sharing the segment lookup."""
        k, tau = self._segment_at(float(t_s))
        return self._horner(k, tau, 0), self._horner(k, tau, 1)

    def _eval(self, t_s, derivative: int):
        if np.ndim(t_s) == 0:
            return self._eval_scalar(float(t_s), derivative)
        k, tau = self._segment_and_tau(np.atleast_1d(t_s))
        c = self.coefficients[k]  # (N, P, J)
        order = c.shape[1]
        out = np.zeros((len(tau), c.shape[2]))
        for p in range(derivative, order):
            factor = np.prod(np.arange(p - derivative + 1, p + 1)) if derivative else 1.0
            out += factor * c[:, p, :] * (tau ** (p - derivative))[:, None]
        return out

    def position(self, t_s):
        """q(t) in rad: shape (J,) for scalar t, (N, J) for an array."""
        return self._eval(t_s, 0)

    def velocity(self, t_s):
        """q̇(t) in rad/s."""
        return self._eval(t_s, 1)

    def acceleration(self, t_s):
        """q̈(t) in rad/s²."""
        return self._eval(t_s, 2)

    # Samples per segment for limit checks: the miss of a peak of a cubic or
    # quintic on a 0.45 s segment is far below 1e-4 rad/s at this density.
    _SAMPLES_PER_SEGMENT = 151

    def _segment_values(self, derivative: int, n: int | None = None):
        """(tau (K, n) absolute times, values (K, n, J)) sampled per segment."""
        n = n or self._SAMPLES_PER_SEGMENT
        T = np.diff(self.times_s)
        tau = np.linspace(0.0, 1.0, n)[None, :] * T[:, None]
        c = self.coefficients
        out = np.zeros((c.shape[0], n, c.shape[2]))
        for p in range(derivative, c.shape[1]):
            factor = np.prod(np.arange(p - derivative + 1, p + 1)) if derivative else 1.0
            out += factor * c[:, None, p, :] * (tau ** (p - derivative))[:, :, None]
        return tau + self.times_s[:-1, None], out

    def limit_violations(
        self,
        position_limit_rad=None,
        velocity_limit_radps=None,
        acceleration_limit_radps2=None,
        tolerance: float = 1e-9,
    ) -> list[LimitViolation]:
        """Every (kind, joint, segment) whose worst value exceeds its limit.

        Limits are symmetric magnitudes (arrays of length J or None to skip).
        """
        violations = []
        checks = [
            ("position", position_limit_rad, 0),
            ("velocity", velocity_limit_radps, 1),
            ("acceleration", acceleration_limit_radps2, 2),
        ]
        for kind, limit, derivative in checks:
            if limit is None:
                continue
            limit = np.broadcast_to(np.asarray(limit, dtype=float), (self.num_joints,))
            t, values = self._segment_values(derivative)
            excess = np.abs(values) - limit[None, None, :]
            worst = excess.max(axis=1)  # (K, J)
            for k, j in zip(*np.nonzero(worst > tolerance), strict=True):
                i = int(np.argmax(excess[k, :, j]))
                violations.append(
                    LimitViolation(
                        kind=kind,
                        joint=int(j),
                        segment=int(k),
                        t_s=float(t[k, i]),
                        value=float(values[k, i, j]),
                        limit=float(limit[j]),
                        excess=float(excess[k, i, j]),
                    )
                )
        return violations

    def within_limits(self, position_limit_rad, velocity_limit_radps, tolerance: float = 1e-9) -> bool:
        """Whether `exact_limit_violations` finds none, without building its report."""
        if self.coefficients.shape[1] != 4:
            return self._within_sampled(position_limit_rad, velocity_limit_radps, tolerance)
        return self._within_exactly(position_limit_rad, velocity_limit_radps, tolerance)

    def exact_limit_violations(self, position_limit_rad, velocity_limit_radps, tolerance: float = 1e-9):
        """`limit_violations` for position and velocity, exact for piecewise
        cubics (the cubic Hermite, Ruckig's segments): each piece's extremes
        are at its ends or where its derivative vanishes (a quadratic's roots
        for the position, the vertex for the velocity). Other orders are
        sampled, as `limit_violations` samples them."""
        c = self.coefficients
        if c.shape[1] != 4:
            if self._within_sampled(position_limit_rad, velocity_limit_radps, tolerance):
                return []  # the common case: the same samples, fewer operations
            return self.limit_violations(position_limit_rad, velocity_limit_radps, tolerance=tolerance)
        if self._within_exactly(position_limit_rad, velocity_limit_radps, tolerance):
            return []  # the common case, answered without building any report
        T = np.diff(self.times_s)[:, None]  # (K, 1)
        c0, c1, c2, c3 = c[:, 0], c[:, 1], c[:, 2], c[:, 3]  # (K, J)
        r1, r2, vertex = _cubic_critical_taus(c)
        candidates = {
            "position": (np.stack([np.zeros_like(r1), np.broadcast_to(T, r1.shape), r1, r2]), 0, position_limit_rad),
            "velocity": (np.stack([np.zeros_like(r1), np.broadcast_to(T, r1.shape), vertex]), 1, velocity_limit_radps),
        }
        violations = []
        for kind, (tau, derivative, limit) in candidates.items():
            tau = np.clip(np.nan_to_num(tau), 0.0, T[None, :, :])  # (n, K, J)
            if derivative == 0:
                values = c0 + c1 * tau + c2 * tau**2 + c3 * tau**3
            else:
                values = c1 + 2 * c2 * tau + 3 * c3 * tau**2
            limit = np.broadcast_to(np.asarray(limit, dtype=float), (self.num_joints,))
            excess = np.abs(values) - limit
            worst = excess.max(axis=0)  # (K, J)
            for k, j in zip(*np.nonzero(worst > tolerance), strict=True):
                i = int(np.argmax(excess[:, k, j]))
                violations.append(
                    LimitViolation(
                        kind=kind, joint=int(j), segment=int(k), t_s=float(self.times_s[k] + tau[i, k, j]),
                        value=float(values[i, k, j]), limit=float(limit[j]), excess=float(excess[i, k, j]),
                    )
                )
        return violations

    def _within_sampled(self, position_limit_rad, velocity_limit_radps, tolerance: float) -> bool:
        """Whether position and velocity stay within the limits at the samples
        of `limit_violations` (powers of τ against the coefficients: one
        product per derivative)."""
        c = self.coefficients  # (K, P, J)
        P = c.shape[1]
        powers = _sample_powers(np.diff(self.times_s).tobytes(), self._SAMPLES_PER_SEGMENT, P)  # (K, n, P)
        position = powers @ c
        velocity = powers[:, :, : P - 1] @ (c[:, 1:] * np.arange(1, P)[None, :, None])
        return bool(
            np.all(np.abs(position) <= np.asarray(position_limit_rad, float) + tolerance)
            and np.all(np.abs(velocity) <= np.asarray(velocity_limit_radps, float) + tolerance)
        )

    def _within_exactly(self, position_limit_rad, velocity_limit_radps, tolerance: float) -> bool:
        """Whether a piecewise cubic stays within both limits: the values at
        each piece's start, end, velocity roots and velocity vertex (the
        extremes `exact_limit_violations` looks at), in few array operations.

        The velocity c1 + b τ + a τ² (b = 2 c2, a = 3 c3) has its roots at
        q/a and c1/q with q = −(b + sign(b)·√(b² − 4 a c1))/2 (the stable
        form: a linear piece's root is c1/q = −c1/b), its vertex at −c2/a.
        Where a or q vanish the quotient is ±inf (clipped to the piece's
        ends) or NaN (no such point: every comparison with NaN is false).
        """
        c, t = self.coefficients, self.times_s
        c0, c1, c2, c3 = c[:, 0], c[:, 1], c[:, 2], c[:, 3]
        # In place where it can be: the call is on the throw's hot path, and
        # its cost is the number of array operations, not their size.
        a, b = 3.0 * c3, 2.0 * c2
        q = b * b
        q -= 4.0 * a * c1
        np.maximum(q, 0.0, out=q)
        np.sqrt(q, out=q)
        np.copysign(q, b, out=q)
        q += b
        q *= -0.5
        T = (t[1:] - t[:-1])[:, None]  # (K, 1)
        tau = np.empty((5,) + c0.shape)
        tau[0] = 0.0
        tau[1] = T
        with np.errstate(divide="ignore", invalid="ignore"):
            np.divide(q, a, out=tau[2])
            np.divide(c1, q, out=tau[3])
            np.divide(-c2, a, out=tau[4])
        np.maximum(tau, 0.0, out=tau)
        np.minimum(tau, T, out=tau)  # NaN stays NaN
        x = tau * c3  # |position| = |c0 + τ (c1 + τ (c2 + τ c3))|, (5, K, J)
        x += c2
        x *= tau
        x += c1
        x *= tau
        x += c0
        np.abs(x, out=x)
        if (x > np.asarray(position_limit_rad, float) + tolerance).any():
            return False
        x = tau * a  # |velocity| = |c1 + τ (b + τ a)|
        x += b
        x *= tau
        x += c1
        np.abs(x, out=x)
        return not (x > np.asarray(velocity_limit_radps, float) + tolerance).any()

    def peak_speed_ratio(self, velocity_limit_radps) -> float:
        """max_t max_j |q̇_j(t)| / limit_j."""
        _, v = self._segment_values(1)
        return float(np.max(np.abs(v) / np.asarray(velocity_limit_radps)))


class _HermiteKnots(_PiecewisePolynomial):
    """A piecewise Hermite given by its knots (subclasses: `_coefficients`)."""

    @classmethod
    def from_knot_arrays(cls, t, q, qd):
        """The same trajectory from knot arrays already of the right shapes
        and dtype (t (N,) increasing, q and q̇ (N, J)): no conversion or
        validation (the transition's hot path builds its knots itself)."""
        traj = cls.__new__(cls)
        _PiecewisePolynomial.__init__(traj, times_s=t, coefficients=cls._coefficients(t, q, qd))
        return traj


class CubicHermiteTrajectory(_HermiteKnots):
    """Piecewise cubic Hermite of eqs. (3)–(9): C¹, interpolates q and q̇ at knots."""

    def __init__(self, times_s, positions_rad, velocities_radps):
        t, q, qd, _ = _as_knots(times_s, positions_rad, velocities_radps)
        super().__init__(times_s=t, coefficients=self._coefficients(t, q, qd))

    @staticmethod
    def _coefficients(t, q, qd, qdd=None):
        dt = np.diff(t)[:, None]
        q0, q1, v0, v1 = q[:-1], q[1:], qd[:-1], qd[1:]
        # Expanding eq. (5) with s = τ/Δt gives these power-basis coefficients.
        c = np.empty((len(dt), 4, q.shape[1]))
        c[:, 0] = q0
        c[:, 1] = v0
        c[:, 2] = (3 * (q1 - q0) / dt - 2 * v0 - v1) / dt
        c[:, 3] = (2 * (q0 - q1) / dt + v0 + v1) / dt**2
        return c


def hermite_basis(s):
    """The cubic Hermite basis of eqs. (6)–(9): (h00, h10, h01, h11)."""
    s = np.asarray(s, dtype=float)
    return (
        2 * s**3 - 3 * s**2 + 1,
        s**3 - 2 * s**2 + s,
        -2 * s**3 + 3 * s**2,
        s**3 - s**2,
    )


class QuinticHermiteTrajectory(_HermiteKnots):
    """Piecewise quintic Hermite: C², interpolates q, q̇ and q̈ at knots.

    Knot accelerations default to zero, which makes the acceleration
    continuous through every knot (the paper's proposed fix for the spike at
    t_r, §6.2B).
    """

    def __init__(self, times_s, positions_rad, velocities_radps, accelerations_radps2=None):
        t, q, qd, qdd = _as_knots(times_s, positions_rad, velocities_radps, accelerations_radps2)
        super().__init__(times_s=t, coefficients=self._coefficients(t, q, qd, qdd))

    @staticmethod
    def _coefficients(t, q, qd, qdd=None):
        if qdd is None:
            qdd = np.zeros_like(q)
        T = np.diff(t)[:, None]
        q0, q1, v0, v1, a0, a1 = q[:-1], q[1:], qd[:-1], qd[1:], qdd[:-1], qdd[1:]
        c = np.empty((len(T), 6, q.shape[1]))
        c[:, 0], c[:, 1], c[:, 2] = q0, v0, a0 / 2
        # Solve the 3x3 end conditions in closed form (standard quintic).
        h = q1 - q0
        c[:, 3] = (20 * h - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
        c[:, 4] = (-30 * h + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (2 * T**4)
        c[:, 5] = (12 * h - 6 * (v1 + v0) * T + (a1 - a0) * T**2) / (2 * T**5)
        return c

class PiecewisePolynomialTrajectory(_PiecewisePolynomial):
    """Any piecewise polynomial in the shared representation (the sum of two
    trajectories, `add_trajectories`); a piecewise cubic keeps the exact
    limit check."""


def _taylor_shift(c: np.ndarray, d: float) -> np.ndarray:
    """Coefficients (P, J) in τ re-expressed in τ' = τ − d."""
    out = np.zeros_like(c)
    for p in range(c.shape[0]):
        for i in range(p, c.shape[0]):
            out[p] += math.comb(i, p) * c[i] * d ** (i - p)
    return out


def add_trajectories(a: _PiecewisePolynomial, b: _PiecewisePolynomial) -> PiecewisePolynomialTrajectory:
    """a + b on a's time span, b counted as zero outside its own span (so b
    should start and end at rest, with zero value, where a continues). The
    pieces are split at the union of both knot sequences; the degree is the
    larger of the two."""
    t_a, t_b = np.asarray(a.times_s), np.asarray(b.times_s)
    inner = t_b[(t_b > t_a[0]) & (t_b < t_a[-1])]
    times = np.union1d(t_a, inner)
    order = max(a.coefficients.shape[1], b.coefficients.shape[1])
    coefficients = np.zeros((len(times) - 1, order, a.num_joints))
    for k, t0 in enumerate(times[:-1]):
        t_mid = 0.5 * (t0 + times[k + 1])
        for traj in (a, b):
            tt = np.asarray(traj.times_s)
            if not tt[0] <= t_mid <= tt[-1]:
                continue
            i = min(max(int(np.searchsorted(tt, t_mid, side="right")) - 1, 0), len(tt) - 2)
            c = traj.coefficients[i]
            coefficients[k, : c.shape[0]] += _taylor_shift(c, t0 - float(tt[i]))
    return PiecewisePolynomialTrajectory(times_s=times, coefficients=coefficients)


TRAJECTORY_ORDERS = {"cubic": CubicHermiteTrajectory, "quintic": QuinticHermiteTrajectory}
HermiteTrajectory = CubicHermiteTrajectory | QuinticHermiteTrajectory  # either order


def make_trajectory(order: str, times_s, positions_rad, velocities_radps):
    """Build the trajectory of the named order ("cubic" or "quintic")."""
    return TRAJECTORY_ORDERS[order](times_s, positions_rad, velocities_radps)
