"""WSG 50 finger controller: PD on both finger joints towards a commanded
opening, force limited to the WSG 50's 80 N."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

FINGER_FORCE_LIMIT_N = 80.0


class GripperController(LeafSystem):
    """Inputs `desired_width` (1, m) and `wsg_state` (4); output `wsg_force` (2, N)."""

    def __init__(self, *, kp_npm: float = 2000.0, kd_nspm: float = 20.0):
        super().__init__()
        self._kp, self._kd = kp_npm, kd_nspm
        self._width = self.DeclareVectorInputPort("desired_width", BasicVector(1))
        self._state = self.DeclareVectorInputPort("wsg_state", BasicVector(4))
        self.DeclareVectorOutputPort("wsg_force", BasicVector(2), self._calc)

    def _calc(self, context, output):
        half = 0.5 * self._width.Eval(context)[0]
        x = self._state.Eval(context)
        q, v = x[:2], x[2:]
        force = self._kp * (half - q) - self._kd * v
        output.SetFromVector(np.clip(force, -FINGER_FORCE_LIMIT_N, FINGER_FORCE_LIMIT_N))
