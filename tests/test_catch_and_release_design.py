"""Pure-math pieces of the catch motion and the offline release design."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from threadpoolctl import threadpool_limits

from catchthrow.planning.catch import FOLLOW_THROUGH_S, catch_motion, tilted_axis
from catchthrow.planning.hermite import CubicHermiteTrajectory
from catchthrow.planning.release import release_state, throw_trajectory
from catchthrow.planning.release_design import _throw_bounds_affine, plan_fixed_release, throw_speed_ratios
from catchthrow.robot import kinematics
from catchthrow.robot.limits import POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS

joint_vec = arrays(np.float64, 7, elements=st.floats(-1.5, 1.5))


@settings(max_examples=60, deadline=None)
@given(q0=joint_vec, q1=joint_vec, v0=joint_vec, v1=joint_vec, lead=st.floats(0.15, 0.8), a=st.floats(0.05, 0.5))
def test_trapezoid_catch_motion_meets_the_intercept_c1_with_linear_ramps(q0, q1, v0, v1, lead, a):
    tr = catch_motion(0.0, q0, v0, lead, q1, v1, a)
    np.testing.assert_allclose(tr.position(0.0), q0, atol=1e-9)
    np.testing.assert_allclose(tr.velocity(0.0), v0, atol=1e-9)
    np.testing.assert_allclose(tr.position(lead), q1, atol=1e-9)
    np.testing.assert_allclose(tr.velocity(lead), v1, atol=1e-9)
    np.testing.assert_allclose(tr.velocity(lead + FOLLOW_THROUGH_S), 0.0, atol=1e-9)
    # C¹ everywhere: velocity continuous across every knot.
    acc_max = np.abs(tr.acceleration(np.linspace(0, lead + FOLLOW_THROUGH_S, 501))).max()
    for t in tr.times_s[1:-1]:
        np.testing.assert_allclose(tr.velocity(t - 1e-9), tr.velocity(t + 1e-9), atol=1e-8 * (1 + acc_max))
    # Constant acceleration on each ramp (each phase is a quadratic).
    for t_lo, t_hi in [(0.0, a * lead), ((1 - a) * lead, lead)]:
        acc = tr.acceleration(np.linspace(t_lo, t_hi, 7)[1:-1])
        np.testing.assert_allclose(acc, acc[0][None, :].repeat(len(acc), 0), atol=1e-6 * (1 + np.abs(acc).max()))


def test_trapezoid_from_rest_peaks_at_mean_over_one_minus_a_below_the_cubic():
    q0, q1 = np.zeros(7), np.full(7, 0.6)
    T = 0.5
    cubic = catch_motion(0.0, q0, np.zeros(7), T, q1, np.zeros(7), 0.0)
    trap = catch_motion(0.0, q0, np.zeros(7), T, q1, np.zeros(7), 0.25)
    t = np.linspace(0, T, 2001)
    mean = 0.6 / T
    assert np.isclose(np.abs(cubic.velocity(t)).max(), 1.5 * mean, rtol=1e-4)
    assert np.isclose(np.abs(trap.velocity(t)).max(), mean / 0.75, rtol=1e-9)
    # and its peak acceleration is lower than the cubic's 6 Δq / T²
    assert np.abs(trap.acceleration(t)).max() < np.abs(cubic.acceleration(t)).max()


@settings(max_examples=50, deadline=None)
@given(
    a=arrays(np.float64, 3, elements=st.floats(-1, 1)).filter(lambda v: np.linalg.norm(v) > 0.1),
    b=arrays(np.float64, 3, elements=st.floats(-1, 1)).filter(lambda v: np.linalg.norm(v) > 0.1),
    tilt_deg=st.floats(-40, 40),
)
def test_tilted_axis_turns_by_the_tilt_in_the_plane_towards_the_second_vector(a, b, tilt_deg):
    a = a / np.linalg.norm(a)
    if np.linalg.norm(np.cross(a, b)) < 1e-3 * np.linalg.norm(b):
        return
    out = tilted_axis(a, b, np.deg2rad(tilt_deg))
    assert np.isclose(np.linalg.norm(out), 1.0)
    angle_deg = np.degrees(np.arctan2(np.linalg.norm(np.cross(a, out)), a @ out))
    assert np.isclose(angle_deg, abs(tilt_deg), atol=1e-6)
    assert abs(np.cross(a, b) @ out) < 1e-9  # stays in the plane of a and b
    if abs(tilt_deg) > 1:  # positive turns towards b
        b_perp = b - (b @ a) * a
        assert np.sign(out @ b_perp) == np.sign(tilt_deg)


def test_tilted_axis_without_a_plane_gives_no_tilted_candidate():
    a = np.array([0.0, 1.0, 0.0])
    assert tilted_axis(a, 2 * a, np.deg2rad(20)) is None
    assert tilted_axis(a, 2 * a, 0.0) is a


def test_throw_bounds_are_the_sampled_throws_exactly():
    rng = np.random.default_rng(1)
    states = [(rng.normal(size=7) * 0.5, rng.normal(size=7)) for _ in range(3)]
    tau = np.linspace(0, 0.6, 11)
    G, h = _throw_bounds_affine(states, 0.45, 0.6, tau)
    x = np.concatenate([rng.normal(size=7) * 0.5, rng.normal(size=7) * 0.5, [0.7]])
    lim = POSITION_LIMIT_RAD
    direct = []  # per state: the margins of every sampled limit
    for q_c, qd_c in states:
        tr = throw_trajectory(CubicHermiteTrajectory, 0, q_c, qd_c, x[:7], x[7:14] * VELOCITY_LIMIT_RADPS, 0.45, 0.6)
        V, P = tr.velocity(tau) / VELOCITY_LIMIT_RADPS, tr.position(tau) / lim
        rows = []
        for j in range(7):
            rows += [x[14] - V[:, j], x[14] + V[:, j], 1 - P[:, j], 1 + P[:, j]]
        direct.append(np.concatenate(rows))
    # One row per sampled limit, the tightest of the states': G x + h ≥ 0 exactly where every throw is within.
    assert G.shape == (len(direct[0]), 15)
    np.testing.assert_allclose(G @ x + h, np.min(direct, axis=0), atol=1e-12)
    for k, state in enumerate(states):
        G_k, h_k = _throw_bounds_affine([state], 0.45, 0.6, tau)
        np.testing.assert_array_equal(G_k, G)
        np.testing.assert_allclose(G_k @ x + h_k, direct[k], atol=1e-12)


def test_fixed_release_drops_a_catch_state_no_release_suits_and_serves_the_rest():
    # On one BLAS thread, as every design is computed (planning/design.py):
    # there the drops' warm-started path ends at a worse optimum, which only
    # the kept sets' fresh solves recover.
    with threadpool_limits(limits=1, user_api="blas"):
        _drops_a_catch_state_no_release_suits_and_serves_the_rest()


def _drops_a_catch_state_no_release_suits_and_serves_the_rest():
    base, target = np.zeros(3), np.array([1.3, 0.0, 0.0])
    q_a = np.array([1.3, 0.6, 0.3, -1.4, 0.9, -1.9, 0.0])  # near the default ready posture
    near = [(q_a + d, np.zeros(7)) for d in np.linspace(-0.05, 0.05, 4)[:, None] * np.ones(7)]
    far = (q_a + np.array([0.0, 0.0, 0.0, 1.1, 0.0, 0.0, 0.0]), np.zeros(7))  # elbow 1.1 rad away
    kw = dict(release_offset_s=0.45, final_offset_s=0.6, speed_fraction_max=0.95, seed=0)
    alone = plan_fixed_release(base, target, near, ratio_target=10.0, **kw)
    assert alone is not None
    target_ratio = alone.nominal_throw_speed_ratio + 0.02
    together = plan_fixed_release(base, target, near + [far], ratio_target=10.0, **kw)  # min-max, no dropping
    assert together.nominal_throw_speed_ratio > target_ratio  # the far state spoils the others
    fixed = plan_fixed_release(base, target, near + [far], ratio_target=target_ratio, **kw)
    ratios = throw_speed_ratios(fixed.release.q_r_rad, fixed.release.qd_r_radps, near + [far], 0.45, 0.6)
    assert ratios[-1] > target_ratio and np.all(ratios[:-1] <= target_ratio)
    assert fixed.design_states_covered == 4 and fixed.design_states_total == 5
    # A target below what the release speed itself allows (every throw passes
    # through q̇_r) drops nothing: the min-max release stands.
    floor = plan_fixed_release(base, target, near + [far], ratio_target=0.05, **kw)
    np.testing.assert_allclose(floor.release.q_r_rad, together.release.q_r_rad, atol=1e-9)
    assert floor.design_states_covered == 0
    # it still lands on the target (eq. 11 from the release state), from high enough
    again = release_state(fixed.release.q_r_rad, fixed.release.qd_r_radps, base, target)
    assert again.landing_error_m < 1e-6
    assert kinematics.point_position(np.array(fixed.release.q_r_rad))[2] >= 0.3 - 1e-6
