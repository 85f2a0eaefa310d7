"""The WSG 50's driver, simulated: what `drake-schunk-driver` does with the
commands it receives, in front of the finger PD (systems/gripper_controller.py).

Its loop runs every `period_s` (50 ms: the real driver's): at each tick it
takes the newest `lcmt_schunk_wsg_command` and moves the fingers towards its
target width at the gripper's own speed (both fingers at
`gripper.finger_speed_mps`), as the WSG 50 moves to a commanded position.
A command that arrives between two ticks waits for the next. It publishes
`lcmt_schunk_wsg_status` at each tick: the width (mm), its rate (mm/s) and
the grip force (N) the fingers press with.

Inputs `command` (lcmt_schunk_wsg_command), `wsg_state` (4: the finger
joints' positions and velocities), `wsg_force` (2, the finger forces).
Output `desired_width` (1, m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from drake import lcmt_schunk_wsg_command, lcmt_schunk_wsg_status
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from catchthrow.hardware.bus import WSG_STATUS


@dataclass(frozen=True)
class WsgDriverState:
    width_m: float  # the desired width at t_s
    t_s: float
    target_m: float
    last_utime: int = -1
    commands: int = 0

    def __deepcopy__(self, memo):
        return self


class WsgDriver(LeafSystem):
    def __init__(self, *, lcm, period_s: float, width_rate_mps: float, initial_width_m: float):
        super().__init__()
        self._lcm = lcm
        self._rate = float(width_rate_mps)
        self._initial_width_m = float(initial_width_m)
        self._command = self.DeclareAbstractInputPort("command", AbstractValue.Make(lcmt_schunk_wsg_command()))
        self._wsg_state = self.DeclareVectorInputPort("wsg_state", BasicVector(4))
        self._wsg_force = self.DeclareVectorInputPort("wsg_force", BasicVector(2))
        self._state = self.DeclareAbstractState(
            AbstractValue.Make(WsgDriverState(initial_width_m, 0.0, initial_width_m))
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._tick)
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._publish)
        # The width depends on the time and the loop's state alone.
        self.DeclareVectorOutputPort(
            "desired_width", BasicVector(1), self._calc_width,
            prerequisites_of_calc={self.time_ticket(), self.abstract_state_ticket(self._state)},
        )

    def _width_at(self, s: WsgDriverState, t: float) -> float:
        step = self._rate * max(0.0, t - s.t_s)
        return float(s.target_m if abs(s.target_m - s.width_m) <= step else s.width_m + np.sign(s.target_m - s.width_m) * step)

    def _tick(self, context, state):
        s: WsgDriverState = context.get_abstract_state(self._state).get_value()
        msg = self._command.Eval(context)
        if msg.utime <= s.last_utime:
            return EventStatus.DidNothing()
        t = context.get_time()
        new = WsgDriverState(self._width_at(s, t), t, float(msg.target_position_mm) / 1e3, int(msg.utime), s.commands + 1)
        state.get_mutable_abstract_state(self._state).set_value(new)
        return EventStatus.Succeeded()

    def _publish(self, context):
        x = self._wsg_state.Eval(context)
        f = self._wsg_force.Eval(context)
        msg = lcmt_schunk_wsg_status()
        msg.utime = int(round(context.get_time() * 1e6))
        msg.actual_position_mm = float(x[0] + x[1]) * 1e3
        msg.actual_speed_mm_per_s = float(x[2] + x[3]) * 1e3
        msg.actual_force = float(-min(f[0], f[1], 0.0))  # the squeezing finger force
        self._lcm.Publish(WSG_STATUS, msg.encode(), context.get_time())

    def _calc_width(self, context, output):
        output.SetFromVector([self._width_at(context.get_abstract_state(self._state).get_value(), context.get_time())])
