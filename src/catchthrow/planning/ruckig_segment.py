"""The `ruckig` throw segment: time-optimal and jerk-limited, from Ruckig.

Pure math (the `ruckig` package, no Drake). From the measured catch state
(q_c, q̇_c, q̈_c) to the release state (q_r, q̇_r, 0) as fast as the limits
allow, then from there to rest (Ruckig's velocity interface: every joint to
zero velocity and acceleration, wherever that leaves it).

A throw is a `RuckigPlayback`: the two Ruckig trajectories back to back,
evaluated at a time by Ruckig itself (what the simulator asks every step),
and checked against the limits from Ruckig's own profiles at the transition
(`within_limits`: each joint's position and velocity extremes from its
phases, no conversion). Everything else (arrays
of times, reports of a violation, a release trim) uses its exact piecewise
cubic (`pieces`), converted on first use: every joint's jerk is constant
between its own profile's breakpoints, so on the union of all joints'
breakpoints each joint is a cubic in τ (a `_PiecewisePolynomial`, like the
Hermite orders). The catch motion's Ruckig alternative is converted at once
(`chain`).

The limits Ruckig works to are in `robot.limits`: `THROW_SPEED_FRACTION` of
rated joint speed, `THROW_ACCELERATION_LIMIT_RADPS2`, `THROW_JERK_LIMIT_RADPS3`.
Ruckig does not know position limits: the caller checks them.
"""

from __future__ import annotations

import bisect
import functools
import itertools
import math

import numpy as np
from ruckig import ControlInterface, DurationDiscretization, InputParameter, Result, Ruckig, RuckigError, Trajectory

from catchthrow.planning.hermite import _PiecewisePolynomial
from catchthrow.robot.limits import (
    POSITION_LIMIT_RAD,
    THROW_ACCELERATION_LIMIT_RADPS2,
    THROW_JERK_LIMIT_RADPS3,
    THROW_SPEED_FRACTION,
    VELOCITY_LIMIT_RADPS,
)

NUM_JOINTS = 7
# Breakpoints closer than this are merged (Ruckig's phases can be ~1e-14 s).
_MIN_PIECE_S = 1e-9
# The conversion is checked at every piece's midpoint against Ruckig itself.
_CONVERSION_TOLERANCE = 1e-7


class RuckigUnsolved(RuntimeError):
    """Ruckig found no trajectory for these boundary states (with its result code)."""


class RuckigTrajectory(_PiecewisePolynomial):
    """A piecewise cubic built from one or more Ruckig trajectories in sequence."""

    # Its pieces are short (tens of ms): a few samples each find the peaks.
    _SAMPLES_PER_SEGMENT = 12


# The planner's control period: the release instant stays on its grid.
CONTROL_PERIOD_S = 0.001


def _limits(inp: InputParameter, speed_fraction: float = THROW_SPEED_FRACTION) -> None:
    """`speed_fraction` of rated speed, the throw's acceleration and jerk bounds."""
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = _limit_lists(speed_fraction)


@functools.lru_cache(maxsize=8)
def _limit_lists(speed_fraction: float) -> tuple[list[float], list[float], list[float]]:
    """The limits as the plain lists Ruckig's InputParameter takes (built
    once per speed fraction: the throw's hot path sets them every call)."""
    return (
        list(speed_fraction * VELOCITY_LIMIT_RADPS),
        list(THROW_ACCELERATION_LIMIT_RADPS2),
        list(THROW_JERK_LIMIT_RADPS3),
    )


# Ruckig's offline `calculate` keeps no state between calls: one instance
# serves every solve in this process (its construction allocates, on the
# throw's hot path). Not for use from several threads at once.
_DISCRETE_RUCKIG = Ruckig(NUM_JOINTS, CONTROL_PERIOD_S)
_RUCKIG = Ruckig(NUM_JOINTS)


def _solve(inp: InputParameter) -> Trajectory:
    # Durations are whole control periods, so t_r falls on a control tick.
    inp.duration_discretization = DurationDiscretization.Discrete
    traj = Trajectory(NUM_JOINTS)
    try:
        result = _DISCRETE_RUCKIG.calculate(inp, traj)
    except RuckigError as e:  # an input outside its limits
        raise RuckigUnsolved(str(e).strip()) from e
    if result not in (Result.Working, Result.Finished):
        raise RuckigUnsolved(f"Ruckig: {result}")
    return traj


def within_position_limits(traj: Trajectory, tolerance_rad: float = 0.0) -> bool:
    """Whether every joint's position extremes stay inside the rated limits
    (Ruckig does not know them)."""
    return all(
        -limit - tolerance_rad <= extrema.min and extrema.max <= limit + tolerance_rad
        for extrema, limit in zip(traj.position_extrema, _POSITION_LIMITS, strict=True)
    )


_POSITION_LIMITS = tuple(POSITION_LIMIT_RAD.tolist())


def _floats(x) -> list[float]:
    """A joint vector as plain floats (the same values as list(x), cheaper to hand to Ruckig)."""
    return np.asarray(x, float).tolist()


def to_release(q_c, qd_c, qdd_c, q_r, qd_r) -> Trajectory:
    """Time-optimal (q_c, q̇_c, q̈_c) → (q_r, q̇_r, 0) within the throw limits."""
    inp = InputParameter(NUM_JOINTS)
    inp.current_position, inp.current_velocity, inp.current_acceleration = _floats(q_c), _floats(qd_c), _floats(qdd_c)
    inp.target_position, inp.target_velocity = _floats(q_r), _floats(qd_r)
    inp.target_acceleration = [0.0] * NUM_JOINTS
    _limits(inp)
    return _solve(inp)


def to_rest(q_r, qd_r) -> Trajectory:
    """From (q_r, q̇_r, 0) to zero velocity and acceleration, as fast as allowed."""
    inp = _stop_input(q_r, qd_r)
    _limits(inp)
    return _solve(inp)


def _stop_input(q, qd) -> InputParameter:
    """Ruckig's velocity interface from (q, q̇, 0) to zero velocity and acceleration (limits unset)."""
    inp = InputParameter(NUM_JOINTS)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position, inp.current_velocity = list(q), list(qd)
    inp.current_acceleration = [0.0] * NUM_JOINTS
    inp.target_velocity = [0.0] * NUM_JOINTS
    inp.target_acceleration = [0.0] * NUM_JOINTS
    return inp


def _to_intercept_input(q_now, qd_now, q_i, qd_i, speed_fraction: float) -> InputParameter:
    inp = InputParameter(NUM_JOINTS)
    inp.current_position, inp.current_velocity = list(q_now), list(qd_now)
    inp.current_acceleration = [0.0] * NUM_JOINTS
    inp.target_position, inp.target_velocity = list(q_i), list(qd_i)
    inp.target_acceleration = [0.0] * NUM_JOINTS
    _limits(inp, speed_fraction)
    return inp


def _solve_within_limits(inp: InputParameter, tolerance_rad: float = 0.0) -> Trajectory | None:
    """Ruckig's trajectory (continuous durations), or None when it has none
    or its position extremes leave the rated limits (by more than tolerance_rad)."""
    traj = Trajectory(NUM_JOINTS)
    try:
        result = _RUCKIG.calculate(inp, traj)
    except RuckigError:
        return None
    if result not in (Result.Working, Result.Finished):
        return None
    return traj if within_position_limits(traj, tolerance_rad) else None


def to_intercept(q_now, qd_now, q_i, qd_i, duration_s: float, speed_fraction: float) -> Trajectory | None:
    """The catch motion's time-optimal alternative: jerk-limited from
    (q_now, q̇_now, 0) to (q_i, q̇_i, 0) in exactly `duration_s`, within
    `speed_fraction` of rated speed and the throw's acceleration and jerk
    bounds; None when it needs longer, Ruckig has none, or it leaves the
    rated position limits."""
    inp = _to_intercept_input(q_now, qd_now, q_i, qd_i, speed_fraction)
    inp.minimum_duration = float(duration_s)
    traj = _solve_within_limits(inp)
    if traj is None or abs(traj.duration - duration_s) > _INTERCEPT_TIME_TOLERANCE_S:
        return None
    return traj


def intercept_reach_s(q_now, qd_now, q_i, qd_i, speed_fraction: float, tolerance_rad: float = 0.0) -> float | None:
    """The shortest duration of `to_intercept` (None: none within the limits)."""
    traj = _solve_within_limits(_to_intercept_input(q_now, qd_now, q_i, qd_i, speed_fraction), tolerance_rad)
    return None if traj is None else float(traj.duration)


def stop_from(q, qd) -> Trajectory | None:
    """The fastest jerk-limited stop from (q, q̇, 0) (Ruckig's velocity
    interface, the throw's acceleration and jerk bounds, rated speed), or
    None when it leaves the rated position limits: a state the arm cannot
    brake from without passing a limit is not one it may be in."""
    inp = _stop_input(q, qd)
    _limits(inp, 1.0)
    return _solve_within_limits(inp)


# `to_intercept` arrives this close to the asked time (or it is refused).
_INTERCEPT_TIME_TOLERANCE_S = 1e-6


def _breakpoints(traj: Trajectory) -> np.ndarray:
    """Every joint's phase boundaries (Ruckig order: brake, accel, profile)."""
    points = [0.0, traj.duration]
    for profile in traj.profiles[0]:
        start = 0.0
        for pre in (profile.brake, profile.accel):
            if pre.duration > 0:
                _extend_cumulative(points, start, pre.t)
            start += pre.duration
        _extend_cumulative(points, start, profile.t)
    # Sorted, then each point more than _MIN_PIECE_S after the one before it
    # (an exact repeat is 0 after it: no separate np.unique needed).
    t = np.array(points)
    np.clip(t, 0.0, traj.duration, out=t)
    t.sort()
    keep = np.empty(len(t), dtype=bool)
    keep[0] = True
    np.greater(t[1:] - t[:-1], _MIN_PIECE_S, out=keep[1:])
    t = t[keep]
    t[-1] = traj.duration
    return t


def _extend_cumulative(points: list[float], start: float, durations) -> None:
    """points += start + cumsum(durations) (plain floats: phases are few)."""
    total = 0.0
    for duration in durations:
        total += duration
        points.append(start + total)


def _states(traj: Trajectory, times) -> np.ndarray:
    """(n, 3, J): position, velocity and acceleration at each time."""
    at_time, flat = traj.at_time, itertools.chain.from_iterable
    values = np.fromiter(flat(flat(at_time(t) for t in times.tolist())), float, count=len(times) * 3 * NUM_JOINTS)
    return values.reshape(len(times), 3, NUM_JOINTS)


def _cubic_pieces(traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(breakpoints (K+1,), coefficients (K, 4, J)) of one Ruckig trajectory."""
    t = _breakpoints(traj)
    states = _states(traj, t)
    p, v, a = states[:, 0], states[:, 1], states[:, 2]
    tau = (t[1:] - t[:-1])[:, None]
    c = np.empty((len(tau), 4, NUM_JOINTS))
    c0, c1, c2, c3 = c[:, 0], c[:, 1], c[:, 2], c[:, 3]
    c0[:], c1[:] = p[:-1], v[:-1]
    np.divide(a[:-1], 2, out=c2)
    np.subtract(a[1:], a[:-1], out=c3)
    c3 /= tau
    c3 /= 6  # the piece's constant jerk / 6
    # The conversion is exact if the breakpoints are right: each piece must
    # end where Ruckig says the trajectory is at its next breakpoint (a jerk
    # change inside a piece would leave its end position and velocity off).
    end_p = tau * c3  # c0 + τ (c1 + τ (c2 + τ c3)), in place
    end_p += c2
    end_p *= tau
    end_p += c1
    end_p *= tau
    end_p += c0
    end_p -= p[1:]
    end_v = 3 * tau * c3  # c1 + τ (2 c2 + 3 τ c3)
    end_v += 2 * c2
    end_v *= tau
    end_v += c1
    end_v -= v[1:]
    np.abs(end_p, out=end_p)
    np.abs(end_v, out=end_v)
    if max(end_p.max(), end_v.max()) > _CONVERSION_TOLERANCE:
        raise RuntimeError("Ruckig profile conversion failed: a joint's jerk is not constant between breakpoints")
    return t, c


def chain(t_start_s: float, trajectories: list[Trajectory]) -> RuckigTrajectory:
    """One piecewise cubic from Ruckig trajectories played back to back."""
    return _chain_pieces(t_start_s, [(traj.duration, *_cubic_pieces(traj)) for traj in trajectories])


def _chain_pieces(t_start_s: float, pieces) -> RuckigTrajectory:
    """One piecewise cubic from (duration, breakpoints, coefficients) in sequence."""
    times, coefficients, offset = [np.array([t_start_s])], [], t_start_s
    for duration, t, c in pieces:
        times.append(offset + t[1:])
        coefficients.append(c)
        offset += duration
    return RuckigTrajectory(times_s=np.concatenate(times), coefficients=np.concatenate(coefficients))


@functools.lru_cache(maxsize=512)
def _rest(q_r: tuple[float, ...], qd_r: tuple[float, ...]) -> tuple[Trajectory, bool]:
    """(`to_rest`, whether it stays within the rated limits), once per release
    state (the fixed release's and the library's recur every catch)."""
    traj = to_rest(q_r, qd_r)
    return traj, within_rated(traj)


def ruckig_throw(
    t_c_s: float, q_c, qd_c, qdd_c, q_r, qd_r, first: Trajectory | None = None, first_within_rated: bool | None = None
):
    """(RuckigPlayback, t_r): catch state → release state → rest, time-optimal
    (`first`: `to_release` of these states, when the caller has solved it;
    `first_within_rated`: what `within_rated` said of it, when the caller
    has checked it)."""
    if first is None:
        first = to_release(q_c, qd_c, qdd_c, q_r, qd_r)
    rest, rest_within = _rest(tuple(np.asarray(q_r, float).tolist()), tuple(np.asarray(qd_r, float).tolist()))
    return RuckigPlayback(t_c_s, (first, rest), (first_within_rated, rest_within)), t_c_s + first.duration


_RATED_POSITION = tuple(POSITION_LIMIT_RAD.tolist())
_RATED_VELOCITY = tuple(VELOCITY_LIMIT_RADPS.tolist())


def _phases_within_speed(durations, jerks, accelerations, velocities, limit: float) -> bool:
    """Whether |v| ≤ limit over one joint's phases of constant jerk (each
    starts at velocities[i], accelerations[i]): at every phase start and
    end, and where a phase's acceleration crosses zero (v − a²/2j)."""
    for T, j, a, v in zip(durations, jerks, accelerations, velocities):  # noqa: B905 (Ruckig's arrays: states one longer)
        if not -limit <= v <= limit:
            return False
        if T > 0.0 and j != 0.0 and 0.0 < -a / j < T:
            peak = v - a * a / (2.0 * j)
            if not -limit <= peak <= limit:
                return False
    return True


def _phases_within_position(durations, jerks, accelerations, velocities, positions, limit: float) -> bool:
    """Whether |q| ≤ limit over one joint's phases of constant jerk: at each
    phase start and where its velocity v + a τ + j τ²/2 vanishes inside it
    (the phase's end is the next one's start)."""
    for T, j, a, v, p in zip(durations, jerks, accelerations, velocities, positions):  # noqa: B905
        if not -limit <= p <= limit:
            return False
        if T <= 0.0:
            continue
        if j == 0.0:
            roots = (-v / a,) if a != 0.0 else ()
        else:
            disc = a * a - 2.0 * j * v
            if disc < 0.0:
                continue
            root = math.sqrt(disc)
            roots = ((-a + root) / j, (-a - root) / j)
        for tau in roots:
            if 0.0 < tau < T:
                q = p + tau * (v + tau * (a / 2.0 + tau * j / 6.0))
                if not -limit <= q <= limit:
                    return False
    return True


def _trajectory_within(traj: Trajectory, position_limit, velocity_limit, tolerance: float) -> bool:
    """Whether one Ruckig trajectory stays within position and velocity
    limits, from each joint's phases of constant jerk (brake and acceleration
    pre-phases included): positions at the phase boundaries and velocity
    zeros, velocities at the boundaries and acceleration zeros; the same
    extremes the exact cubic check finds. (Not Ruckig's `position_extrema`:
    measured on 3000 perturbed throws, it missed a joint's minimum by up to
    8 mrad in 5 of them, with and without brake phases.)"""
    for profile, position, speed in zip(traj.profiles[0], position_limit, velocity_limit, strict=True):
        position, speed = position + tolerance, speed + tolerance
        for phases in (profile.brake, profile.accel):
            if phases.duration > 0.0 and not (
                _phases_within_speed(phases.t, phases.j, phases.a, phases.v, speed)
                and _phases_within_position(phases.t, phases.j, phases.a, phases.v, phases.p, position)
            ):
                return False
        t, j, a, v, p = profile.t, profile.j, profile.a, profile.v, profile.p
        if not (
            _phases_within_speed(t, j, a, v, speed)
            and _phases_within_position(t, j, a, v, p, position)
            and -speed <= v[-1] <= speed
            and -position <= p[-1] <= position
        ):
            return False
    return True


def within_rated(traj: Trajectory) -> bool:
    """Whether one Ruckig trajectory stays within the rated positions and
    joint speeds (from its phases, as the transition's check)."""
    return _trajectory_within(traj, _RATED_POSITION, _RATED_VELOCITY, 1e-9)


class RuckigPlayback:
    """Ruckig trajectories played back to back from `t_start_s` (a throw:
    to the release, then to rest).

    Immutable. At one time it is evaluated by Ruckig (`at_time`); its exact
    piecewise cubic `pieces` serves arrays of times and everything else a
    `_PiecewisePolynomial` offers (converted on first use, then kept).
    """

    def __init__(self, t_start_s: float, parts: tuple[Trajectory, ...], parts_within: tuple[bool | None, ...]):
        self._parts = parts
        self._parts_within = parts_within  # per part: known within the rated limits (None: not checked yet)
        starts, t = [], float(t_start_s)
        for part in parts:
            starts.append(t)
            t += part.duration
        self._starts = starts
        self.start_time_s = float(t_start_s)
        self.end_time_s = t
        self.num_joints = NUM_JOINTS
        self._pieces: RuckigTrajectory | None = None

    def __deepcopy__(self, memo):
        return self  # immutable; Ruckig's trajectories cannot be copied anyway

    @property
    def pieces(self) -> "RuckigTrajectory":
        """The same trajectory as one exact piecewise cubic."""
        if self._pieces is None:
            self._pieces = _chain_pieces(self.start_time_s, [(p.duration, *_cubic_pieces(p)) for p in self._parts])
        return self._pieces

    @property
    def times_s(self) -> np.ndarray:
        return self.pieces.times_s

    @property
    def coefficients(self) -> np.ndarray:
        return self.pieces.coefficients

    def _at_time(self, t_s: float):
        """Ruckig's (position, velocity, acceleration) lists at one time, clamped to the trajectory."""
        t = min(max(float(t_s), self.start_time_s), self.end_time_s)
        k = max(bisect.bisect_right(self._starts, t) - 1, 0)
        part = self._parts[k]
        return part.at_time(min(max(t - self._starts[k], 0.0), part.duration))

    def _at(self, t_s: float, derivative: int) -> np.ndarray:
        return np.array(self._at_time(t_s)[derivative])

    def state(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(q(t), q̇(t)) at one time, from one Ruckig evaluation."""
        p, v, _ = self._at_time(t_s)
        return np.array(p), np.array(v)

    def position(self, t_s):
        return self._at(t_s, 0) if np.ndim(t_s) == 0 else self.pieces.position(t_s)

    def velocity(self, t_s):
        return self._at(t_s, 1) if np.ndim(t_s) == 0 else self.pieces.velocity(t_s)

    def acceleration(self, t_s):
        return self._at(t_s, 2) if np.ndim(t_s) == 0 else self.pieces.acceleration(t_s)

    def within_limits(self, position_limit_rad, velocity_limit_radps, tolerance: float = 1e-9) -> bool:
        """Whether every part stays within these limits (from Ruckig's profiles;
        a part already checked against the rated limits is not checked again)."""
        position_limit = tuple(np.asarray(position_limit_rad, float).tolist())
        velocity_limit = tuple(np.asarray(velocity_limit_radps, float).tolist())
        rated = (position_limit, velocity_limit, tolerance) == (_RATED_POSITION, _RATED_VELOCITY, 1e-9)
        for part, known in zip(self._parts, self._parts_within, strict=True):
            within = known if rated and known is not None else None
            if within is None:
                within = _trajectory_within(part, position_limit, velocity_limit, tolerance)
            if not within:
                return False
        return True

    def exact_limit_violations(self, position_limit_rad, velocity_limit_radps, tolerance: float = 1e-9):
        """As `_PiecewisePolynomial.exact_limit_violations`: none when the
        profiles are within the limits, else the cubic pieces' report."""
        if self.within_limits(position_limit_rad, velocity_limit_radps, tolerance):
            return []
        return self.pieces.exact_limit_violations(position_limit_rad, velocity_limit_radps, tolerance)

    def __getattr__(self, name):
        # Everything else a piecewise polynomial offers, from the pieces.
        if name.startswith("__") or name in ("_parts", "_pieces", "_starts", "_parts_within"):
            raise AttributeError(name)
        return getattr(self.pieces, name)
