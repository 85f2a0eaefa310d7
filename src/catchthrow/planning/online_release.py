"""Choosing the release at t_c: `uct_library` and `uct_online` (Level 3).

Pure math. Both start from the release library's nearest entries to the
measured catch state (planning.release_library); every candidate release
state lands on the target by eq. (11), so the choice is about the throw.

- `library_choice` (`uct_library`): of the `LIBRARY_CANDIDATES` nearest
  entries, the one whose throw from the measured state is within
  THROW_SPEED_FRACTION of the limits (the throw's load, planning.throw_eval)
  and the rated positions at the shortest release time (its own, or longer).
- `online_choice` (`uct_online`): optimises the release for the measured
  state, warm-started from the library. Cost: the cycle time first (the
  release time Δt_r = t_r − t_c, on a 5 ms grid), then the throw's load.
  For each of the nearest entries, the shortest Δt_r at which its release
  state's throw is within limits (bisection on the grid); then for the best
  of those, shorter Δt_r with the release joint velocity re-optimised in
  the arm's null space at the release configuration (the same ball
  velocity, so still exactly on the target; `throw_eval.least_loaded_velocity`).
  It stops at `budget_s`, keeps the best feasible answer found, and falls
  back to the library's choice.

With `throw.order: ruckig` the release time is Ruckig's: the candidates
(q_r, q̇_r) are the same, and the choice is the one with the shortest
time-optimal segment that stays within the position limits.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from catchthrow.planning import ruckig_segment
from catchthrow.planning.release_library import ReleaseLibrary
from catchthrow.planning.throw_eval import least_loaded_velocity, levels_load, throw_basis
from catchthrow.robot.limits import POSITION_LIMIT_RAD, THROW_SPEED_FRACTION

LIBRARY_CANDIDATES = 8
ONLINE_CANDIDATES = 6
# The release-time grid of the online search (a multiple of the 1 ms control step).
OFFSET_STEP_S = 0.005
MIN_RELEASE_OFFSET_S = 0.15
MAX_RELEASE_OFFSET_S = 0.60
# The online optimisation's time budget (the paper's latency budget is 5 ms;
# the rest is the final exact check and building the trajectory).
ONLINE_BUDGET_S = 0.0025


def warm_up(library: ReleaseLibrary, order: str) -> None:
    """Sample every throw basis the choices can ask for, before the first
    catch (each takes ~0.3 ms once; the latency budget is for planning)."""
    if order == "ruckig":
        order = "cubic"
    offsets = {e.release_offset_s for e in library.entries}
    n = round((MAX_RELEASE_OFFSET_S - MIN_RELEASE_OFFSET_S) / OFFSET_STEP_S)
    offsets |= {_grid(MIN_RELEASE_OFFSET_S + k * OFFSET_STEP_S) for k in range(n + 1)}
    for offset in offsets:
        throw_basis(order, offset, library.tail_s)


@dataclass(frozen=True)
class ReleaseChoice:
    q_r_rad: np.ndarray
    qd_r_radps: np.ndarray
    release_offset_s: float  # the Hermite orders' Δt_r (ruckig: its own duration)
    load: float
    source: str  # "library", "online"

    def cost(self) -> tuple[float, float]:
        return (round(self.release_offset_s, 6), self.load)


def _grid(offset_s: float) -> float:
    return round(round(offset_s / OFFSET_STEP_S) * OFFSET_STEP_S, 6)


def _hermite_load(order, offset_s, tail_s, q_c, qd_c, q_r, qd_r) -> float:
    load, within_positions = throw_basis(order, offset_s, tail_s).load(q_c, qd_c, q_r, qd_r)
    return load if within_positions else float("inf")


def _ruckig_duration(q_c, qd_c, qdd_c, q_r, qd_r) -> float:
    try:
        traj = ruckig_segment.to_release(q_c, qd_c, qdd_c, q_r, qd_r)
    except ruckig_segment.RuckigUnsolved:
        return float("inf")
    lo, hi = (np.array([getattr(e, name) for e in traj.position_extrema]) for name in ("min", "max"))
    if np.any(hi > POSITION_LIMIT_RAD) or np.any(lo < -POSITION_LIMIT_RAD):
        return float("inf")
    return float(traj.duration)


def library_choice(library: ReleaseLibrary, order: str, q_c, qd_c, qdd_c) -> ReleaseChoice | None:
    """`uct_library`: of the `LIBRARY_CANDIDATES` nearest entries, the one
    whose throw from (q_c, q̇_c) passes the limit check at the shortest
    release time (each entry at its own Δt_r or longer, on the offsets the
    candidates use and then in 50 ms steps: an entry planned at the edge of
    the limits for its own catch state often needs a little longer from a
    neighbouring one); the nearest of those at that time. None when none
    passes up to MAX_RELEASE_OFFSET_S."""
    entries = library.nearest(q_c, qd_c, LIBRARY_CANDIDATES)
    if order == "ruckig":
        for entry in entries:
            q_r, qd_r = entry.release()
            duration = _ruckig_duration(q_c, qd_c, qdd_c, q_r, qd_r)
            if np.isfinite(duration):
                return ReleaseChoice(q_r, qd_r, duration, 0.0, "library")
        return None
    own = np.array([e.release_offset_s for e in entries])
    Q_r = np.array([e.q_r_rad for e in entries])
    QD_r = np.array([e.qd_r_radps for e in entries])
    levels = sorted(set(own.tolist()))
    step = levels[-1] + 0.05
    while step <= MAX_RELEASE_OFFSET_S + 1e-9:
        levels.append(_grid(step))
        step += 0.05
    # Every (level, entry) at once; an entry counts from its own release time up.
    loads, within = levels_load([throw_basis(order, o, library.tail_s) for o in levels], q_c, qd_c, Q_r, QD_r)
    ok = within & (loads <= THROW_SPEED_FRACTION) & (own[None, :] <= np.array(levels)[:, None] + 1e-9)
    hits = np.argwhere(ok)  # row-major: the shortest level first, then the nearest entry
    if len(hits) == 0:
        return None
    level, k = hits[0]
    return ReleaseChoice(Q_r[k], QD_r[k], float(levels[level]), float(loads[level, k]), "library")


def _shortest_offset(order, tail_s, q_c, qd_c, q_r, qd_r, start_s: float, deadline: float):
    """(Δt_r, load): the shortest grid release time ≥ MIN at which this
    release state's throw is within limits, by bisection below `start_s`
    (or a search upwards when `start_s` itself is not); None if none."""
    def ok(offset):
        load = _hermite_load(order, offset, tail_s, q_c, qd_c, q_r, qd_r)
        return load if load <= THROW_SPEED_FRACTION else None

    hi = _grid(start_s)
    load = ok(hi)
    while load is None:  # upwards until within limits
        hi = _grid(hi + 0.05)
        if hi > MAX_RELEASE_OFFSET_S or time.perf_counter() > deadline:
            return None
        load = ok(hi)
    best = (hi, load)
    lo = MIN_RELEASE_OFFSET_S - OFFSET_STEP_S  # infeasible sentinel
    while hi - lo > OFFSET_STEP_S + 1e-9 and time.perf_counter() < deadline:
        mid = _grid((lo + hi) / 2)
        if mid in (lo, hi):
            break
        load = ok(mid)
        if load is None:
            lo = mid
        else:
            hi, best = mid, (mid, load)
    return best


def online_choice(
    library: ReleaseLibrary, order: str, q_c, qd_c, qdd_c, *, budget_s: float = ONLINE_BUDGET_S,
    fallback: ReleaseChoice | None = None,
) -> ReleaseChoice | None:
    """`uct_online`: the release optimised for (q_c, q̇_c) within the budget."""
    deadline = time.perf_counter() + budget_s
    q_c, qd_c, qdd_c = (np.asarray(x, float) for x in (q_c, qd_c, qdd_c))
    candidates = library.nearest(q_c, qd_c, ONLINE_CANDIDATES)
    best = fallback
    if order == "ruckig":
        for entry in candidates:
            if time.perf_counter() > deadline:
                break
            q_r, qd_r = entry.release()
            basis = throw_basis("cubic", entry.release_offset_s, library.tail_s)
            for qd in (qd_r, least_loaded_velocity(basis, q_c, qd_c, q_r, qd_r, iterations=6)[0]):
                duration = _ruckig_duration(q_c, qd_c, qdd_c, q_r, qd)
                if np.isfinite(duration) and (best is None or duration < best.release_offset_s):
                    best = ReleaseChoice(q_r, qd, duration, 0.0, "online")
        return best
    tail = library.tail_s
    for entry in candidates:
        if time.perf_counter() > deadline:
            break
        q_r, qd_r = entry.release()
        found = _shortest_offset(order, tail, q_c, qd_c, q_r, qd_r, entry.release_offset_s, deadline)
        if found is not None:
            choice = ReleaseChoice(q_r, qd_r, found[0], found[1], "online")
            if best is None or choice.cost() < best.cost():
                best = choice
    # Shorter still, with the release velocity re-optimised in the null space.
    while best is not None and time.perf_counter() < deadline:
        offset = _grid(best.release_offset_s - OFFSET_STEP_S)
        if offset < MIN_RELEASE_OFFSET_S:
            break
        basis = throw_basis(order, offset, tail)
        qd_r, load = least_loaded_velocity(basis, q_c, qd_c, best.q_r_rad, best.qd_r_radps, iterations=8)
        if load > THROW_SPEED_FRACTION or not basis.load(q_c, qd_c, best.q_r_rad, qd_r)[1]:
            break
        best = ReleaseChoice(best.q_r_rad, qd_r, offset, load, "online")
    return best
