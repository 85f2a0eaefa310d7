"""What the controller commands between plans, pure: the move back to the
ready posture after a trial, and the gripper's target for the WSG's loop."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catchthrow.planning import fsm as fsm_steps
from catchthrow.planning.fsm import FsmSettings, FsmState, Mode
from catchthrow.robot.limits import VELOCITY_LIMIT_RADPS

# The move back to the ready posture after a trial: a quintic at most this share of rated speed.
RETURN_SPEED_FRACTION = 0.3
RETURN_MIN_S = 0.5


@dataclass
class Move:
    """A quintic from (q0, q̇0) to (q1, 0) over [t0, t0 + T] (zero end acceleration)."""

    t0_s: float
    duration_s: float
    q0: np.ndarray
    qd0: np.ndarray
    q1: np.ndarray

    def at(self, t: float):
        T = self.duration_s
        s = min(max(t - self.t0_s, 0.0), T)
        d, v = self.q1 - self.q0, self.qd0
        # q(s) = q0 + v s + a3 s³ + a4 s⁴ + a5 s⁵ with q(T) = q1, q̇(T) = 0, q̈(T) = 0, q̈(0) = 0.
        a3 = (10 * d - 6 * v * T) / T**3
        a4 = (-15 * d + 8 * v * T) / T**4
        a5 = (6 * d - 3 * v * T) / T**5
        q = self.q0 + v * s + a3 * s**3 + a4 * s**4 + a5 * s**5
        qd = v + 3 * a3 * s**2 + 4 * a4 * s**3 + 5 * a5 * s**4
        qdd = 6 * a3 * s + 12 * a4 * s**2 + 20 * a5 * s**3
        return q, qd, qdd


def return_move(t0_s: float, q0, qd0, q_ready) -> Move:
    q0, qd0 = np.asarray(q0, float), np.asarray(qd0, float)
    # A quintic's peak speed is 1.875 Δq / T (from rest); the initial speed adds to it.
    need = (1.875 * np.abs(q_ready - q0) + 0.5 * np.abs(qd0) * RETURN_MIN_S) / (RETURN_SPEED_FRACTION * VELOCITY_LIMIT_RADPS)
    return Move(t0_s, max(RETURN_MIN_S, float(np.max(need))), q0, qd0, np.asarray(q_ready, float))



def wsg_target_m(
    fsm: FsmState, t: float, settings: FsmSettings, release_lead_s: float, t_close_planned_s: float | None = None
) -> float:
    """Where the FSM wants the fingers to go at `t`: the end of the ramp it commands then
    (the WSG moves at its own speed towards a target). The close from when the FSM
    started it, or from when it will (`t_close_planned_s`, the FSM's own closing time for
    the plan in force: a WSG command must be sent before its loop tick). The open is for
    `release_lead_s` before t_r: how long the WSG, opening at its speed, takes to let go
    of the squeezed ball (hardware/release_rig.py), against the FSM's own fast ramp's
    RELEASE_LEAD_S."""
    if fsm.throw is not None:
        return settings.open_width_m if t >= fsm.throw.t_release_s - release_lead_s else settings.closed_width_m
    w = fsm_steps.gripper_width_m(fsm, t, settings)
    if settings.dynamic and fsm.mode != Mode.FAILED:
        t_close = fsm.t_close_s if fsm.t_close_s is not None else t_close_planned_s
        if t_close is not None and t >= t_close:
            return settings.closed_width_m
    return w
