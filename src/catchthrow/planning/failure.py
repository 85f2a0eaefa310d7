"""Why a trial failed: the seven reasons of SPEC §5 (paper Table 5, plus the
two this reproduction adds: `grasp_slip` and `sim_error`), and
`missed_grasp`: the planner confirmed the grasp (eq. 1) from what perception
published, but the true ball was not within ε_c of the hand, so nothing was
caught (the decision never reads the truth; the simulator does).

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
    GRASP_SLIP = "grasp_slip"  # kinematic: the ride needed more than the friction grip; dynamic: the ball moved in the hand
    BOUNCE_OUT = "bounce_out"  # dynamic: the ball touched the hand but left before the grasp held
    DROP = "drop"  # dynamic: the held ball fell out of the hand before release
    RELEASE_DISTURBED = "release_disturbed"  # dynamic: the hand touched the ball after release and it missed
    # dynamic: the planned throw would meet its own ball after release and no turn of the wrist clears it
    # (refused before release, the ball still in the hand)
    RELEASE_BLOCKED = "release_blocked"
    TORQUE_SATURATED = "torque_saturated"  # dynamic: the arm saturated its torque during the throw and missed
    # dynamic: a simulated joint went faster than its rated speed (the iiwa's safety controller stops the arm
    # there), e.g. tracking a throw planned from a late t_c state (throw.state_delay_s)
    JOINT_SPEED_EXCEEDED = "joint_speed_exceeded"
    MISSED_GRASP = "missed_grasp"  # confirmed from the estimate, but the true ball was ≥ ε_c from the hand
    LANDING_ERROR = "landing_error"  # landed farther from the target than the tolerance
    SIM_ERROR = "sim_error"  # the simulator raised, the worker died, or no terminal state in time
    # dynamic, a stream: another ball hit this one (in the air or in the hand) and it then failed
    BALL_COLLISION = "ball_collision"
    # hardware-in-the-loop: the controller's commands stopped mid-trial and the driver held position
    CONTROLLER_LOST = "controller_lost"

    def __str__(self) -> str:
        # f-strings and str() give the plain value (as the bare strings did).
        return self.value
