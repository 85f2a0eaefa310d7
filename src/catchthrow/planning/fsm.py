"""The six-state FSM of paper §4B, plus an explicit terminal failure.

IDLE → PRE_GRASP (ball detected) → GRASP_SUCCESS (‖p_o − p_c‖ < ε_c; q_c, q̇_c
recorded; throw built and checked) → THROW → RELEASE (gripper ramp, ball
released) → POST_RELEASE (free flight until landing). FAILED ends a trial
from any state, always with a reason. Pure data: the planner system holds an
`FsmState` in its abstract state and replaces it on each transition.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, replace

import numpy as np

from catchthrow.planning.catch import CatchPlan
from catchthrow.planning.failure import FailureReason
from catchthrow.planning.release_trim import TrimResult
from catchthrow.planning.throw import ThrowPlan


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
