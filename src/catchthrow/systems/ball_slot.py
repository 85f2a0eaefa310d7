"""Which of a stream's balls perception reports: the state of the ball the
controller is on now, one of several free bodies in the plant.

A stream (sim/stream.py) keeps a few balls in the plant, reused in turn:
ball k flies in slot k mod n. The ground-truth predictor and the mocap
tracker read one ball's state, as a motion-capture system reads one
marker's: this system passes on the state of the slot in its abstract
state, which the stream sets when the controller moves on to the next
ball (`set_slot`). With one ball it is not in the diagram.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

BALL_STATE_SIZE = 13  # a free body's [quaternion wxyz, p_WB, ω_WB, v_WB]


class BallSlotSelector(LeafSystem):
    """Inputs `ball_state_0` … `ball_state_{n−1}` (13 each); output `ball_state` (13): the selected one's."""

    def __init__(self, slots: int):
        super().__init__()
        self._inputs = [self.DeclareVectorInputPort(f"ball_state_{i}", BasicVector(BALL_STATE_SIZE)) for i in range(slots)]
        self._slot = self.DeclareAbstractState(AbstractValue.Make(0))
        self.DeclareVectorOutputPort("ball_state", BasicVector(BALL_STATE_SIZE), self._calc)

    def _calc(self, context, output):
        output.SetFromVector(self._inputs[self.slot(context)].Eval(context))

    def slot(self, context) -> int:
        return int(context.get_abstract_state(self._slot).get_value())

    def set_slot(self, context, slot: int) -> None:
        if not 0 <= slot < len(self._inputs):
            raise ValueError(f"slot {slot} is not one of the {len(self._inputs)} balls")
        context.get_mutable_abstract_state(self._slot).set_value(int(slot))
