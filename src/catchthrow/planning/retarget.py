"""A throw design re-aimed at a target given at run time, with no new design.

Pure math. The offline design (its fixed release and its release library)
lands on the scenario's design target. For another target each release
state (q_r, q̇_r) is moved, once, before the first catch:

1. **Bearing, exactly.** Joint 1 turns about the base's vertical axis, and
   the whole arm with it: turning q_r,1 by Δφ turns the release point and
   the release velocity by Δφ about that axis, and so the landing point.
   Δφ is the target's bearing from the base less the design target's.
2. **Distance and height, by eq. (11).** From the turned release point, the
   ballistic velocity v′ to the new target, of the two natural ones (the
   same elevation as the design's release, or the same flight time) the one
   that needs the smaller share of rated joint speed. The joint velocity
   takes the least rated-speed-weighted change that gives it:

       q̇′ = q̇ + W Jᵀ (J W Jᵀ)⁻¹ (v′ − J q̇),   W = diag(q̇max²)

   (J the ball point's translational Jacobian at q′), which keeps the rest
   of the design's choice of q̇ (its null-space part).

Every re-aimed state lands on the new target to the solver's precision (it
is checked by eq. (11)). A state whose turned q_r,1 leaves the rated range
less the design's margin, or whose q̇′ exceeds rated speed, is dropped; the
planners then search their release time from what remains
(planning.online_release), exactly as for the design target.

Re-aiming moves bearing for free but distance and height only a little: the
design's release states are within a few per cent of rated speed already.
The target library (planning/target_library.py: release states built
offline for a grid of targets, for the robot's setup) supplies states made
for a nearby distance and height, re-aimed the same way.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from catchthrow.flight import ballistics
from catchthrow.planning.release import POSITION_MARGIN_RAD, release_state
from catchthrow.planning.release_library import ReleaseLibrary
from catchthrow.planning.throw_design import ThrowDesign
from catchthrow.robot import kinematics
from catchthrow.robot.limits import POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS

# A re-aimed state must land within this of the new target (eq. 11).
LANDING_TOLERANCE_M = 1e-6


def _bearing(point_m, base_m) -> float:
    return math.atan2(point_m[1] - base_m[1], point_m[0] - base_m[0])


def retarget_release(q_r, qd_r, *, base_m, design_aim_m, aim_m):
    """(q′_r, q̇′_r) landing on `aim_m` (the ball centre's landing point) from
    a release state that lands on `design_aim_m`, or None (see the module)."""
    base_m, aim_m = np.asarray(base_m, float), np.asarray(aim_m, float)
    q = np.array(q_r, float)
    turn = (_bearing(aim_m, base_m) - _bearing(design_aim_m, base_m) + math.pi) % (2 * math.pi) - math.pi
    q[0] += turn
    if abs(q[0]) > POSITION_LIMIT_RAD[0] - POSITION_MARGIN_RAD:
        return None
    qd = np.asarray(qd_r, float)
    _, p, J = kinematics.gripper_pose_point_and_jacobian(q)
    p_r, J_v = p + base_m, J[3:]
    v = J_v @ qd
    _, flight_time_s = ballistics.landing(p_r, v, float(design_aim_m[2]))
    elevation = math.atan2(v[2], math.hypot(v[0], v[1]))
    W = np.diag(VELOCITY_LIMIT_RADPS**2)
    gain = W @ J_v.T @ np.linalg.inv(J_v @ W @ J_v.T)
    best = None
    for v_new in (
        ballistics.velocity_for_target_at_angle(p_r, aim_m, elevation)[0],
        ballistics.velocity_for_target(p_r, aim_m, flight_time_s),
    ):
        if not np.all(np.isfinite(v_new)):
            continue
        qd_new = qd + gain @ (v_new - v)
        share = float(np.max(np.abs(qd_new) / VELOCITY_LIMIT_RADPS))
        if share <= 1.0 and (best is None or share < best[0]):
            best = (share, qd_new)
    if best is None:
        return None
    if release_state(q, best[1], base_m, aim_m).landing_error_m > LANDING_TOLERANCE_M:
        return None
    return q, best[1]


def _retargeted_entries(entries, design_aim_m, **kw) -> list:
    out = []
    for e in entries:
        moved = retarget_release(e.q_r_rad, e.qd_r_radps, design_aim_m=design_aim_m, **kw)
        if moved is not None:
            out.append(dataclasses.replace(e, q_r_rad=moved[0].tolist(), qd_r_radps=moved[1].tolist()))
    return out


def retarget_design(
    design: ThrowDesign, *, base_m, design_aim_m, aim_m, target_library=None
) -> ThrowDesign:
    """The design re-aimed at `aim_m`: its library's entries, and those of
    the `target_library` cells nearest to the target (a
    planning.target_library.TargetLibrary, when there is one for the robot's
    setup), re-aimed, in one library; its fixed release
    re-aimed or, when that leaves the limits, the re-aimed entry with the
    least release speed (None when there is none: the planners then refuse
    every throw, no release state landing on the target)."""
    base_m, aim_m = np.asarray(base_m, float), np.asarray(aim_m, float)
    kw = {"base_m": base_m, "aim_m": aim_m}
    entries = []
    if design.library is not None:
        entries += _retargeted_entries(design.library.entries, design_aim_m, **kw)
    if target_library is not None:
        for cell in target_library.nearest_cells(aim_m, base_m):
            entries += _retargeted_entries(cell.entries, target_library.cell_aim_m(cell), **kw)
    tail_s = design.library.tail_s if design.library is not None else None
    library = ReleaseLibrary(entries, tail_s if tail_s is not None else target_library.tail_s) if entries else None
    fixed = design.fixed_release
    if fixed is not None:
        moved = retarget_release(fixed.release.q_r_rad, fixed.release.qd_r_radps, design_aim_m=design_aim_m, **kw)
        tail = fixed.final_offset_s - fixed.release_offset_s
        if moved is None and entries:
            gentlest = min(entries, key=lambda e: float(np.max(np.abs(e.qd_r_radps) / VELOCITY_LIMIT_RADPS)))
            moved = (np.asarray(gentlest.q_r_rad), np.asarray(gentlest.qd_r_radps))
            fixed = dataclasses.replace(
                fixed, release_offset_s=gentlest.release_offset_s, final_offset_s=gentlest.release_offset_s + tail
            )
        if moved is None:
            fixed = None
        else:
            q_r, qd_r = moved
            fixed = dataclasses.replace(
                fixed, release=release_state(q_r, qd_r, base_m, aim_m), q_f_rad=(q_r + qd_r * tail / 2).tolist(),
            )
    return dataclasses.replace(design, fixed_release=fixed, library=library)
