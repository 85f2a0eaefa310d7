"""A stream's way from one ball to the next, pure: when the controller may
leave a ball, and the motion it follows from there until the next ball's
catch plan takes over.

After the release the arm is still moving: the throw's tail brings it to
rest past the release state. The way on to the next ball starts from the
reference's state there (q, q̇), so it is C¹ with the throw, as the throw
is with the catch (paper eqs. 3–9 run the other way): it follows the
throw's tail to rest, then a rest-to-rest cubic Hermite to the ready
posture, as fast as `speed_fraction` of rated speed and of the rated
acceleration allow. Two ways to use it (`RETURN_MOTIONS`):

- `direct`: the next catch is planned as soon as the next ball is seen,
  from the state this motion has then, moving or not: the arm never stops;
- `ready`: the next catch is planned only once the arm is at rest in the
  ready posture, as every single trial starts.
"""

from __future__ import annotations

import math

import numpy as np

from catchthrow.planning.fsm import FsmState, Mode
from catchthrow.planning.hermite import CubicHermiteTrajectory
from catchthrow.planning.throw_planner import ThrowPlanner
from catchthrow.robot.limits import ACCELERATION_LIMIT_RADPS2, VELOCITY_LIMIT_RADPS

RETURN_MOTIONS = ("direct", "ready")
# How long after t_r the controller stays with a released ball: by then the
# ball, leaving the hand at several m/s, is tens of centimetres away, and no
# motion of the arm's next catch can meet it in the fingers' region.
RELEASE_CLEAR_S = 0.1
# How long the controller waits for a ball it has taken on to be caught: a
# catch comes within about 0.8 s of the launch; a ball not caught this long
# after the controller turned to it has gone by (or was never seen).
CATCH_PATIENCE_S = 1.5
# The motion's knots are on the planner's millisecond.
_KNOT_STEP_S = 1e-3


def done_with_ball(fsm: FsmState, t_s: float, t_on_s: float = float("-inf")) -> bool:
    """Whether the controller may leave this ball for the next: it has
    failed, it was released at least RELEASE_CLEAR_S ago, or it has not been
    caught CATCH_PATIENCE_S after the controller took it on at `t_on_s`."""
    if fsm.mode == Mode.FAILED:
        return True
    if fsm.mode in (Mode.IDLE, Mode.PRE_GRASP):
        return t_s >= t_on_s + CATCH_PATIENCE_S - 1e-9
    return fsm.mode == Mode.POST_RELEASE and t_s >= fsm.throw.t_release_s + RELEASE_CLEAR_S - 1e-9


def rest_to_rest_time_s(q_from_rad, q_to_rad, speed_fraction: float) -> float:
    """The shortest duration of a rest-to-rest cubic Hermite between two
    postures within `speed_fraction` of every joint's rated speed and
    acceleration: its peak speed is 1.5 Δq / T, its peak acceleration
    6 Δq / T² (at the ends); on the millisecond, at least one."""
    d = np.abs(np.asarray(q_to_rad, float) - np.asarray(q_from_rad, float))
    t_speed = 1.5 * d / (speed_fraction * VELOCITY_LIMIT_RADPS)
    t_accel = np.sqrt(6.0 * d / (speed_fraction * ACCELERATION_LIMIT_RADPS2))
    t = float(max(np.max(t_speed), np.max(t_accel), _KNOT_STEP_S))
    return math.ceil(t / _KNOT_STEP_S - 1e-9) * _KNOT_STEP_S


def approach_motion(
    t_s: float, q_rad, qd_radps, current, q_ready_rad, speed_fraction: float
) -> CubicHermiteTrajectory:
    """The motion from the reference's state (q, q̇) at t on: along the
    `current` trajectory to its end at rest (when it ends later than t),
    then to the ready posture at rest. C¹ at t."""
    times, qs, qds = [t_s], [np.asarray(q_rad, float)], [np.asarray(qd_radps, float)]
    if current is not None and current.end_time_s > t_s + _KNOT_STEP_S:
        times.append(float(current.end_time_s))
        qs.append(np.asarray(current.position(current.end_time_s), float))
        qds.append(np.zeros(7))
    elif np.any(np.abs(qds[0]) > 1e-9):
        # Moving at the end of what it followed (it cannot: trajectories end at rest): stop within
        # the rated acceleration first.
        stop_s = float(np.max(np.abs(qds[0]) / (speed_fraction * ACCELERATION_LIMIT_RADPS2)))
        stop_s = math.ceil(max(stop_s, _KNOT_STEP_S) / _KNOT_STEP_S) * _KNOT_STEP_S
        times.append(t_s + stop_s)
        qs.append(qs[0] + qds[0] * stop_s / 2)
        qds.append(np.zeros(7))
    q_ready = np.asarray(q_ready_rad, float)
    times.append(times[-1] + rest_to_rest_time_s(qs[-1], q_ready, speed_fraction))
    qs.append(q_ready)
    qds.append(np.zeros(7))
    return CubicHermiteTrajectory(times, qs, qds)


class ThrowPlannerByBall(ThrowPlanner):
    """The throw planner in force for the controller's current ball, set per
    ball (`use`): a stream that sorts its balls, or aims each throw where
    the landing correction says. Each planner is built for its aim point
    before its ball's catch (a run-time target: planning/retarget.py), and
    comes with its `speed_ratio()` (taken once, when the planner is made)."""

    def __init__(self, first: ThrowPlanner, first_ratio):
        self.use(first, first_ratio)

    def use(self, planner: ThrowPlanner, ratio) -> None:
        self.current, self._ratio = planner, ratio

    def plan(self, t_c_s, q_c, qd_c, qdd_c):
        return self.current.plan(t_c_s, q_c, qd_c, qdd_c)

    def speed_ratio(self):
        if self._ratio is None:
            return None
        return lambda q_c, qd_c: self._ratio(q_c, qd_c)

    def warm_up(self) -> None:
        self.current.warm_up()

    def prepare(self, q_i, qd_i) -> None:
        self.current.prepare(q_i, qd_i)

    def fallback(self, t_s, q, qd, qdd):
        return self.current.fallback(t_s, q, qd, qdd)
