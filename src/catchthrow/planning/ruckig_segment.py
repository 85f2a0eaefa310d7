"""The `ruckig` throw segment: time-optimal and jerk-limited, from Ruckig.

Pure math (the `ruckig` package, no Drake). From the measured catch state
(q_c, q̇_c, q̈_c) to the release state (q_r, q̇_r, 0) as fast as the limits
allow, then from there to rest (Ruckig's velocity interface: every joint to
zero velocity and acceleration, wherever that leaves it). The two Ruckig
trajectories are converted exactly into one piecewise cubic: every joint's
jerk is constant between its own profile's breakpoints, so on the union of
all joints' breakpoints each joint is a cubic in τ. The result is a
`_PiecewisePolynomial`, evaluated and limit-checked like the Hermite orders
(and safe to copy into Drake's abstract state: it is plain numpy).

The limits Ruckig works to are in `robot.limits`: `THROW_SPEED_FRACTION` of
rated joint speed, `THROW_ACCELERATION_LIMIT_RADPS2`, `THROW_JERK_LIMIT_RADPS3`.
Ruckig does not know position limits: the caller checks them (exactly, on the
cubic pieces).
"""

from __future__ import annotations

import numpy as np
from ruckig import ControlInterface, DurationDiscretization, InputParameter, Result, Ruckig, RuckigError, Trajectory

from catchthrow.planning.hermite import _PiecewisePolynomial
from catchthrow.robot.limits import (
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


def _limits(inp: InputParameter) -> None:
    inp.max_velocity = list(THROW_SPEED_FRACTION * VELOCITY_LIMIT_RADPS)
    inp.max_acceleration = list(THROW_ACCELERATION_LIMIT_RADPS2)
    inp.max_jerk = list(THROW_JERK_LIMIT_RADPS3)


def _solve(inp: InputParameter) -> Trajectory:
    # Durations are whole control periods, so t_r falls on a control tick.
    inp.duration_discretization = DurationDiscretization.Discrete
    traj = Trajectory(NUM_JOINTS)
    try:
        result = Ruckig(NUM_JOINTS, CONTROL_PERIOD_S).calculate(inp, traj)
    except RuckigError as e:  # an input outside its limits
        raise RuckigUnsolved(str(e).strip()) from e
    if result not in (Result.Working, Result.Finished):
        raise RuckigUnsolved(f"Ruckig: {result}")
    return traj


def to_release(q_c, qd_c, qdd_c, q_r, qd_r) -> Trajectory:
    """Time-optimal (q_c, q̇_c, q̈_c) → (q_r, q̇_r, 0) within the throw limits."""
    inp = InputParameter(NUM_JOINTS)
    inp.current_position, inp.current_velocity, inp.current_acceleration = list(q_c), list(qd_c), list(qdd_c)
    inp.target_position, inp.target_velocity = list(q_r), list(qd_r)
    inp.target_acceleration = [0.0] * NUM_JOINTS
    _limits(inp)
    return _solve(inp)


def to_rest(q_r, qd_r) -> Trajectory:
    """From (q_r, q̇_r, 0) to zero velocity and acceleration, as fast as allowed."""
    inp = InputParameter(NUM_JOINTS)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position, inp.current_velocity = list(q_r), list(qd_r)
    inp.current_acceleration = [0.0] * NUM_JOINTS
    inp.target_velocity = [0.0] * NUM_JOINTS
    inp.target_acceleration = [0.0] * NUM_JOINTS
    _limits(inp)
    return _solve(inp)


def _breakpoints(traj: Trajectory) -> np.ndarray:
    """Every joint's phase boundaries (Ruckig order: brake, accel, profile)."""
    points = [0.0, traj.duration]
    for profile in traj.profiles[0]:
        start = 0.0
        for pre in (profile.brake, profile.accel):
            if pre.duration > 0:
                points.extend(start + np.cumsum(pre.t))
            start += pre.duration
        points.extend(start + np.cumsum(profile.t))
    t = np.unique(np.clip(points, 0.0, traj.duration))
    keep = np.concatenate([[True], np.diff(t) > _MIN_PIECE_S])
    t = t[keep]
    t[-1] = traj.duration
    return t


def _cubic_pieces(traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(breakpoints (K+1,), coefficients (K, 4, J)) of one Ruckig trajectory."""
    t = _breakpoints(traj)
    states = [traj.at_time(float(ti)) for ti in t]
    p = np.array([s[0] for s in states])
    v = np.array([s[1] for s in states])
    a = np.array([s[2] for s in states])
    dt = np.diff(t)[:, None]
    jerk = (a[1:] - a[:-1]) / dt
    coefficients = np.stack([p[:-1], v[:-1], a[:-1] / 2, jerk / 6], axis=1)
    # The conversion is exact if the breakpoints are right: check it.
    mid = (t[:-1] + t[1:]) / 2
    tau = (mid - t[:-1])[:, None]
    c = coefficients
    approx = c[:, 0] + c[:, 1] * tau + c[:, 2] * tau**2 + c[:, 3] * tau**3
    exact = np.array([traj.at_time(float(m))[0] for m in mid])
    if np.max(np.abs(approx - exact)) > _CONVERSION_TOLERANCE:
        raise RuntimeError("Ruckig profile conversion failed: a joint's jerk is not constant between breakpoints")
    return t, coefficients


def chain(t_start_s: float, trajectories: list[Trajectory]) -> RuckigTrajectory:
    """One piecewise cubic from Ruckig trajectories played back to back."""
    times, coefficients, offset = [np.array([t_start_s])], [], t_start_s
    for traj in trajectories:
        t, c = _cubic_pieces(traj)
        times.append(offset + t[1:])
        coefficients.append(c)
        offset += traj.duration
    return RuckigTrajectory(times_s=np.concatenate(times), coefficients=np.concatenate(coefficients))


def ruckig_throw(t_c_s: float, q_c, qd_c, qdd_c, q_r, qd_r) -> tuple[RuckigTrajectory, float]:
    """(trajectory, t_r): catch state → release state → rest, time-optimal."""
    first = to_release(q_c, qd_c, qdd_c, q_r, qd_r)
    second = to_rest(q_r, qd_r)
    return chain(t_c_s, [first, second]), t_c_s + first.duration

