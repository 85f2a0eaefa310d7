"""The throw oracle: from this catch state, can any throw land on that target?

Offline and unhurried (up to seconds per question), independent of the
planners it judges: it shares none of their search (no release library, no
design, no load bisection); it uses only the robot's kinematics and the
project's throw shapes, so a witness is a throw the planners could make.

The question. Given a measured catch state (q_c, q̇_c) and a target (the
ball centre's landing point), is there a release (q_r, q̇_r) and a release
time Δt_r in [0.2, 0.6] s whose throw

- has one of the project's shapes: the cubic or the quintic Hermite
  (q_c, q̇_c) → (q_r, q̇_r) at Δt_r → rest a tail later (eqs. 3–9), or
  Ruckig's time-optimal segment to (q_r, q̇_r) and to rest;
- keeps every joint within its rated position, within THROW_SPEED_FRACTION of
  its rated speed (the headroom every planner keeps for tracking) and within
  the throw's acceleration bound (`robot.limits`);
- and lands the ball on the target by eq. (11)?

How it answers. A cheap proof first: the fastest the ball point can move at
that share of rated speed (the sum over joints of speed times the largest
distance of the ball point from the joint's axis) and the highest it can be
bound the throw's range; a target beyond it is refused, `beyond_range`.
Then, once per target, the release speed floor: the least share of rated
speed with which any release state (within the rated positions, the ball at
least MIN_RELEASE_HEIGHT_M above the floor) lands on it, by a multi-start
search; a target whose floor is above THROW_SPEED_FRACTION is refused,
`beyond_speed`, whatever the catch. Otherwise a global multi-start search:
for each order and each Δt_r on a
grid, SLSQP minimises the throw's load s (the largest joint speed share and
acceleration share over the throw's samples) over (q_r, q̇_r) with the
landing held exactly. Starts: the catch configuration, that configuration
turned to face the target, the speed floor's release configurations, and
seeded perturbations of the first two; each solve is
warm-started from the best found so far. A candidate is a witness only after
an exact check of its throw. The answer is the witness or, for a no, the
best margin THROW_SPEED_FRACTION − s found (`no_throw_found`: not a proof).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from catchthrow import seeds
from catchthrow.flight.gravity import STANDARD_GRAVITY_MPS2
from catchthrow.planning import ruckig_segment
from catchthrow.planning.hermite import make_trajectory
from catchthrow.robot import kinematics
from catchthrow.robot.limits import (
    POSITION_LIMIT_RAD,
    THROW_ACCELERATION_LIMIT_RADPS2,
    THROW_SPEED_FRACTION,
    VELOCITY_LIMIT_RADPS,
)

# Δt_r in [0.2, 0.6] s, most often the answer first (a witness ends the search).
RELEASE_OFFSETS_S = (0.45, 0.60, 0.30, 0.20)
ORDERS = ("cubic", "quintic")
# Samples of the throw (release segment, then the tail to rest) in the search;
# the witness is checked exactly (cubic) or at ACCEPT_SAMPLES (quintic).
SEARCH_SAMPLES = 16
TAIL_SEARCH_SAMPLES = 4
ACCEPT_SAMPLES = 600
RANDOM_STARTS = 1
# The quintic is tried from this many starts: the cubic's best release and the catch configuration.
QUINTIC_STARTS = 2
MAX_ITERATIONS = 100
PERTURBATION_RAD = 0.4
ELEVATIONS_RAD = np.deg2rad(np.arange(-10.0, 71.0, 10.0))
LANDING_TOLERANCE_M = 1e-6
# The ball point at release at least this high above the floor (world z = 0).
MIN_RELEASE_HEIGHT_M = 0.2
FLOOR_STARTS = 12
# The search lets joint speeds reach this share of rated, so that a throw
# beyond the limits still converges and its margin is measured.
SEARCH_SPEED_SHARE_MAX = 2.0


@dataclass(frozen=True)
class ThrowWitness:
    order: str  # "cubic", "quintic" or "ruckig"
    release_offset_s: float
    q_r_rad: np.ndarray
    qd_r_radps: np.ndarray
    load: float  # largest speed or acceleration share (feasible: ≤ THROW_SPEED_FRACTION)
    landing_error_m: float

    def to_dict(self) -> dict:
        return {
            "order": self.order, "release_offset_s": self.release_offset_s, "q_r_rad": self.q_r_rad.tolist(),
            "qd_r_radps": self.qd_r_radps.tolist(), "load": self.load, "landing_error_m": self.landing_error_m,
        }


@dataclass(frozen=True)
class Throwability:
    throwable: bool
    reason: str  # "throwable", "beyond_range", "beyond_speed" or "no_throw_found"
    margin: float  # THROW_SPEED_FRACTION − the least load found (> 0 with a witness); −inf when refuted
    witness: ThrowWitness | None  # the feasible throw, or the least loaded one found
    solves: int
    range_bound_m: float  # the proof's bound on the throw's horizontal reach from the base axis

    def to_dict(self) -> dict:
        return {
            "throwable": self.throwable, "reason": self.reason, "margin": self.margin,
            "witness": None if self.witness is None else self.witness.to_dict(), "solves": self.solves,
            "range_bound_m": self.range_bound_m,
        }


# --- the cheap proof -------------------------------------------------------------


def _axis_to_ball_point_bounds_m() -> np.ndarray:
    """For each joint, an upper bound on the distance of the ball point from
    the joint's axis in any configuration: the lengths of the chain from a
    point on that axis (the joint's MDH origin) to the ball point."""
    offsets = list(kinematics.MDH_D_M[1:]) + [kinematics.GRIPPER_OFFSET_M + float(kinematics.P_GB_M[1])]
    # Joint j's origin; then d_{j+1}, …, d_7 and the gripper's offset to the ball point.
    return np.array([sum(abs(d) for d in offsets[j:]) for j in range(kinematics.NUM_JOINTS)])


def ball_point_speed_bound_mps(speed_fraction: float = THROW_SPEED_FRACTION) -> float:
    """No joint velocity within `speed_fraction` of rated moves the ball point faster."""
    return float(speed_fraction * VELOCITY_LIMIT_RADPS @ _axis_to_ball_point_bounds_m())


def range_bound_m(base_m, target_height_m: float, speed_fraction: float = THROW_SPEED_FRACTION) -> float:
    """An upper bound on the horizontal distance from the base's vertical
    axis at which a ball released by the arm can cross the plane at
    `target_height_m`: the ball point is at most the chain's length from the
    shoulder, and from the highest such point at the bounded speed no
    ballistic flight goes farther than (v/g)·√(v² + 2 g h)."""
    shoulder_z = float(base_m[2]) + float(kinematics.MDH_D_M[0])
    reach = float(_axis_to_ball_point_bounds_m()[1])  # from the shoulder (joint 2's origin)
    h = max(shoulder_z + reach - target_height_m, 0.0)
    v = ball_point_speed_bound_mps(speed_fraction)
    return reach + v / STANDARD_GRAVITY_MPS2 * np.sqrt(v * v + 2.0 * STANDARD_GRAVITY_MPS2 * h)


# --- the throw's shape, sampled (affine in the knots) -------------------------------


@functools.cache
def _basis(order: str, release_offset_s: float, tail_s: float) -> np.ndarray:
    """(3, n, 4): position, velocity and acceleration at the search's samples
    as weights on (q_c, q̇_c, q_r, q̇_r) of one joint (a Hermite is linear
    in its knot values; the final knot is q_r + q̇_r tail/2 at rest)."""
    tau = np.concatenate([
        np.linspace(0.0, release_offset_s, SEARCH_SAMPLES, endpoint=False),
        release_offset_s + np.linspace(0.0, tail_s, TAIL_SEARCH_SAMPLES),
    ])
    times = np.array([0.0, release_offset_s, release_offset_s + tail_s])
    columns = []
    for unit in np.eye(4):
        q_c, qd_c, q_r, qd_r = unit
        traj = make_trajectory(order, times, [[q_c], [q_r], [q_r + qd_r * tail_s / 2]], [[qd_c], [qd_r], [0.0]])
        columns.append(np.stack([traj.position(tau)[:, 0], traj.velocity(tau)[:, 0], traj.acceleration(tau)[:, 0]]))
    return np.stack(columns, axis=-1)


def _throw(order: str, q_c, qd_c, q_r, qd_r, release_offset_s: float, tail_s: float):
    times = np.array([0.0, release_offset_s, release_offset_s + tail_s])
    return make_trajectory(order, times, np.stack([q_c, q_r, q_r + qd_r * tail_s / 2]), np.stack([qd_c, qd_r, 0 * qd_r]))


def hermite_throw_load(order: str, q_c, qd_c, q_r, qd_r, release_offset_s: float, tail_s: float) -> float | None:
    """The exact check of a Hermite throw: its load (largest speed share, and
    acceleration share scaled so that the bound counts as THROW_SPEED_FRACTION),
    or None when it leaves the rated positions."""
    traj = _throw(order, q_c, qd_c, q_r, qd_r, release_offset_s, tail_s)
    if not traj.within_limits(POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS * 10.0):
        return None
    end = release_offset_s + tail_s
    # The cubic's velocity peaks at a vertex and its acceleration is linear
    # per piece; the quintic's are sampled densely.
    tau = np.union1d(np.linspace(0.0, end, ACCEPT_SAMPLES), [0.0, release_offset_s - 1e-12, release_offset_s, end])
    speed = float(np.max(np.abs(traj.velocity(tau)) / VELOCITY_LIMIT_RADPS))
    if order == "cubic":
        speed = max(speed, float(traj.peak_speed_ratio(VELOCITY_LIMIT_RADPS)))
    accel = float(np.max(np.abs(traj.acceleration(tau)) / THROW_ACCELERATION_LIMIT_RADPS2))
    return max(speed, THROW_SPEED_FRACTION * accel)


def ruckig_throw_load(q_c, qd_c, q_r, qd_r, max_release_offset_s: float) -> float | None:
    """Ruckig's time-optimal throw (from q̈_c = 0) to the release and to rest:
    THROW_SPEED_FRACTION (its limits are the throw's) when it reaches the
    release within `max_release_offset_s` within the rated positions and
    speeds, else None. A longer Δt_r is always possible for a time-optimal
    segment, so a shorter one qualifies for the whole range."""
    if np.any(np.abs(qd_r) > THROW_SPEED_FRACTION * VELOCITY_LIMIT_RADPS * (1 + 1e-12)):
        return None
    try:
        first = ruckig_segment.to_release(q_c, qd_c, np.zeros(7), q_r, qd_r)
        rest = ruckig_segment.to_rest(q_r, qd_r)
    except ruckig_segment.RuckigUnsolved:
        return None
    if first.duration > max_release_offset_s:
        return None
    if not (ruckig_segment.within_rated(first) and ruckig_segment.within_rated(rest)):
        return None
    return THROW_SPEED_FRACTION


# --- the landing, eq. (11) -----------------------------------------------------------


def _landing_miss(q_r, qd_r, base_m, target_m) -> np.ndarray:
    _, p, J = kinematics.gripper_pose_point_and_jacobian(q_r)
    p = p + base_m
    v = J[3:] @ qd_r
    disc = v[2] ** 2 + 2.0 * STANDARD_GRAVITY_MPS2 * (p[2] - target_m[2])
    tof = (v[2] + np.sqrt(max(disc, 1e-12))) / STANDARD_GRAVITY_MPS2
    return p[:2] + v[:2] * tof - target_m[:2]


def _aimed_velocity(q_r, base_m, target_m) -> np.ndarray | None:
    """A joint velocity that lands from q_r: of the ballistic velocities at
    ELEVATIONS_RAD, the one whose rated-speed-weighted least-norm joint
    velocity is the smallest share of rated speed."""
    _, p, J = kinematics.gripper_pose_point_and_jacobian(q_r)
    p = p + base_m
    J_v = J[3:]
    d_xy = target_m[:2] - p[:2]
    d = float(np.hypot(*d_xy))
    dz = float(target_m[2] - p[2])
    W = np.diag(VELOCITY_LIMIT_RADPS**2)
    best, best_share = None, np.inf
    for theta in ELEVATIONS_RAD:
        rise = d * np.tan(theta) - dz
        if rise <= 0.0 or d < 1e-6:
            continue
        t = np.sqrt(2.0 * rise / STANDARD_GRAVITY_MPS2)
        horizontal = d / t
        v = np.array([*(d_xy / d * horizontal), horizontal * np.tan(theta)])
        qd = W @ J_v.T @ np.linalg.solve(J_v @ W @ J_v.T + 1e-9 * np.eye(3), v)
        share = float(np.max(np.abs(qd) / VELOCITY_LIMIT_RADPS))
        if share < best_share:
            best, best_share = qd, share
    return best


# --- the search ------------------------------------------------------------------------


def _height_above_floor_m(q_r, base_m) -> float:
    return float(kinematics.point_position(q_r)[2] + base_m[2]) - MIN_RELEASE_HEIGHT_M


def _height_jacobian(x) -> np.ndarray:
    out = np.zeros(15)
    out[:7] = kinematics.gripper_pose_point_and_jacobian(x[:7])[2][5]  # d(ball point z)/dq
    return out


def _slsqp(G, h, x0, base_m, target_m):
    """min s over x = (q_r, q̇_r/q̇max, s) subject to G x + h ≥ 0, the release
    height and the landing: (q_r, q̇_r, the landing miss)."""
    vmax = VELOCITY_LIMIT_RADPS

    def eq(x):
        return _landing_miss(x[:7], x[7:14] * vmax, base_m, target_m)

    x0 = np.array(x0, float)
    x0[14] = max(0.0, float(np.max(-(G @ x0 + h))) + 1e-3)  # the smallest s with the rows in s satisfied at x0
    share = SEARCH_SPEED_SHARE_MAX
    bounds = [(-q, q) for q in POSITION_LIMIT_RAD] + [(-share, share)] * 7 + [(0.0, 2.0 * share)]
    res = minimize(
        lambda x: x[14], x0, jac=lambda x: np.eye(15)[14], method="SLSQP", bounds=bounds,
        constraints=[
            {"type": "eq", "fun": eq},
            {"type": "ineq", "fun": lambda x: G @ x + h, "jac": lambda x: G},
            {"type": "ineq", "fun": lambda x: _height_above_floor_m(x[:7], base_m), "jac": _height_jacobian},
        ],
        options={"maxiter": MAX_ITERATIONS, "ftol": 1e-9},
    )
    x = res.x
    ok = _height_above_floor_m(x[:7], base_m) >= -1e-9
    return x[:7].copy(), x[7:14] * vmax, float(np.linalg.norm(eq(x))) if ok else np.inf


def _throw_constraints(order, release_offset_s, tail_s, q_c, qd_c) -> tuple[np.ndarray, np.ndarray]:
    """(G, h) with G x + h ≥ 0 ⇔ at the samples the throw's positions are
    within the rated limits and its speed and acceleration shares are ≤ s."""
    B = _basis(order, release_offset_s, tail_s)  # (3, n, 4)
    n = B.shape[1]
    qmax, vmax = POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS
    amax = THROW_ACCELERATION_LIMIT_RADPS2 / THROW_SPEED_FRACTION  # the bound counts as the fraction
    rows, consts = [], []
    for k, scale in ((0, None), (1, vmax), (2, amax)):
        for j in range(7):
            # derivative k at each sample: B[k,:,0] q_c + B[k,:,1] q̇_c + B[k,:,2] q_r + B[k,:,3] u vmax
            const = B[k, :, 0] * q_c[j] + B[k, :, 1] * qd_c[j]
            A = np.zeros((n, 15))
            A[:, j] = B[k, :, 2]
            A[:, 7 + j] = B[k, :, 3] * vmax[j]
            if scale is None:  # −qmax ≤ A x + c ≤ qmax
                rows += [-A, A]
                consts += [qmax[j] - const, qmax[j] + const]
            else:  # |A x + c| / scale ≤ s
                for sign in (-1.0, 1.0):
                    G = sign * A / scale[j]
                    G[:, 14] = 1.0
                    rows.append(G)
                    consts.append(sign * const / scale[j])
    return np.concatenate(rows), np.concatenate(consts)


def _release_rows() -> tuple[np.ndarray, np.ndarray]:
    """(G, h): |q̇_r,j| / q̇max_j ≤ s (the release state's own speed share)."""
    G = np.zeros((14, 15))
    for j in range(7):
        G[2 * j, 7 + j], G[2 * j + 1, 7 + j] = -1.0, 1.0
        G[2 * j, 14] = G[2 * j + 1, 14] = 1.0
    return G, np.zeros(14)


def _facing(q, base_m, target_m) -> np.ndarray:
    """q with joint 1 turned so that the ball point's bearing from the base is the target's."""
    p = kinematics.point_position(q) + base_m
    turn = np.arctan2(target_m[1] - base_m[1], target_m[0] - base_m[0]) - np.arctan2(p[1] - base_m[1], p[0] - base_m[0])
    out = np.array(q, float)
    out[0] = np.clip(q[0] + (turn + np.pi) % (2 * np.pi) - np.pi, -POSITION_LIMIT_RAD[0], POSITION_LIMIT_RAD[0])
    return out


@dataclass(frozen=True)
class SpeedFloor:
    """The least share of rated speed any release state lands on a target with."""

    share: float  # inf when no start converged
    q_r_rad: tuple[np.ndarray, ...]  # the converged releases, least share first


def release_speed_floor(target_m, *, base_m, seed: int = 0) -> SpeedFloor:
    """Multi-start SLSQP over (q_r, q̇_r): min max_j |q̇_r,j|/q̇max_j with the
    landing on the target and the release height held."""
    return _release_speed_floor(tuple(np.asarray(target_m, float)), tuple(np.asarray(base_m, float)), seed)


@functools.lru_cache(maxsize=256)
def _release_speed_floor(target_m: tuple, base_m: tuple, seed: int) -> SpeedFloor:
    target, base = np.array(target_m), np.array(base_m)
    rng = seeds.rng("throw_oracle", seed, 0, 0)
    G, h = _release_rows()
    found = []
    for _ in range(FLOOR_STARTS):
        q0 = _facing(rng.uniform(-POSITION_LIMIT_RAD, POSITION_LIMIT_RAD) * 0.8, base, target)
        qd0 = _aimed_velocity(q0, base, target)
        if qd0 is None:
            continue
        q_r, qd_r, miss = _slsqp(G, h, np.concatenate([q0, qd0 / VELOCITY_LIMIT_RADPS, [0.0]]), base, target)
        if miss <= LANDING_TOLERANCE_M:
            found.append((float(np.max(np.abs(qd_r) / VELOCITY_LIMIT_RADPS)), q_r))
    found.sort(key=lambda f: f[0])
    return SpeedFloor(found[0][0] if found else np.inf, tuple(q for _, q in found))


def _starts(q_c, floor: SpeedFloor, base_m, target_m, rng) -> list[np.ndarray]:
    q_c = np.clip(np.asarray(q_c, float), -POSITION_LIMIT_RAD, POSITION_LIMIT_RAD)
    turned = _facing(q_c, base_m, target_m)
    starts = [q_c, turned, *floor.q_r_rad[:2]]
    for q in (q_c, turned):
        for _ in range(RANDOM_STARTS):
            starts.append(np.clip(q + rng.uniform(-PERTURBATION_RAD, PERTURBATION_RAD, 7),
                                  -POSITION_LIMIT_RAD, POSITION_LIMIT_RAD))
    return starts


def throwability(
    q_c_rad,
    qd_c_radps,
    target_m,
    *,
    base_m,
    tail_s: float,
    seed: int = 0,
    orders: tuple[str, ...] = ORDERS,
    release_offsets_s: tuple[float, ...] = RELEASE_OFFSETS_S,
    stop_at_witness: bool = True,
) -> Throwability:
    """The oracle's answer for one catch state and one target (world frame,
    the ball centre's landing point); `seed` draws its starts."""
    q_c, qd_c = np.asarray(q_c_rad, float), np.asarray(qd_c_radps, float)
    base_m, target_m = np.asarray(base_m, float), np.asarray(target_m, float)
    bound = range_bound_m(base_m, float(target_m[2]))
    if float(np.hypot(*(target_m[:2] - base_m[:2]))) > bound:
        return Throwability(False, "beyond_range", -np.inf, None, 0, bound)
    floor = release_speed_floor(target_m, base_m=base_m, seed=seed)
    if floor.share > THROW_SPEED_FRACTION:
        return Throwability(False, "beyond_speed", THROW_SPEED_FRACTION - floor.share, None, 0, bound)
    rng = seeds.rng("throw_oracle", seed, 0, 1)
    starts = _starts(q_c, floor, base_m, target_m, rng)
    best: ThrowWitness | None = None
    solves = 0
    max_offset = max(release_offsets_s)
    for order in orders:
        for offset in release_offsets_s:
            G, h = _throw_constraints(order, offset, tail_s, q_c, qd_c)
            tries = ([best.q_r_rad] if best is not None else []) + list(starts)
            if order != orders[0]:
                tries = tries[:QUINTIC_STARTS]
            for q0 in tries:
                qd0 = _aimed_velocity(q0, base_m, target_m)
                if qd0 is None:
                    continue
                solves += 1
                x0 = np.concatenate([q0, qd0 / VELOCITY_LIMIT_RADPS, [0.0]])
                q_r, qd_r, miss = _slsqp(G, h, x0, base_m, target_m)
                if miss > LANDING_TOLERANCE_M:
                    continue
                load = hermite_throw_load(order, q_c, qd_c, q_r, qd_r, offset, tail_s)
                found = None if load is None else ThrowWitness(order, offset, q_r, qd_r, load, miss)
                if (found is None or found.load > THROW_SPEED_FRACTION) and ruckig_throw_load(
                    q_c, qd_c, q_r, qd_r, max_offset
                ) is not None:
                    found = ThrowWitness("ruckig", offset, q_r, qd_r, THROW_SPEED_FRACTION, miss)
                if found is not None and (best is None or found.load < best.load):
                    best = found
                if stop_at_witness and best is not None and best.load <= THROW_SPEED_FRACTION:
                    return Throwability(True, "throwable", THROW_SPEED_FRACTION - best.load, best, solves, bound)
    if best is not None and best.load <= THROW_SPEED_FRACTION:
        return Throwability(True, "throwable", THROW_SPEED_FRACTION - best.load, best, solves, bound)
    margin = -np.inf if best is None else THROW_SPEED_FRACTION - best.load
    return Throwability(False, "no_throw_found", margin, best, solves, bound)
