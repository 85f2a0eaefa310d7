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


class Mode(enum.Enum):
    IDLE = "IDLE"
    PRE_GRASP = "PRE_GRASP"
    GRASP_SUCCESS = "GRASP_SUCCESS"
    THROW = "THROW"
    RELEASE = "RELEASE"
    POST_RELEASE = "POST_RELEASE"
    FAILED = "FAILED"


FAILURE_REASONS = (
    "perception_latency",
    "workspace_boundary",
    "config_mismatch",
    "joint_velocity_limit",
    "grasp_slip",
    "landing_error",
    "sim_error",
)


@dataclass(frozen=True)
class FsmState:
    mode: Mode = Mode.IDLE
    log: tuple = ()  # ((mode name, t_s), ...)
    t_detect_s: float | None = None
    t_c_s: float | None = None
    q_c: np.ndarray | None = None
    qd_c: np.ndarray | None = None
    transition_latency_s: float | None = None
    throw: object | None = None  # ThrowPlan
    catch_plan: object | None = None  # the CatchPlan in force at t_c
    failure: str | None = None
    failure_message: str | None = None
    closest_approach_m: float = field(default=float("inf"))

    def __deepcopy__(self, memo):
        # Immutable by construction (frozen, replaced on change, arrays never
        # written): Drake clones abstract state before every unrestricted
        # update, and a real deep copy of the trajectories here cost ~30 % of
        # a trial's wall time (profiled).
        return self

    def enter(self, mode: Mode, t_s: float, **changes) -> "FsmState":
        return replace(self, mode=mode, log=self.log + ((mode.value, float(t_s)),), **changes)

    def fail(self, t_s: float, reason: str, message: str) -> "FsmState":
        assert reason in FAILURE_REASONS, reason
        return self.enter(Mode.FAILED, t_s, failure=reason, failure_message=message)
