"""Which inverse dynamics model drives the arm: the one without the ball
before the catch and after the release, the one holding it in between.

The controller's model must carry the payload the arm carries: a 58 g ball
held ~0.1 m from the wrist axes is a load the wrist joints' small inertia
feels. Without it in the model the dynamic fidelity's wrist lagged its plan
steadily through the throw (joints 5 and 6: 0.019 / 0.023 rad at t_r on
seed 300; the integral gain ki = 1 is far too slow to absorb it), and the
ball left 0.05-0.1 m/s off J_v q̇_r. A real controller knows the payload it
has just grasped; this system hands the torque of the holding model to the
arm from grasp confirmation to release.

Inputs: `free` (7, N m), `holding` (7, N m), `fsm` (FsmState).
Output: `torque` (7, N m), before the torque limit.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from catchthrow.planning.fsm import FsmState, Mode

HOLDING_MODES = (Mode.GRASP_SUCCESS, Mode.THROW)


class PayloadSwitch(LeafSystem):
    def __init__(self, n_joints: int = 7):
        super().__init__()
        self._free = self.DeclareVectorInputPort("free", BasicVector(n_joints))
        self._holding = self.DeclareVectorInputPort("holding", BasicVector(n_joints))
        self._fsm = self.DeclareAbstractInputPort("fsm", AbstractValue.Make(FsmState()))
        self.DeclareVectorOutputPort("torque", BasicVector(n_joints), self._calc)

    @staticmethod
    def holding(fsm: FsmState) -> bool:
        """The ball is in the hand: confirmed, a throw in force, not yet released."""
        return fsm.throw is not None and fsm.mode in HOLDING_MODES

    def _calc(self, context, output):
        port = self._holding if self.holding(self._fsm.Eval(context)) else self._free
        output.SetFromVector(port.Eval(context))
