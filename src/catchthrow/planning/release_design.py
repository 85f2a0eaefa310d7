"""The offline release for a set of catch states: the min-max problem
(`ReleaseProblem`: the gentlest release whose throws from every catch state
stay within the limits and land on the target) and the paper's fixed
(q_r, q̇_r, q_f, q̇_f) for `uct` (`plan_fixed_release`), chosen so that the
throws from as many design catch states as it can suit are as gentle as
they can be, within `speed_fraction_max` of rated speed.

Pure math (numpy/scipy, no Drake systems).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from catchthrow import seeds
from catchthrow.planning.hermite import CubicHermiteTrajectory
from catchthrow.planning.release import (
    POSITION_MARGIN_RAD,
    BallPointKinematics,
    FixedRelease,
    final_state,
    initial_guess,
    landing_residual,
    release_state,
    throw_trajectory,
)
from catchthrow.robot.limits import POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS


def _cubic_throw(q_c, qd_c, q_r, qd_r, release_offset_s, final_offset_s):
    """The design's cubic throw from (q_c, q̇_c) at t = 0 through (q_r, q̇_r)."""
    return throw_trajectory(CubicHermiteTrajectory, 0.0, q_c, qd_c, q_r, qd_r, release_offset_s, final_offset_s)


def _throw_bounds_affine(
    catch_states, release_offset_s, final_offset_s, tau, order_cls=CubicHermiteTrajectory, acceleration_scale=None
):
    """(G, h) with G x + h ≥ 0 ⇔ every design throw within |q̇_j| ≤ s q̇max_j
    and |q_j| ≤ rated limit at the sample times tau, for
    x = (q_r, q̇_r / q̇max, s). With `acceleration_scale` (7,), also
    |q̈_j| · acceleration_scale_j ≤ s (the throw's load, planning.throw_eval).

    A Hermite is linear in its knot values, so a throw's velocity and
    position at a fixed time are affine in (q_r, q̇_r) (q_f = q_r + q̇_r
    tail/2 is linear too), joint by joint with the same coefficients: the
    constraints are linear, and their Jacobian is constant. A catch state
    enters only the offset: each row's G is the same for every state, so
    the rows of all the states together are one row per sample with the
    least offset of any state, the same set of x (and for N states N times
    fewer rows for SLSQP's subproblem to carry).
    """
    z, one = np.zeros(7), np.ones(7)

    def sampled(q_c, qd_c, q_r, qd_r):
        tr = throw_trajectory(order_cls, 0.0, q_c, qd_c, q_r, qd_r, release_offset_s, final_offset_s)
        return tr.velocity(tau), tr.position(tau), tr.acceleration(tau)  # (n_tau, 7) each

    v_q, p_q, a_q = (a[:, 0] for a in sampled(z, z, one, z))  # d/dq_r,j
    v_u, p_u, a_u = (a[:, 0] for a in sampled(z, z, z, one))  # d/dq̇_r,j
    lim_q = POSITION_LIMIT_RAD  # what the trial checks; q_r itself keeps the margin (bounds)
    n_tau = len(tau)
    rows_G = []
    for j in range(7):
        # velocity / rated as a function of x
        gv = np.zeros((n_tau, 15))
        gv[:, j] = v_q / VELOCITY_LIMIT_RADPS[j]
        gv[:, 7 + j] = v_u  # q̇_r,j = u_j q̇max_j, divided by q̇max_j again
        gp = np.zeros((n_tau, 15))
        gp[:, j] = p_q / lim_q[j]
        gp[:, 7 + j] = p_u * VELOCITY_LIMIT_RADPS[j] / lim_q[j]
        s_col = np.zeros((n_tau, 15))
        s_col[:, 14] = 1.0
        rows_G += [s_col - gv, s_col + gv, -gp, gp]
        if acceleration_scale is not None:
            ga = np.zeros((n_tau, 15))
            ga[:, j] = a_q * acceleration_scale[j]
            ga[:, 7 + j] = a_u * VELOCITY_LIMIT_RADPS[j] * acceleration_scale[j]
            rows_G += [s_col - ga, s_col + ga]

    def offsets(q_c, qd_c):
        v0, p0, a0 = sampled(q_c, qd_c, z, z)
        rows_h = []
        for j in range(7):
            hv, hp = v0[:, j] / VELOCITY_LIMIT_RADPS[j], p0[:, j] / lim_q[j]
            rows_h += [-hv, hv, 1 - hp, 1 + hp]
            if acceleration_scale is not None:
                ha = a0[:, j] * acceleration_scale[j]
                rows_h += [-ha, ha]
        return np.concatenate(rows_h)

    return np.vstack(rows_G), np.min([offsets(q_c, qd_c) for q_c, qd_c in catch_states], axis=0)


def throw_speed_ratios(q_r, qd_r, catch_states, release_offset_s, final_offset_s) -> np.ndarray:
    """Peak |q̇_j| / q̇max_j of the cubic throw from each catch state."""
    return np.array(
        [
            _cubic_throw(q_c, qd_c, q_r, qd_r, release_offset_s, final_offset_s).peak_speed_ratio(VELOCITY_LIMIT_RADPS)
            for q_c, qd_c in catch_states
        ]
    )


class ReleaseProblem:
    """The min-max release problem for a set of catch states.

    Variables x = (q_r, q̇_r / q̇max, s). min s  s.t. every throw from the
    states (Hermite of `order_cls` with knots at release_offset_s and
    final_offset_s) has |q̇_j(t)| ≤ s q̇max_j and |q_j(t)| ≤ rated (sampled
    at `tau`), q_r within the rated limits less 5°, |q̇_r,j| ≤
    speed_fraction_max q̇max_j, the ball lands on the target (eq. 11) and is
    released at least min_release_height_m above the target plane. With
    `acceleration_scale`, also |q̈_j(t)| acceleration_scale_j ≤ s (the release
    library's throw load, planning.throw_eval). SLSQP; the throw constraints
    are affine (`_throw_bounds_affine`), the landing and the height are not.
    """

    def __init__(
        self,
        base_m,
        target_m,
        *,
        release_offset_s: float,
        final_offset_s: float,
        speed_fraction_max: float,
        min_release_height_m: float = 0.3,
        order_cls=CubicHermiteTrajectory,
        samples: tuple[int, int] = (24, 8),
        acceleration_scale=None,
    ):
        self.base_m, self.target_m = np.asarray(base_m, float), np.asarray(target_m, float)
        self.release_offset_s, self.final_offset_s = release_offset_s, final_offset_s
        self.min_release_height_m = min_release_height_m
        self.order_cls = order_cls
        self.acceleration_scale = acceleration_scale
        tail = final_offset_s - release_offset_s
        n_throw, n_tail = samples
        self.tau = np.concatenate(
            [np.linspace(0, release_offset_s, n_throw), release_offset_s + np.linspace(0, tail, n_tail)[1:]]
        )
        if acceleration_scale is not None:
            # The throw segment's own acceleration at t_r (it jumps there for
            # the cubic; τ = Δt_r itself evaluates the tail's).
            self.tau = np.sort(np.append(self.tau, release_offset_s - 1e-9))
        lim_q = POSITION_LIMIT_RAD - POSITION_MARGIN_RAD
        f = speed_fraction_max
        self.bounds = [(-x, x) for x in lim_q] + [(-f, f)] * 7 + [(0.0, 3.0)]
        self._point = BallPointKinematics()

    def height(self, x):
        p = self._point(x[:7])[0]
        return np.array([p[2] + self.base_m[2] - self.target_m[2] - self.min_release_height_m])

    def landing(self, x):
        return landing_residual(x[:7], x[7:14] * VELOCITY_LIMIT_RADPS, self.base_m, self.target_m, self._point)

    def solve(self, states, x0, *, maxiter: int = 200, ftol: float = 1e-9):
        """The solution x, or None when SLSQP ends infeasible."""
        G, h = _throw_bounds_affine(
            states, self.release_offset_s, self.final_offset_s, self.tau, self.order_cls, self.acceleration_scale
        )
        res = minimize(
            lambda x: x[14],
            x0,
            jac=lambda x: np.eye(15)[14],
            method="SLSQP",
            bounds=self.bounds,
            constraints=[
                {"type": "eq", "fun": self.landing},
                {"type": "ineq", "fun": lambda x: G @ x + h, "jac": lambda x: G},
                {"type": "ineq", "fun": self.height},
            ],
            options={"maxiter": maxiter, "ftol": ftol},
        )
        x = res.x
        if np.max(np.abs(self.landing(x))) > 1e-7 or np.min(G @ x + h) < -1e-6 or self.height(x)[0] < -1e-6:
            return None
        return x


def release_x(q_r, qd_r, speed_ratio: float = 1.0) -> np.ndarray:
    """The problem's variables for a release state."""
    return np.concatenate([np.asarray(q_r, float), np.asarray(qd_r, float) / VELOCITY_LIMIT_RADPS, [speed_ratio]])


def release_of(x) -> tuple[np.ndarray, np.ndarray]:
    """(q_r, q̇_r) of the problem's variables."""
    return np.asarray(x[:7]), np.asarray(x[7:14]) * VELOCITY_LIMIT_RADPS


def plan_fixed_release(
    base_m,
    target_m,
    catch_states: list[tuple[np.ndarray, np.ndarray]],
    *,
    release_offset_s: float,
    final_offset_s: float,
    speed_fraction_max: float,
    ratio_target: float = 0.95,
    min_covered_fraction: float = 0.5,
    min_release_height_m: float = 0.3,
    starts: int = 12,
    seed: int = 0,
) -> FixedRelease | None:
    """Offline (q_r, q̇_r) for `uct`: lands on the target, and suits as many
    of the design catch states (q_c, q̇_c) as it can.

    Min-max first: min s  s.t. every design throw's |q̇_j(t)| ≤ s q̇max_j
    (sampled), positions within the rated limits (q_r within them less 5°), |q̇_r,j| ≤
    speed_fraction_max q̇max_j, landing = target, release height ≥
    min_release_height_m. SLSQP, multi-start from the catch states and
    seeded perturbations of them. Then, while the worst throw needs more
    than `ratio_target` of rated speed, the catch state it comes from is
    dropped and the problem solved again from the last solution (while at
    least `min_covered_fraction` of the states remain); of the solutions
    met on the way, the one that suits the most design
    states wins (throw within `ratio_target` of rated speed and within the
    position limits; on a tie the least trimmed, so when the target is out
    of reach, e.g. below the release speed every throw passes through, the
    min-max release stands). Each drop is solved from the last solution;
    the sets met on the way (larger than the winner's) and the winner's own
    are then solved again as designs of their own, so that a path rounding
    turned to a worse optimum does not decide the release. One state that no single release suits would otherwise
    set the release for all the others, and a release that suits most
    catches is worth more than one that suits none of them well. If the
    full set is infeasible (a catch state close to a joint stop and moving
    towards it), the set is grown greedily from the first state feasible on
    its own.
    """
    base_m, target_m = np.asarray(base_m, float), np.asarray(target_m, float)
    def fresh_starts():
        return seeds.rng("release_starts", seed, 0)

    rng = fresh_starts()
    tail = final_offset_s - release_offset_s
    lim_q = POSITION_LIMIT_RAD - POSITION_MARGIN_RAD
    problem = ReleaseProblem(
        base_m,
        target_m,
        release_offset_s=release_offset_s,
        final_offset_s=final_offset_s,
        speed_fraction_max=speed_fraction_max,
        min_release_height_m=min_release_height_m,
    )
    f = speed_fraction_max
    solve = problem.solve

    def multistart(states, rng=rng):
        best = None
        angles = np.deg2rad(np.linspace(-10, 70, 17))
        for k in range(starts):
            q_c, qd_c = states[k % len(states)]
            q0 = np.clip(q_c + (rng.normal(scale=0.4, size=7) if k >= len(states) else 0), -lim_q, lim_q)
            qd0 = initial_guess(q0, base_m, target_m, angles)
            if qd0 is None:
                continue
            u0 = np.clip(qd0 / VELOCITY_LIMIT_RADPS, -f, f)
            x = solve(states, np.concatenate([q0, u0, [1.0]]))
            if x is not None and (best is None or x[14] < best[14]):
                best = x
        return best

    def n_suited(x) -> int:
        """How many design states the release x suits: the throw within
        `ratio_target` of rated speed and within the position limits."""
        q_r, qd_r = x[:7], x[7:14] * VELOCITY_LIMIT_RADPS
        return sum(
            not _cubic_throw(q_c, qd_c, q_r, qd_r, release_offset_s, final_offset_s).limit_violations(
                POSITION_LIMIT_RAD, ratio_target * VELOCITY_LIMIT_RADPS
            )
            for q_c, qd_c in catch_states
        )

    covered = list(catch_states)
    best = multistart(covered)
    if best is None:
        # Some state admits no throw within the position limits at all (a
        # catch close to a stop, moving towards it): grow the set from the
        # first state that is feasible on its own instead, keeping each
        # state that leaves the problem feasible.
        first = None
        for k, state in enumerate(catch_states):
            best = multistart([state])
            if best is not None:
                first = k
                break
        if first is None:
            return None
        covered = [catch_states[first]]
        for state in catch_states[first + 1 :]:
            x = solve(covered + [state], best)
            if x is not None:
                covered, best = covered + [state], x
    kept = (n_suited(best), best, covered)
    trail = []  # the sets after each drop, largest first
    while len(covered) - 1 >= min_covered_fraction * len(catch_states):
        ratios = throw_speed_ratios(best[:7], best[7:14] * VELOCITY_LIMIT_RADPS, covered, release_offset_s, final_offset_s)
        if ratios.max() <= ratio_target:
            break
        worst = int(np.argmax(ratios))
        x = solve(covered[:worst] + covered[worst + 1 :], best)
        if x is None:
            break
        covered, best = covered[:worst] + covered[worst + 1 :], x
        trail.append(covered)
        suits = n_suited(best)
        if suits > kept[0]:
            kept = (suits, best, covered)
    # Each drop was solved from the last solution, a path that rounding can
    # turn to a worse optimum (one BLAS thread against two: a kept state's
    # throw at 0.835 of rated speed against 0.827, and one more state
    # dropped). The sets met on the way, largest first, solved again as
    # designs of their own (the starts a first multistart draws), while they
    # are larger than the kept one: the first that suits more states wins;
    # then the kept set's own, if better and suiting as many.
    for states in trail:
        if len(states) <= len(kept[2]):
            break
        x = multistart(states, fresh_starts())
        if x is not None and n_suited(x) > kept[0]:
            kept = (n_suited(x), x, states)
            break
    suits, best, covered = kept
    if len(covered) < len(catch_states):
        again = multistart(covered, fresh_starts())
        if again is not None and again[14] < best[14] and n_suited(again) >= suits:
            best = again
    # The release that suits the most design states (the least trimmed on ties).
    q_r, qd_r = best[:7], best[7:14] * VELOCITY_LIMIT_RADPS
    q_f, qd_f = final_state(q_r, qd_r, tail)
    return FixedRelease(
        release=release_state(q_r, qd_r, base_m, target_m),
        q_f_rad=q_f.tolist(),
        qd_f_radps=qd_f.tolist(),
        release_offset_s=release_offset_s,
        final_offset_s=final_offset_s,
        nominal_throw_speed_ratio=float(throw_speed_ratios(q_r, qd_r, covered, release_offset_s, final_offset_s).max()),
        design_states_covered=suits,
        design_states_total=len(catch_states),
    )
