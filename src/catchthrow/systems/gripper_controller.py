"""WSG 50 finger controller: PD on both finger joints towards a commanded
opening. Each finger's closing force (squeezing the ball) is limited to the
scenario's `gripper.grip_force_n`, its opening force to the WSG 50's 80 N
(the rated grip force, Schunk WSG 50 data sheet): the gripper's grip-force
setting limits how hard it holds, not how fast it lets go."""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, LeafSystem

# The WSG 50's rated grip force: the default limit, and the most any
# scenario may ask for (config validation caps gripper.grip_force_n there).
FINGER_FORCE_LIMIT_N = 80.0


class GripperController(LeafSystem):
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
        self._kp, self._kd = kp_npm, kd_nspm
        self._force_limit_n = float(force_limit_n)
        self._width = self.DeclareVectorInputPort("desired_width", BasicVector(1))
        self._state = self.DeclareVectorInputPort("wsg_state", BasicVector(4))
        self.DeclareVectorOutputPort("wsg_force", BasicVector(2), self._calc)

    @property
    def force_limit_n(self) -> float:
        return self._force_limit_n

    def _calc(self, context, output):
        # Plain floats: two fingers, called at every integrator stage.
        half = 0.5 * float(self._width.Eval(context)[0])
        q0, q1, v0, v1 = self._state.Eval(context).tolist()
        kp, kd, close, opening = self._kp, self._kd, self._force_limit_n, FINGER_FORCE_LIMIT_N
        # A finger joint is half the opening: a negative force closes it.
        output.SetFromVector(
            [min(max(kp * (half - q0) - kd * v0, -close), opening), min(max(kp * (half - q1) - kd * v1, -close), opening)]
        )
