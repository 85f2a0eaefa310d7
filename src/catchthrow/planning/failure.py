"""Why a trial failed: the seven reasons of SPEC §5 (paper Table 5, plus the
two this reproduction adds: `grasp_slip` and `sim_error`).

A `str` Enum, so a reason compares equal to its plain string and
`json.dumps` writes the plain value: records stay what they were.
"""

from __future__ import annotations

import enum


class FailureReason(str, enum.Enum):
    PERCEPTION_LATENCY = "perception_latency"  # the ball was seen too late to reach an intercept
    WORKSPACE_BOUNDARY = "workspace_boundary"  # no reachable intercept, or the ball passed the gripper
    CONFIG_MISMATCH = "config_mismatch"  # the throw cannot cross the gap from q_c to q_r within the limits
    JOINT_VELOCITY_LIMIT = "joint_velocity_limit"  # the catch velocity q̇_c pushes the throw over rated speed
    GRASP_SLIP = "grasp_slip"  # the ride needed more force than the friction grip gives
    LANDING_ERROR = "landing_error"  # landed farther from the target than the tolerance
    SIM_ERROR = "sim_error"  # the simulator raised, the worker died, or no terminal state in time

    def __str__(self) -> str:
        # f-strings and str() give the plain value (as the bare strings did).
        return self.value
