"""What the iiwa's driver does with the commands it receives, before its
position-and-torque controller (Drake's `SimIiwaDriver`) acts on them.

Every driver period (5 ms) it takes the newest `lcmt_iiwa_command` and
holds it for the period, as the real driver does: an older command never
replaces a newer one, and a command arriving between two ticks waits for
the next. The commanded positions are clamped 1° inside the joint limits.
When no new command has come for `timeout_s`, it holds the last commanded
position with no feed-forward torque (the real driver holds position when
its commands stop), and says so (`lost`, until a new command; `t_lost_s`
keeps when it first happened). Before the first command it holds
the position it measured at its first tick.

It also keeps what the real driver would have refused: a first command
within 0.25 s of the first status (`early_first_command`).

Input `command` (lcmt_iiwa_command, from an LcmSubscriberSystem),
`position_measured` (7). Outputs `position` (7), `torque` (7).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from drake import lcmt_iiwa_command
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from catchthrow.hardware.bus import COMMAND_LIMIT_MARGIN_RAD, FIRST_COMMAND_DELAY_S


@dataclass(frozen=True)
class LatchState:
    position_rad: np.ndarray | None = None
    torque_nm: np.ndarray = field(default_factory=lambda: np.zeros(7))
    last_utime: int = -1
    t_last_command_s: float | None = None
    t_first_tick_s: float | None = None
    lost: bool = False
    t_lost_s: float | None = None
    commands: int = 0
    early_first_command: bool = False

    def __deepcopy__(self, memo):
        return self  # immutable: replaced on change


class IiwaCommandLatch(LeafSystem):
    def __init__(self, *, period_s: float, timeout_s: float, lower_rad, upper_rad):
        super().__init__()
        self._timeout_s = float(timeout_s)
        self._lower = np.asarray(lower_rad, float) + COMMAND_LIMIT_MARGIN_RAD
        self._upper = np.asarray(upper_rad, float) - COMMAND_LIMIT_MARGIN_RAD
        self._command = self.DeclareAbstractInputPort("command", AbstractValue.Make(lcmt_iiwa_command()))
        self._measured = self.DeclareVectorInputPort("position_measured", BasicVector(7))
        self._state = self.DeclareAbstractState(AbstractValue.Make(LatchState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._tick)
        self.DeclareVectorOutputPort(
            "position", BasicVector(7), self._calc_position, prerequisites_of_calc={self.abstract_state_ticket(self._state)}
        )
        self.DeclareVectorOutputPort(
            "torque", BasicVector(7), self._calc_torque, prerequisites_of_calc={self.abstract_state_ticket(self._state)}
        )

    def _tick(self, context, state):
        s: LatchState = context.get_abstract_state(self._state).get_value()
        t = context.get_time()
        msg = self._command.Eval(context)
        new = s
        if s.t_first_tick_s is None:
            new = LatchState(position_rad=np.array(self._measured.Eval(context)), t_first_tick_s=t)
        if msg.num_joints == 7 and msg.utime > new.last_utime:
            q = np.clip(np.asarray(msg.joint_position, float), self._lower, self._upper)
            tau = np.asarray(msg.joint_torque, float) if msg.num_torques == 7 else np.zeros(7)
            early = new.early_first_command or (new.commands == 0 and t < new.t_first_tick_s + FIRST_COMMAND_DELAY_S)
            new = replace(
                new, position_rad=q, torque_nm=tau, last_utime=int(msg.utime), t_last_command_s=t, lost=False,
                commands=new.commands + 1, early_first_command=early,
            )
        elif new.t_last_command_s is not None and t - new.t_last_command_s > self._timeout_s and not new.lost:
            new = replace(new, torque_nm=np.zeros(7), lost=True, t_lost_s=t)
        if new is s:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._state).set_value(new)
        return EventStatus.Succeeded()

    def _calc_position(self, context, output):
        s = context.get_abstract_state(self._state).get_value()
        output.SetFromVector(s.position_rad if s.position_rad is not None else self._measured.Eval(context))

    def _calc_torque(self, context, output):
        output.SetFromVector(context.get_abstract_state(self._state).get_value().torque_nm)

    def latch_state(self, context) -> LatchState:
        return context.get_abstract_state(self._state).get_value()
