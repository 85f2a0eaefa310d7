"""The six-state FSM of paper §4B, plus an explicit terminal failure: its
state and its transitions, as pure functions.

IDLE → PRE_GRASP (ball detected) → GRASP_SUCCESS (‖p_o − p_c‖ < ε_c; q_c, q̇_c
recorded; throw built and checked) → THROW → RELEASE (gripper ramp, ball
released) → POST_RELEASE (free flight until landing). FAILED ends a trial
from any state, always with a reason.

`step(fsm, t, observed, settings, throw_planner)` is one transition: it
reads what the robot senses through `Observations` (each reading asked for
only when the transition needs it), hands the measured state at grasp
confirmation to a `ThrowPlanner`, and returns the next `FsmState` (the same
object when nothing changed). `gripper_width_m` and `reference` are what the
FSM commands. No Drake: `systems.planner.MotionPlanner` is the adapter that
evaluates its input ports as the observations and holds the state.

In the `dynamic` fidelity the grasp is made by contact, and confirmed from
what a real hand senses (the finger joints' positions and velocities):
- the fingers wait pre-closed at `gripper.preclose_width_m`, just above the
  ball's diameter;
- they start closing, at `gripper.finger_speed_mps` each, so that they reach
  the ball's surface as the predicted ball passes the finger tips (closing
  timed from the prediction, not from a proximity trigger: from a wide-open
  hand a 6 m/s ball is gone before the fingers arrive). Timed for the grasp
  point instead, the friction of the still-closing fingers stops the ball
  33–38 mm short of p_GB, towards the palm (measured on the gripper alone),
  and the fixed release state, planned for p_GB (eq. 10), then misses by
  ~150 mm;
- GRASP_SUCCESS (t_c, the measured q_c, q̇_c) when the fingers stall on the
  ball: the opening stops shrinking while still wider than
  `closed_width_m` + STALL_MARGIN_M, and the predicted path came within ε_c
  of the hand. Fingers that close fully have closed on nothing: `bounce_out`.
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from catchthrow.planning.catch import CatchPlan, NoCatch
from catchthrow.planning.failure import FailureReason
from catchthrow.planning.prediction import BallPrediction
from catchthrow.planning.release_clearance import RELEASE_LEAD_S, Clearance, fingers_open_after_s, turn_for_clearance
from catchthrow.planning.release_trim import TrimResult, trim_release
from catchthrow.planning.throw import ThrowPlan, ThrowRejected, throw_velocity_limit_radps
from catchthrow.planning.throw_planner import ThrowPlanner
from catchthrow.robot import kinematics, models

# A ball that has not been caught this long after the planned intercept is gone.
MISS_GRACE_S = 0.08
# The throw planner prepares (ThrowPlanner.prepare) for the catch plan in force this long before
# its intercept, or at the first plan when it comes later: longer than the preparation takes in
# real time (docs/throw-coverage.md measures it), so that its work is done by t_c.
PREPARE_LEAD_S = 0.4
# Dynamic fidelity: the fingers have stalled on something when the opening
# shrinks slower than this, while at least this much wider than fully closed.
STALL_SPEED_MPS = 0.02
STALL_MARGIN_M = 0.004
# Dynamic fidelity: how long after the planned intercept the fingers' stall
# confirms the grasp, for the grasp selector to judge the throw from the
# state it will start from (measured: 16-19 ms on seeds 300-304, ground truth).
DYNAMIC_CONFIRMATION_DELAY_S = 0.020
# Dynamic fidelity: the release is trimmed for the hold point the finger pads
# sense this long after t_c (the caught ball has stopped moving in the hand:
# the fingers stalled on it at t_c), and not later than this before t_r.
HOLD_SETTLE_S = 0.030
MIN_TRIM_LEAD_S = 0.050
# ... and looked at again this often, trimmed again when the ball has moved
# this far in the hand (the pads' noise alone: ~1.6 mm between two readings).
RETRIM_PERIOD_S = 0.030
RETRIM_MOVE_M = 0.003


class Mode(enum.Enum):
    IDLE = "IDLE"
    PRE_GRASP = "PRE_GRASP"
    GRASP_SUCCESS = "GRASP_SUCCESS"
    THROW = "THROW"
    RELEASE = "RELEASE"
    POST_RELEASE = "POST_RELEASE"
    FAILED = "FAILED"


# Every reason a trial can fail for (SPEC §5, and the dynamic fidelity's
# physical ones). The FSM itself fails with the planning ones (and
# `bounce_out` when its fingers close on nothing); the trial adds what the
# monitor measured on the plant (`grasp_slip`, `missed_grasp`, `drop`,
# `release_disturbed`, `torque_saturated`), `landing_error` and `sim_error`.
FAILURE_REASONS = tuple(FailureReason)


@dataclass(frozen=True)
class FsmState:
    mode: Mode = Mode.IDLE
    log: tuple[tuple[str, float], ...] = ()  # ((mode name, t_s), ...)
    t_detect_s: float | None = None
    t_c_s: float | None = None
    q_c: np.ndarray | None = None
    qd_c: np.ndarray | None = None
    transition_latency_s: float | None = None
    # With throw.state_delay_s / state_noise: how far the state the throw was
    # planned from (q_c, q̇_c above) is from the plant's true state at t_c (max over the joints).
    t_c_state_error_rad: float | None = None
    t_c_state_error_radps: float | None = None
    throw: ThrowPlan | None = None
    catch_plan: CatchPlan | None = None  # the catch plan in force at t_c
    failure: FailureReason | None = None
    failure_message: str | None = None
    closest_approach_m: float = field(default=float("inf"))
    t_close_s: float | None = None  # dynamic fidelity: when the fingers began closing on the arriving ball
    # dynamic fidelity: the release corrected for the hold point the finger
    # pads sensed (planning.release_trim; None until it was tried).
    release_trim: TrimResult | None = None  # the last trim applied (or why none was)
    release_trims: int = 0  # how many were applied
    t_hold_checked_s: float | None = None  # when the pads were last read for it
    # dynamic fidelity: the throw in force lets the ball leave the hand without meeting it
    # (planning.release_clearance; None until checked), and the wrist turn that made it so (rad).
    release_clearance: Clearance | None = None
    release_turn_rad: float = 0.0
    prepared_for_plan_s: float | None = None  # the catch plan (its t_plan_s) the throw planner prepared for

    def __deepcopy__(self, memo):
        # Immutable by construction (frozen, replaced on change, arrays never
        # written): Drake clones abstract state before every unrestricted
        # update, and a real deep copy of the trajectories here cost ~30 % of
        # a trial's wall time (profiled).
        return self

    def enter(self, mode: Mode, t_s: float, **changes) -> "FsmState":
        return replace(self, mode=mode, log=self.log + ((mode.value, float(t_s)),), **changes)

    def fail(self, t_s: float, reason: FailureReason, message: str) -> "FsmState":
        # FailureReason(...) raises on anything that is not a FailureReason value.
        return self.enter(Mode.FAILED, t_s, failure=FailureReason(reason), failure_message=message)


def close_lead_s(scenario) -> float:
    """How long the fingers take from the pre-closed opening to the ball's
    surface, each at `finger_speed_mps`: closing starts this long before the
    predicted ball passes the finger tips (`closing_time_s`)."""
    g = scenario.gripper
    return (g.preclose_width_m - 2 * scenario.ball.radius_m) / 2 / g.finger_speed_mps


@dataclass(frozen=True)
class FsmSettings:
    """What the transitions read of the scenario, once."""

    epsilon_c_m: float  # eq. (1)
    dynamic: bool  # grasp by contact, confirmed by the fingers (else the paper's eq. 1 alone)
    trims: bool  # dynamic: trim the release for the hold point the pads sense
    base_m: np.ndarray  # the robot base in the world
    landing_z_m: float  # the ball centre's height when it lands on the target plane
    throw_velocity_limit_radps: np.ndarray  # a trimmed throw's check, as the throw's
    close_lead_s: float
    ee_velocity_fraction: float  # the hand's speed at the intercept, as a fraction of the ball's
    open_width_m: float
    closed_width_m: float
    preclose_width_m: float
    finger_speed_mps: float
    release_ramp_s: float  # Δt_g
    q_ready_rad: np.ndarray
    close_trigger: str  # dynamic: "timed" from the prediction, or "proximity" (eq. 1, the paper's)
    ball_radius_m: float

    @classmethod
    def of_scenario(cls, scenario, q_ready_rad) -> FsmSettings:
        g = scenario.gripper
        dynamic = scenario.simulation.fidelity == "dynamic"
        return cls(
            epsilon_c_m=scenario.catch.epsilon_c_m,
            dynamic=dynamic,
            trims=dynamic and scenario.throw.release_trim == "tactile",
            base_m=scenario.base_position_m(),
            landing_z_m=float(scenario.landing_aim_m()[2]),
            throw_velocity_limit_radps=throw_velocity_limit_radps(scenario),
            close_lead_s=close_lead_s(scenario),
            ee_velocity_fraction=scenario.catch.ee_velocity_fraction,
            open_width_m=g.open_width_m,
            closed_width_m=g.closed_width_m,
            preclose_width_m=g.preclose_width_m,
            finger_speed_mps=g.finger_speed_mps,
            release_ramp_s=g.release_ramp_s,
            q_ready_rad=np.asarray(q_ready_rad, float),
            close_trigger=g.close_trigger,
            ball_radius_m=scenario.ball.radius_m,
        )


class Observations(Protocol):
    """What the FSM senses, each asked for only when a transition needs it.
    There is no ball state: the FSM decides from what perception published."""

    def prediction(self) -> BallPrediction | None:
        """The ball's published path (None until perception has one)."""

    def catch_plan(self) -> CatchPlan | NoCatch | None:
        """The grasp selector's plan in force."""

    def arm_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) measured now."""

    def state_at_t_c(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
        """The (q_c, q̇_c) the throw is planned from when the grasp is
        confirmed with (q, q̇) measured now, and (as FsmState fields) how far
        it is from them: (q, q̇, {}) unless the state arrives late or noisy."""

    def finger_state(self) -> tuple[float, float]:
        """The gripper's opening (m) and its rate (m/s), measured."""

    def ball_in_hand(self) -> np.ndarray | None:
        """Where the finger pads sense the held ball, in the gripper frame (None: not sensed)."""


def step(fsm: FsmState, t: float, observed: Observations, settings: FsmSettings, throw_planner: ThrowPlanner) -> FsmState:
    """One transition at time t; `fsm` itself when nothing changes."""
    if fsm.mode == Mode.IDLE:
        if observed.prediction() is not None:
            return fsm.enter(Mode.PRE_GRASP, t, t_detect_s=t)
        return fsm
    if fsm.mode == Mode.PRE_GRASP:
        return _pre_grasp(fsm, t, observed, settings, throw_planner)
    if settings.dynamic and fsm.mode in (Mode.GRASP_SUCCESS, Mode.THROW) and fsm.release_clearance is None:
        fsm = _clear_release(fsm, t, settings, throw_planner)
        if fsm.mode == Mode.FAILED:
            return fsm
    if settings.trims and fsm.mode in (Mode.GRASP_SUCCESS, Mode.THROW):
        fsm = _trim_release(fsm, t, observed, settings)
    if fsm.mode == Mode.GRASP_SUCCESS and t >= fsm.throw.t_start_s - 1e-9:
        return fsm.enter(Mode.THROW, t)
    if fsm.mode == Mode.THROW and t >= fsm.throw.t_release_s - 1e-9:
        return fsm.enter(Mode.RELEASE, t)
    if fsm.mode == Mode.RELEASE and t >= fsm.throw.t_release_s + settings.release_ramp_s - 1e-9:
        return fsm.enter(Mode.POST_RELEASE, t)
    return fsm


def _pre_grasp(fsm: FsmState, t: float, observed: Observations, settings: FsmSettings, throw_planner) -> FsmState:
    plan = observed.catch_plan()
    if isinstance(plan, NoCatch):
        return fsm.fail(t, plan.reason, plan.message)
    if (
        isinstance(plan, CatchPlan) and fsm.prepared_for_plan_s != plan.t_plan_s
        and t >= plan.t_intercept_s - PREPARE_LEAD_S - 1e-9
    ):
        # The state the throw will start from, for each catch plan in force from PREPARE_LEAD_S
        # before its intercept (a re-plan moves the catch): the intercept, or under contact the
        # follow-through when the fingers' stall confirms the grasp.
        if settings.dynamic:
            t_c = plan.t_intercept_s + DYNAMIC_CONFIRMATION_DELAY_S
            throw_planner.prepare(plan.trajectory.position(t_c), plan.trajectory.velocity(t_c))
        else:
            throw_planner.prepare(plan.q_intercept_rad, plan.qd_intercept_radps)
        fsm = replace(fsm, prepared_for_plan_s=plan.t_plan_s)
    q, qd = observed.arm_state()
    p_c = kinematics.point_position(q) + settings.base_m
    # p_o: where perception says the ball is now (its published path at t,
    # eq. 11), never the plant's ball; no estimate, nothing to confirm.
    prediction = observed.prediction()
    distance = float("inf") if prediction is None else float(np.linalg.norm(prediction.position(t) - p_c))
    closest = min(fsm.closest_approach_m, distance)
    if settings.dynamic:
        fsm, confirmed = _dynamic_grasp(fsm, plan, closest, t, observed, settings)
        if fsm.mode == Mode.FAILED:
            return fsm
    else:
        confirmed = distance < settings.epsilon_c_m  # eq. (1)
    if confirmed:
        # q̈_c: the catch reference's acceleration now (what the controller
        # feeds forward; the measured arm state carries no acceleration).
        qdd = plan.trajectory.acceleration(t) if isinstance(plan, CatchPlan) else np.zeros(7)
        q_m, qd_m, errors = observed.state_at_t_c(q, qd)
        start = time.perf_counter()
        throw = throw_planner.plan(t, q_m, qd_m, qdd)
        latency = time.perf_counter() - start
        fsm = fsm.enter(
            Mode.GRASP_SUCCESS, t, t_c_s=t, q_c=q_m, qd_c=qd_m, transition_latency_s=latency,
            catch_plan=plan, closest_approach_m=closest, **errors,
        )
        if isinstance(throw, ThrowRejected):
            return fsm.fail(t, throw.reason, throw.message)
        fsm = replace(fsm, throw=throw)
        if t >= throw.t_start_s - 1e-9:
            fsm = fsm.enter(Mode.THROW, t)
        return fsm
    if isinstance(plan, CatchPlan) and t > plan.t_intercept_s + MISS_GRACE_S:
        return fsm.fail(
            t,
            FailureReason.WORKSPACE_BOUNDARY,
            f"the ball passed the gripper: predicted closest approach {closest * 1000:.0f} mm > ε_c = "
            f"{settings.epsilon_c_m * 1000:.0f} mm "
            f"(intercept planned at t = {plan.t_intercept_s:.3f} s)",
        )
    if closest != fsm.closest_approach_m:
        return replace(fsm, closest_approach_m=closest)
    return fsm


def _dynamic_grasp(
    fsm: FsmState, plan, closest_m: float, t: float, observed: Observations, settings: FsmSettings
) -> tuple[FsmState, bool]:
    """Dynamic fidelity: start closing on time, and confirm from the
    fingers (stalled on the ball) and the prediction (it came to the hand)."""
    if fsm.t_close_s is None:
        if settings.close_trigger == "proximity":
            start = closest_m < settings.epsilon_c_m  # eq. (1), from the pre-closed opening
        else:
            start = isinstance(plan, CatchPlan) and t >= closing_time_s(plan, observed, settings) - 1e-9
        if start:
            fsm = replace(fsm, t_close_s=t)
        return fsm, False
    width_m, width_rate_mps = observed.finger_state()
    if t < fsm.t_close_s + settings.close_lead_s or abs(width_rate_mps) > STALL_SPEED_MPS:
        return fsm, False
    if width_m <= settings.closed_width_m + STALL_MARGIN_M:
        return fsm.fail(
            t, FailureReason.BOUNCE_OUT,
            f"the fingers closed on nothing ({width_m * 1000:.1f} mm open at t = {t:.3f} s)",
        ), False
    return fsm, closest_m < settings.epsilon_c_m


def _trim_release(fsm: FsmState, t: float, observed: Observations, settings: FsmSettings) -> FsmState:
    """Once the held ball has settled, correct the release for where the
    finger pads sense it (planning.release_trim); look again every
    RETRIM_PERIOD_S until MIN_TRIM_LEAD_S before t_r, and trim again if
    the ball has moved in the hand by more than RETRIM_MOVE_M."""
    throw = fsm.throw
    checked = fsm.t_hold_checked_s
    due_s = max(fsm.t_c_s + HOLD_SETTLE_S, throw.t_start_s) if checked is None else checked + RETRIM_PERIOD_S
    if t > throw.t_release_s - MIN_TRIM_LEAD_S:
        if fsm.release_trim is None:
            return replace(fsm, release_trim=TrimResult(None, np.zeros(7), "no tactile reading before t_r"))
        return fsm
    if t < due_s - 1e-9:
        return fsm
    p_G_ball = observed.ball_in_hand()
    if p_G_ball is None:
        return fsm
    last = fsm.release_trim
    fsm = replace(fsm, t_hold_checked_s=t)
    if last is not None and last.throw is not None and np.linalg.norm(p_G_ball - last.p_G_ball_m) < RETRIM_MOVE_M:
        return fsm
    result = trim_release(
        throw, t, p_G_ball, settings.base_m, settings.landing_z_m, settings.throw_velocity_limit_radps
    )
    if result.throw is not None:  # the trimmed throw must still let the ball leave the hand
        cleared, clearance, turn_rad = _cleared(result.throw, t, settings)
        if cleared is None:
            result = TrimResult(None, result.delta_qd_radps, "the trimmed throw would meet its own ball", p_G_ball)
        else:
            result = replace(result, throw=cleared)
            fsm = replace(fsm, release_clearance=clearance, release_turn_rad=fsm.release_turn_rad + turn_rad)
    if result.throw is None:  # refused: a trim already applied stays
        return fsm if last is not None and last.throw is not None else replace(fsm, release_trim=result)
    return replace(fsm, throw=result.throw, release_trim=result, release_trims=fsm.release_trims + 1)


def _cleared(throw: ThrowPlan, t: float, settings: FsmSettings):
    """`turn_for_clearance` of the throw from t, with the fingers fully open
    Δt_g after they start opening (RELEASE_LEAD_S before t_r)."""
    return turn_for_clearance(
        throw, t, settings.base_m, settings.ball_radius_m, settings.open_width_m,
        fingers_open_after_s(settings.release_ramp_s), settings.throw_velocity_limit_radps,
    )


def _clear_release(fsm: FsmState, t: float, settings: FsmSettings, throw_planner: ThrowPlanner) -> FsmState:
    """Dynamic fidelity, once after t_c: will the ball leave the hand without
    meeting it? If not, turn the wrist so that it does (planning.release_clearance);
    if no turn does, the throw planner's fallback from the reference's state
    now (C¹: the same position and velocity), cleared the same way; if there
    is none, refuse the throw before release (`release_blocked`)."""
    cleared, clearance, turn_rad = _cleared(fsm.throw, t, settings)
    if cleared is None:
        q, qd = fsm.throw.trajectory.state(t)
        other = throw_planner.fallback(t, q, qd, fsm.throw.trajectory.acceleration(t))
        if isinstance(other, ThrowPlan):
            cleared, again, turn_rad = _cleared(other, t, settings)
            if cleared is not None:
                return replace(fsm, throw=cleared, release_clearance=again, release_turn_rad=turn_rad)
    if cleared is None:
        return replace(fsm, release_clearance=clearance).fail(
            t, FailureReason.RELEASE_BLOCKED,
            f"the hand would meet its own ball {((clearance.t_s or t) - fsm.throw.t_release_s) * 1000:.0f} ms after "
            f"release ({clearance.gap_m * 1000:+.1f} mm at the {clearance.shape}), and no turn of the wrist clears it",
        )
    return replace(fsm, throw=cleared, release_clearance=clearance, release_turn_rad=turn_rad)


def closing_time_s(plan: CatchPlan, observed: Observations, settings: FsmSettings) -> float:
    """When the fingers start closing: `close_lead_s` (pre-closed opening to
    the ball's surface) before the predicted ball centre passes the finger
    tips, which is (tip − p_GB) / v_rel before the intercept, v_rel the
    ball's speed relative to the hand there ((1 − ee_velocity_fraction)
    of the predicted ball speed: the hand moves with the ball)."""
    prediction = observed.prediction()
    lead_s = settings.close_lead_s
    if prediction is not None:
        v_rel = (1.0 - settings.ee_velocity_fraction) * float(np.linalg.norm(prediction.velocity(plan.t_intercept_s)))
        if v_rel > 1e-3:
            lead_s += (models.WSG_FINGER_TIP_Y_M - kinematics.P_GB_M[1]) / v_rel
    return plan.t_intercept_s - lead_s


# --- what the FSM commands ---------------------------------------------------


def gripper_width_m(fsm: FsmState, t: float, settings: FsmSettings) -> float:
    """Open (kinematic) or pre-closed then closing at the finger speed from
    t_close (dynamic), closed from t_c, first-order-hold ramp open over Δt_g
    from t_r."""
    if settings.dynamic and fsm.throw is None and fsm.mode != Mode.FAILED:
        if fsm.t_close_s is None:
            return settings.preclose_width_m
        return max(settings.closed_width_m, settings.preclose_width_m - 2 * settings.finger_speed_mps * (t - fsm.t_close_s))
    if fsm.t_c_s is None or (fsm.mode == Mode.FAILED and fsm.throw is None):
        return settings.open_width_m
    if fsm.throw is None:
        return settings.closed_width_m
    # Dynamic: the opening leads t_r by the time the fingers need to let go
    # of the squeezed ball, so that it leaves the hand at t_r (held longer,
    # it follows the hand's deceleration after the release knot).
    t_open_s = fsm.throw.t_release_s - (RELEASE_LEAD_S if settings.dynamic else 0.0)
    if t < t_open_s:
        return settings.closed_width_m
    s = min(1.0, (t - t_open_s) / settings.release_ramp_s)
    return settings.closed_width_m + s * (settings.open_width_m - settings.closed_width_m)


def reference_trajectory(fsm: FsmState, catch_plan_now):
    """The trajectory the arm follows now (the throw, else the catch motion
    in force at t_c, else the selector's current plan, `catch_plan_now()`),
    or None before there is a catch plan (hold the ready posture)."""
    if fsm.throw is not None:
        return fsm.throw.trajectory
    plan = fsm.catch_plan if fsm.catch_plan is not None else catch_plan_now()
    return plan.trajectory if isinstance(plan, CatchPlan) else None


def reference(trajectory, t: float, q_ready_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, q̇, q̈) of the reference at t, from one trajectory lookup: the
    ready posture before a plan, at rest at the trajectory's end after it."""
    if trajectory is None:
        return q_ready_rad, np.zeros(7), np.zeros(7)
    if t >= trajectory.end_time_s:
        return trajectory.position(trajectory.end_time_s), np.zeros(7), np.zeros(7)
    q, qd = trajectory.state(t)
    return q, qd, trajectory.acceleration(t)
