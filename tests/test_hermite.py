"""Hermite trajectories of eqs. (3)–(9) and the quintic: interpolation,
continuity, limit reports."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from catchthrow.planning.hermite import CubicHermiteTrajectory, QuinticHermiteTrajectory, hermite_basis
from catchthrow.robot.limits import POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS

finite = st.floats(-3.0, 3.0, allow_nan=False)


def knots(n_knots):
    return st.tuples(
        st.lists(st.floats(0.05, 1.0), min_size=n_knots - 1, max_size=n_knots - 1),
        arrays(float, (n_knots, 7), elements=finite),
        arrays(float, (n_knots, 7), elements=finite),
        arrays(float, (n_knots, 7), elements=finite),
    )


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 5).flatmap(knots))
def test_cubic_interpolates_every_knot_and_is_c1(data):
    dts, q, qd, _ = data
    t = np.concatenate([[0.0], np.cumsum(dts)])
    traj = CubicHermiteTrajectory(t, q, qd)
    np.testing.assert_allclose(traj.position(t), q, atol=1e-9)
    np.testing.assert_allclose(traj.velocity(t), qd, atol=1e-9)
    # Left and right limits at interior knots agree in q and q̇ (C¹).
    for k in range(1, len(t) - 1):
        eps = 1e-7
        np.testing.assert_allclose(traj.position(t[k] - eps), traj.position(t[k] + eps), atol=1e-5)
        np.testing.assert_allclose(traj.velocity(t[k] - eps), traj.velocity(t[k] + eps), atol=1e-4 * (1 + np.abs(q).max() / min(dts) ** 2))


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 5).flatmap(knots))
def test_quintic_interpolates_q_qd_qdd_and_is_c2(data):
    dts, q, qd, qdd = data
    t = np.concatenate([[0.0], np.cumsum(dts)])
    traj = QuinticHermiteTrajectory(t, q, qd, qdd)
    np.testing.assert_allclose(traj.position(t), q, atol=1e-8)
    np.testing.assert_allclose(traj.velocity(t), qd, atol=1e-7)
    np.testing.assert_allclose(traj.acceleration(t), qdd, atol=1e-5 * (1 + np.abs(q).max() / min(dts) ** 3))


def test_cubic_matches_the_papers_basis_form():
    """Eq. (5) with the basis of eqs. (6)–(9), evaluated literally."""
    rng = np.random.default_rng(1)
    q0, q1, v0, v1 = rng.normal(size=(4, 7))
    dt = 0.45
    traj = CubicHermiteTrajectory([0.0, dt], [q0, q1], [v0, v1])
    s = np.linspace(0, 1, 11)
    h00, h10, h01, h11 = hermite_basis(s)
    expected = h00[:, None] * q0 + h10[:, None] * dt * v0 + h01[:, None] * q1 + h11[:, None] * dt * v1
    np.testing.assert_allclose(traj.position(s * dt), expected, atol=1e-12)


def test_cubic_has_an_acceleration_jump_at_interior_knots_quintic_does_not():
    q = np.array([np.zeros(7), np.full(7, 0.5), np.full(7, 0.6)])
    qd = np.array([np.zeros(7), np.full(7, 1.0), np.zeros(7)])
    t = [0.0, 0.45, 0.6]
    cubic = CubicHermiteTrajectory(t, q, qd)
    quintic = QuinticHermiteTrajectory(t, q, qd)
    eps = 1e-9
    jump_cubic = np.abs(cubic.acceleration(0.45 - eps) - cubic.acceleration(0.45 + eps)).max()
    jump_quintic = np.abs(quintic.acceleration(0.45 - eps) - quintic.acceleration(0.45 + eps)).max()
    assert jump_cubic > 1.0
    assert jump_quintic < 1e-5


def test_limit_check_reports_joint_segment_and_excess():
    q0 = np.zeros(7)
    q1 = q0.copy()
    q1[4] = 2.0  # joint 5 must move 2 rad in 0.45 s from rest: > 2.27 rad/s peak
    traj = CubicHermiteTrajectory([0.0, 0.45], [q0, q1], [np.zeros(7), np.zeros(7)])
    v = traj.limit_violations(POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS)
    assert [(x.kind, x.joint, x.segment) for x in v] == [("velocity", 4, 0)]
    # Peak of a rest-to-rest cubic is 1.5 Δq / T at mid-segment.
    assert abs(v[0].value - 1.5 * 2.0 / 0.45) < 1e-3
    assert abs(v[0].t_s - 0.225) < 3e-3
    assert abs(v[0].excess - (1.5 * 2.0 / 0.45 - VELOCITY_LIMIT_RADPS[4])) < 1e-3
    assert "joint 5 velocity" in v[0].describe()
    # A gentle move has no violation.
    ok = CubicHermiteTrajectory([0.0, 0.45], [q0, q1 * 0.1], [np.zeros(7), np.zeros(7)])
    assert ok.limit_violations(POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS) == []


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.lists(st.floats(-0.9, 0.9), min_size=7, max_size=7),
    st.sampled_from([0.0, 0.05, 0.145, 0.3]),
    st.sampled_from(["cubic", "quintic"]),
)
def test_sequential_stop_is_within_rated_acceleration(q_c, speed_fraction, rest_s, order):
    from catchthrow.planning.release import FixedRelease, ReleaseState
    from catchthrow.planning.throw import sequential_trajectory
    from catchthrow.robot.limits import ACCELERATION_LIMIT_RADPS2, VELOCITY_LIMIT_RADPS

    q_c = np.asarray(q_c)
    qd_c = np.asarray(speed_fraction) * VELOCITY_LIMIT_RADPS
    rel = ReleaseState(list(q_c + 0.3), list(0.5 * VELOCITY_LIMIT_RADPS), [0, 0, 1], [1, 0, 1], [2, 0, 0], 0.5, 0.5, 0.0)
    fixed = FixedRelease(rel, list(q_c + 0.4), [0.0] * 7, 0.45, 0.60, 0.9, 1, 1)
    traj, t_stop, t_throw = sequential_trajectory(order, 1.0, q_c, qd_c, fixed, rest_s)
    assert t_throw - t_stop == pytest.approx(rest_s)
    ts = np.linspace(1.0, t_stop, 201)[:-1]  # at t_stop itself the next segment begins
    qdd = traj.acceleration(ts)
    assert np.all(np.abs(qdd) <= ACCELERATION_LIMIT_RADPS2 * (1 + 1e-6))
    if order == "cubic":
        np.testing.assert_allclose(qdd[1:-1], np.broadcast_to(qdd[1], qdd[1:-1].shape), atol=1e-9)  # constant
    np.testing.assert_allclose(traj.velocity(1.0), qd_c, atol=1e-12)  # C¹ at t_c
    np.testing.assert_allclose(traj.velocity(t_stop), 0.0, atol=1e-12)
    if rest_s > 0:
        mid = np.linspace(t_stop, t_throw, 7)
        np.testing.assert_allclose(traj.velocity(mid), 0.0, atol=1e-12)
        np.testing.assert_allclose(traj.position(mid), np.broadcast_to(traj.position(t_stop), (7, 7)), atol=1e-12)
    np.testing.assert_allclose(traj.position(t_throw + 0.45), fixed.release.q_r_rad, atol=1e-12)
