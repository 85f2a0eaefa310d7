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
  It keeps the best feasible answer found, and falls back to the library's
  choice.

With `throw.order: ruckig` the release time is Ruckig's: the candidates
(q_r, q̇_r) are the same, and the choice is the one with the shortest
time-optimal segment that stays within the position limits (the null-space
re-optimised q̇_r is tried for the `RUCKIG_REOPTIMISED` best).

The search is bounded by its work alone (a fixed number of candidates,
bisection rounds and null-space steps), never by the clock: its answer
depends on the measured state only, on any machine and under any load. The
work is sized to the paper's 5 ms transition budget
(docs/performance.md, transition latency). The candidates' release times
are bisected together, one evaluation per round (`throw_eval.pair_loads`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from catchthrow.planning import ruckig_segment
from catchthrow.planning.release_library import ReleaseLibrary
from catchthrow.planning.throw_eval import (
    least_loaded_velocity,
    levels_load,
    null_space,
    pair_loads,
    stacked_bases,
    throw_basis,
)
from catchthrow.robot.limits import THROW_SPEED_FRACTION

LIBRARY_CANDIDATES = 8
ONLINE_CANDIDATES = 6
# The release-time grid of the online search (a multiple of the 1 ms control step).
OFFSET_STEP_S = 0.005
MIN_RELEASE_OFFSET_S = 0.15
MAX_RELEASE_OFFSET_S = 0.60
# The null-space re-optimisation shortens the release time by at most this
# many grid steps (10 ms): a bound on the search's work (about 0.4 ms each).
# Over 300 sampled catch states each of `default` and `pass_through` two
# steps give 4.6 of the 5.8 ms (default) and 4.0 of the 4.2 ms (pass_through)
# mean shortening that four give, at half the worst-case work.
NULL_SPACE_STEPS = 2


def warm_up(library: ReleaseLibrary, order: str) -> None:
    """Sample every throw basis the choices can ask for, and every library
    release configuration's null space, before the first catch (each takes
    ~0.05–0.3 ms once; the latency budget is for planning)."""
    for q_r in library.q_r_rad:
        null_space(q_r)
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
    # `ruckig`: the time-optimal segment to this release state from the
    # measured catch state, as found while choosing (the throw reuses it).
    ruckig_release: object = field(default=None, compare=False, repr=False)

    def cost(self) -> tuple[float, float]:
        return (round(self.release_offset_s, 6), self.load)


def _grid(offset_s: float) -> float:
    return round(round(offset_s / OFFSET_STEP_S) * OFFSET_STEP_S, 6)


def _ruckig_release(q_c, qd_c, qdd_c, q_r, qd_r):
    """Ruckig's segment to (q_r, q̇_r), or None when it has none or leaves
    the rated limits (checked from its phases, as the transition checks it:
    Ruckig's own position extremes can miss a minimum)."""
    try:
        traj = ruckig_segment.to_release(q_c, qd_c, qdd_c, q_r, qd_r)
    except ruckig_segment.RuckigUnsolved:
        return None
    return traj if ruckig_segment.within_rated(traj) else None


def _duration(traj) -> float:
    return float("inf") if traj is None else float(traj.duration)


def library_choice(library: ReleaseLibrary, order: str, q_c, qd_c, qdd_c) -> ReleaseChoice | None:
    """`uct_library`: of the `LIBRARY_CANDIDATES` nearest entries, the one
    whose throw from (q_c, q̇_c) passes the limit check at the shortest
    release time (each entry at its own Δt_r or longer, on the offsets the
    candidates use and then in 50 ms steps: an entry planned at the edge of
    the limits for its own catch state often needs a little longer from a
    neighbouring one); the nearest of those at that time. None when none
    passes up to MAX_RELEASE_OFFSET_S."""
    index = library.nearest_indices(q_c, qd_c, LIBRARY_CANDIDATES)
    if order == "ruckig":
        for i in index:
            q_r, qd_r = library.q_r_rad[i], library.qd_r_radps[i]
            segment = _ruckig_release(q_c, qd_c, qdd_c, q_r, qd_r)
            if segment is not None:
                return ReleaseChoice(q_r, qd_r, float(segment.duration), 0.0, "library", segment)
        return None
    own = library.release_offset_s[index]
    Q_r, QD_r = library.q_r_rad[index], library.qd_r_radps[index]
    levels = _levels(tuple(sorted(set(own.tolist()))))
    # Every (level, entry) at once, the first FIRST_LEVELS levels first (they
    # hold the answer for most catch states); an entry counts from its own
    # release time up.
    for first, last in ((0, FIRST_LEVELS), (FIRST_LEVELS, len(levels))):
        tried = levels[first:last]
        if not tried:
            break
        loads, within = levels_load(stacked_bases(order, tried, library.tail_s), q_c, qd_c, Q_r, QD_r)
        ok = within & (loads <= THROW_SPEED_FRACTION) & (own[None, :] <= _column(tried))
        hits = np.argwhere(ok)  # row-major: the shortest level first, then the nearest entry
        if len(hits):
            level, k = hits[0]
            return ReleaseChoice(Q_r[k], QD_r[k], float(tried[level]), float(loads[level, k]), "library")
    return None


# `library_choice` evaluates this many of its release times first.
FIRST_LEVELS = 3


@functools.lru_cache(maxsize=1024)
def _column(levels: tuple[float, ...]) -> np.ndarray:
    """The release times as a column (L, 1), with the comparison's 1e-9 slack."""
    column = np.array(levels)[:, None] + 1e-9
    column.setflags(write=False)
    return column


@functools.lru_cache(maxsize=256)
def _levels(own: tuple[float, ...]) -> tuple[float, ...]:
    """The release times `library_choice` tries: the candidates' own, then in
    50 ms steps up to MAX_RELEASE_OFFSET_S."""
    levels = list(own)
    step = levels[-1] + 0.05
    while step <= MAX_RELEASE_OFFSET_S + 1e-9:
        levels.append(_grid(step))
        step += 0.05
    return tuple(levels)


def _shortest_offsets(order, tail_s, q_c, qd_c, Q_r, QD_r, starts_s) -> list:
    """For each release state (Q_r[e], Q̇_r[e]): (Δt_r, load), the shortest
    grid release time ≥ MIN at which its throw is within limits, by bisection
    below starts_s[e] (or a search upwards, in 50 ms steps, while that itself
    is not); None if none. The release states advance together: one
    evaluation per round, at most about log2(90) + 9 rounds."""
    n = len(Q_r)
    best: list = [None] * n
    lo = [MIN_RELEASE_OFFSET_S - OFFSET_STEP_S] * n  # infeasible sentinel
    hi = [_grid(s) for s in starts_s]
    probes = {e: hi[e] for e in range(n)}  # e → the release time tried next
    while probes:
        loads = _probe(order, tail_s, q_c, qd_c, Q_r, QD_r, probes)
        next_probes = {}
        for (e, offset), load in zip(probes.items(), loads, strict=True):
            if best[e] is None and load is None:  # still going up
                if _grid(offset + 0.05) <= MAX_RELEASE_OFFSET_S:
                    next_probes[e] = _grid(offset + 0.05)
                continue
            if load is None:
                lo[e] = offset
            else:
                hi[e], best[e] = offset, (offset, load)
            mid = _grid((lo[e] + hi[e]) / 2)
            if hi[e] - lo[e] > OFFSET_STEP_S + 1e-9 and mid not in (lo[e], hi[e]):
                next_probes[e] = mid
        probes = next_probes
    return best


def _probe(order, tail_s, q_c, qd_c, Q_r, QD_r, probes: dict) -> list:
    """The load of each probed release state at its release time (e → Δt_r),
    or None where the throw is over the limits."""
    index = list(probes)
    stacked = np.stack([throw_basis(order, offset, tail_s).stacked for offset in probes.values()])
    loads, within = pair_loads(stacked, q_c, qd_c, Q_r[index], QD_r[index])
    ok = within & (loads <= THROW_SPEED_FRACTION)
    return [load if good else None for load, good in zip(loads.tolist(), ok.tolist(), strict=True)]


# With `ruckig`, the null-space re-optimisation is tried for this many of the
# candidates, those whose own release velocity gives the shortest segments.
RUCKIG_REOPTIMISED = 2


def _online_ruckig_choice(library, q_c, qd_c, qdd_c, best):
    """`uct_online` with the `ruckig` segment: the shortest time-optimal
    segment to a candidate's release state, with its own q̇_r or, for the
    RUCKIG_REOPTIMISED best of those, q̇_r re-optimised in the null space."""
    timed = []
    for i in library.nearest_indices(q_c, qd_c, ONLINE_CANDIDATES):
        q_r, qd_r = library.q_r_rad[i], library.qd_r_radps[i]
        segment = _ruckig_release(q_c, qd_c, qdd_c, q_r, qd_r)
        timed.append((_duration(segment), int(i), qd_r, segment))
    timed.sort(key=lambda x: x[0])  # stable: the nearest first among equals
    tried = [row for row in timed if row[3] is not None]
    for _, i, qd_r, _ in tried[:RUCKIG_REOPTIMISED]:
        q_r = library.q_r_rad[i]
        basis = throw_basis("cubic", float(library.release_offset_s[i]), library.tail_s)
        qd_new = least_loaded_velocity(basis, q_c, qd_c, q_r, qd_r, iterations=6)[0]
        segment = _ruckig_release(q_c, qd_c, qdd_c, q_r, qd_new)
        tried.append((_duration(segment), i, qd_new, segment))
    for duration, i, qd_r, segment in tried:
        if segment is not None and (best is None or duration < best.release_offset_s):
            best = ReleaseChoice(library.q_r_rad[i], qd_r, duration, 0.0, "online", segment)
    return best


def online_choice(
    library: ReleaseLibrary, order: str, q_c, qd_c, qdd_c, *, fallback: ReleaseChoice | None = None,
) -> ReleaseChoice | None:
    """`uct_online`: the release optimised for (q_c, q̇_c), or `fallback`
    when the search finds nothing better."""
    q_c, qd_c, qdd_c = (np.asarray(x, float) for x in (q_c, qd_c, qdd_c))
    best = fallback
    if order == "ruckig":
        return _online_ruckig_choice(library, q_c, qd_c, qdd_c, best)
    tail = library.tail_s
    index = library.nearest_indices(q_c, qd_c, ONLINE_CANDIDATES)
    Q_r, QD_r = library.q_r_rad[index], library.qd_r_radps[index]
    shortest = _shortest_offsets(order, tail, q_c, qd_c, Q_r, QD_r, library.release_offset_s[index])
    for k, found in enumerate(shortest):
        if found is not None:
            choice = ReleaseChoice(Q_r[k], QD_r[k], found[0], found[1], "online")
            if best is None or choice.cost() < best.cost():
                best = choice
    # Shorter still, with the release velocity re-optimised in the null space
    # (at most NULL_SPACE_STEPS steps of OFFSET_STEP_S).
    for _ in range(NULL_SPACE_STEPS):
        if best is None:
            break
        offset = _grid(best.release_offset_s - OFFSET_STEP_S)
        if offset < MIN_RELEASE_OFFSET_S:
            break
        basis = throw_basis(order, offset, tail)
        qd_r, load = least_loaded_velocity(basis, q_c, qd_c, best.q_r_rad, best.qd_r_radps, iterations=6)
        if load > THROW_SPEED_FRACTION or not basis.load(q_c, qd_c, best.q_r_rad, qd_r)[1]:
            break
        best = ReleaseChoice(best.q_r_rad, qd_r, offset, load, "online")
    return best
