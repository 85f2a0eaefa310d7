"""WSG 50 finger controller: PD on both finger joints towards a commanded
opening. Each finger's closing force (squeezing the ball) is limited to the
scenario's `gripper.grip_force_n`, its opening force to the WSG 50's 80 N
(the rated grip force, Schunk WSG 50 data sheet): the gripper's grip-force
setting limits how hard it holds, not how fast it lets go.

Drake's C++ systems, in a diagram of their own (it is evaluated at every
integrator stage): the opening halved into each finger's desired position
(`MatrixGain`), a `PidController` with no integral gain, and a
`Saturation` at the two limits. Per finger that is
min(max(kp (w/2 − q) − kd q̇, −F_grip), 80 N).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.controllers import PidController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Saturation

# The WSG 50's rated grip force: the default limit, and the most any
# scenario may ask for (config validation caps gripper.grip_force_n there).
FINGER_FORCE_LIMIT_N = 80.0


class GripperController(Diagram):
    """Inputs `desired_width` (1, m) and `wsg_state` (4); output `wsg_force` (2, N).

    Args:
        kp_npm, kd_nspm: PD gains per finger.
        force_limit_n: each finger's closing force saturates at
            force_limit_n (the scenario's `gripper.grip_force_n`), its
            opening force at FINGER_FORCE_LIMIT_N.
    """

    def __init__(self, *, kp_npm: float = 2000.0, kd_nspm: float = 20.0, force_limit_n: float = FINGER_FORCE_LIMIT_N):
        super().__init__()
        if not force_limit_n > 0:
            raise ValueError(f"force_limit_n must be > 0, got {force_limit_n}")
        self._force_limit_n = float(force_limit_n)
        builder = DiagramBuilder()
        # [w] -> [w/2, w/2, 0, 0]: both fingers' desired position, at rest.
        halves = builder.AddNamedSystem("finger_targets", MatrixGain(np.array([[0.5], [0.5], [0.0], [0.0]])))
        pd = builder.AddNamedSystem(
            "finger_pd", PidController(kp=np.full(2, float(kp_npm)), ki=np.zeros(2), kd=np.full(2, float(kd_nspm)))
        )
        # A finger joint is half the opening: a negative force closes it.
        limit = builder.AddNamedSystem(
            "finger_force_limit", Saturation(np.full(2, -self._force_limit_n), np.full(2, FINGER_FORCE_LIMIT_N))
        )
        builder.Connect(halves.get_output_port(), pd.get_input_port_desired_state())
        builder.Connect(pd.get_output_port_control(), limit.get_input_port())
        builder.ExportInput(halves.get_input_port(), "desired_width")
        builder.ExportInput(pd.get_input_port_estimated_state(), "wsg_state")
        builder.ExportOutput(limit.get_output_port(), "wsg_force")
        builder.BuildInto(self)

    @property
    def force_limit_n(self) -> float:
        return self._force_limit_n
