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

The switching is Drake's C++ `PortSwitch` (evaluated at every plant step);
which input it passes is a `PayloadSelector` output that depends on the
FSM alone, so Python computes it again only when the FSM changes.

`PayloadSwitch` is a diagram. Inputs: `free` (7, N m), `holding` (7, N m),
`fsm` (FsmState). Output: `torque` (7, N m), before the torque limit.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Diagram, DiagramBuilder, InputPortIndex, LeafSystem
from pydrake.systems.primitives import PortSwitch

from catchthrow.planning.fsm import FsmState, Mode

HOLDING_MODES = (Mode.GRASP_SUCCESS, Mode.THROW)


def holding(fsm: FsmState) -> bool:
    """The ball is in the hand: confirmed, a throw in force, not yet released."""
    return fsm.throw is not None and fsm.mode in HOLDING_MODES


class PayloadSelector(LeafSystem):
    """Input `fsm` (FsmState); output `selected` (the `PortSwitch` input
    index of the model to use: `holding` while the ball is held, else `free`)."""

    def __init__(self, free: InputPortIndex, held: InputPortIndex):
        super().__init__()
        self._choices = (free, held)
        self._fsm = self.DeclareAbstractInputPort("fsm", AbstractValue.Make(FsmState()))
        self.DeclareAbstractOutputPort(
            "selected",
            lambda: AbstractValue.Make(free),
            self._calc,
            prerequisites_of_calc={self.input_port_ticket(self._fsm.get_index())},
        )

    def _calc(self, context, output):
        output.set_value(self._choices[holding(self._fsm.Eval(context))])


class PayloadSwitch(Diagram):
    def __init__(self, n_joints: int = 7):
        super().__init__()
        builder = DiagramBuilder()
        switch = builder.AddNamedSystem("port_switch", PortSwitch(n_joints))
        free, held = switch.DeclareInputPort("free"), switch.DeclareInputPort("holding")
        selector = builder.AddNamedSystem("payload_selector", PayloadSelector(free.get_index(), held.get_index()))
        builder.Connect(selector.GetOutputPort("selected"), switch.get_port_selector_input_port())
        builder.ExportInput(free, "free")
        builder.ExportInput(held, "holding")
        builder.ExportInput(selector.GetInputPort("fsm"), "fsm")
        builder.ExportOutput(switch.get_output_port(), "torque")
        builder.BuildInto(self)
