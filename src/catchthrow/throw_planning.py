"""The throw segment built at grasp confirmation, checked, and classified.

Pure math. `uct` (the paper, Level 2.5): the cubic (or quintic) Hermite from
the measured (q_c, q̇_c) through the scenario's fixed release state. The
check against rated position and velocity limits happens here, inside the
transition-latency budget; an infeasible segment is classified from what it
violates (paper Table 5):

- `config_mismatch`: the segment leaves a position limit, or it would exceed
  the velocity limits even starting from rest (the configuration gap cannot
  be crossed in the segment time);
- `joint_velocity_limit`: the same segment from rest would be feasible, so it
  is the catch velocity q̇_c that pushes a joint past its rated speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catchthrow.hermite import TRAJECTORY_ORDERS, LimitViolation
from catchthrow.limits import POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS
from catchthrow.release import FixedRelease, throw_trajectory


@dataclass(frozen=True)
class ThrowPlan:
    trajectory: object  # a hermite trajectory
    t_start_s: float  # where the throwing segment begins (t_c for uct)
    t_release_s: float
    q_r_rad: np.ndarray
    qd_r_radps: np.ndarray
    qd_start_radps: np.ndarray  # q̇_s for γ
    phases: list  # [(name, t_start_s, t_end_s)]


@dataclass(frozen=True)
class ThrowRejected:
    reason: str
    message: str
    violations: list


def _describe(violations: list[LimitViolation]) -> str:
    worst = max(violations, key=lambda v: v.excess / v.limit)
    more = f" (+{len(violations) - 1} more)" if len(violations) > 1 else ""
    return worst.describe() + more


def classify_violations(order: str, t_c, q_c, q_r, qd_r, fixed: FixedRelease, violations) -> str:
    if any(v.kind == "position" for v in violations):
        return "config_mismatch"
    from_rest = throw_trajectory(
        TRAJECTORY_ORDERS[order], t_c, q_c, np.zeros(7), q_r, qd_r, fixed.release_offset_s, fixed.final_offset_s
    )
    if from_rest.limit_violations(POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS):
        return "config_mismatch"
    return "joint_velocity_limit"


def plan_uct_throw(order: str, t_c_s: float, q_c, qd_c, fixed: FixedRelease) -> ThrowPlan | ThrowRejected:
    q_c, qd_c = np.asarray(q_c, float), np.asarray(qd_c, float)
    q_r = np.asarray(fixed.release.q_r_rad)
    qd_r = np.asarray(fixed.release.qd_r_radps)
    traj = throw_trajectory(
        TRAJECTORY_ORDERS[order], t_c_s, q_c, qd_c, q_r, qd_r, fixed.release_offset_s, fixed.final_offset_s
    )
    violations = traj.limit_violations(POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS)
    if violations:
        reason = classify_violations(order, t_c_s, q_c, q_r, qd_r, fixed, violations)
        return ThrowRejected(reason, _describe(violations), violations)
    t_r = t_c_s + fixed.release_offset_s
    return ThrowPlan(
        trajectory=traj,
        t_start_s=t_c_s,
        t_release_s=t_r,
        q_r_rad=q_r,
        qd_r_radps=qd_r,
        qd_start_radps=qd_c,
        phases=[("THROW", t_c_s, t_r)],
    )


def plan_throw(scenario, design, t_c_s: float, q_c, qd_c) -> ThrowPlan | ThrowRejected:
    """The scenario's planner, from the state measured at confirmation."""
    if design.fixed_release is None:
        return ThrowRejected("config_mismatch", "no release state lands the ball on the target", [])
    if scenario.throw.planner == "uct":
        return plan_uct_throw(scenario.throw.order, t_c_s, q_c, qd_c, design.fixed_release)
    raise ValueError(f"unknown planner {scenario.throw.planner!r}")


def throw_speed_ratio_fn(scenario, design):
    """(q_c, q̇_c) ↦ peak joint-speed ratio of the throw the scenario's planner
    would build from that catch state; the grasp selector prefers intercepts
    whose throw is feasible. None when there is no release state to aim for."""
    fixed = design.fixed_release
    if fixed is None:
        return None
    order_cls = TRAJECTORY_ORDERS[scenario.throw.order]
    q_r, qd_r = np.asarray(fixed.release.q_r_rad), np.asarray(fixed.release.qd_r_radps)

    def ratio(q_c, qd_c) -> float:
        traj = throw_trajectory(order_cls, 0.0, q_c, qd_c, q_r, qd_r, fixed.release_offset_s, fixed.final_offset_s)
        return traj.peak_speed_ratio(VELOCITY_LIMIT_RADPS)

    return ratio
