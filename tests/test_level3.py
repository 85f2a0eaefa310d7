"""Level 3: the ruckig segment, the release library, the online release."""

import dataclasses as dc
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catchthrow.planning import online_release, ruckig_segment
from catchthrow.planning.hermite import CubicHermiteTrajectory, QuinticHermiteTrajectory
from catchthrow.planning.release import release_state
from catchthrow.planning.release_library import build_library
from catchthrow.planning.throw import ThrowPlan, plan_level3_throw
from catchthrow.planning.throw_eval import least_loaded_velocity, levels_load, throw_basis
from catchthrow.robot import kinematics
from catchthrow.robot.limits import (
    POSITION_LIMIT_RAD,
    THROW_ACCELERATION_LIMIT_RADPS2,
    THROW_SPEED_FRACTION,
    VELOCITY_LIMIT_RADPS,
)


@pytest.fixture(scope="module")
def small_library(scenario, design):
    """A library of the design's first 10 catch states (a few seconds to build)."""
    th = scenario.throw
    return build_library(
        design.catch_states[:10], design.fixed_release, scenario.base_position_m(), scenario.landing_aim_m(),
        order="cubic", tail_s=th.final_offset_s - th.release_offset_s, speed_fraction_max=th.release_speed_fraction_max,
    )


def test_ruckig_throw_meets_its_boundary_states_within_its_limits(design):
    fixed = design.fixed_release
    q_r, qd_r = np.array(fixed.release.q_r_rad), np.array(fixed.release.qd_r_radps)
    for q_c, qd_c in design.catch_states[:5]:
        qdd_c = np.full(7, 0.3)
        traj, t_r = ruckig_segment.ruckig_throw(1.0, q_c, qd_c, qdd_c, q_r, qd_r)
        np.testing.assert_allclose(traj.position(1.0), q_c, atol=1e-9)
        np.testing.assert_allclose(traj.velocity(1.0), qd_c, atol=1e-9)
        np.testing.assert_allclose(traj.acceleration(1.0), qdd_c, atol=1e-6)
        np.testing.assert_allclose(traj.position(t_r), q_r, atol=1e-7)
        np.testing.assert_allclose(traj.velocity(t_r), qd_r, atol=1e-7)
        np.testing.assert_allclose(traj.velocity(traj.end_time_s), 0.0, atol=1e-7)
        assert abs((t_r - 1.0) / ruckig_segment.CONTROL_PERIOD_S - round((t_r - 1.0) / ruckig_segment.CONTROL_PERIOD_S)) < 1e-6
        t = np.linspace(traj.start_time_s, traj.end_time_s, 4001)
        assert np.all(np.abs(traj.velocity(t)) <= THROW_SPEED_FRACTION * VELOCITY_LIMIT_RADPS + 1e-6)
        assert np.all(np.abs(traj.acceleration(t)) <= THROW_ACCELERATION_LIMIT_RADPS2 + 1e-6)


def test_ruckig_conversion_matches_ruckig_everywhere(design):
    """The piecewise cubic is Ruckig's own trajectory, not an approximation of it."""
    fixed = design.fixed_release
    q_c, qd_c = design.catch_states[0]
    raw = ruckig_segment.to_release(q_c, qd_c, np.zeros(7), fixed.release.q_r_rad, fixed.release.qd_r_radps)
    ours = ruckig_segment.chain(0.0, [raw])
    for t in np.random.default_rng(0).uniform(0, raw.duration, 200):
        p, v, a = raw.at_time(float(t))
        np.testing.assert_allclose(ours.position(t), p, atol=1e-9)
        np.testing.assert_allclose(ours.velocity(t), v, atol=1e-9)
        np.testing.assert_allclose(ours.acceleration(t), a, atol=1e-7)


def _perturbed_ruckig_throws(design, n, seed):
    """Ruckig throws from catch states far off the design's (positions off by
    0.3 rad, some beyond their limit; speeds up to 99.9 % of rated; large
    accelerations: brake phases in most), to the fixed release."""
    fixed = design.fixed_release
    q_r, qd_r = np.array(fixed.release.q_r_rad), np.array(fixed.release.qd_r_radps)
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        q_c, qd_c = design.catch_states[k % len(design.catch_states)]
        q = q_c + rng.normal(scale=0.3, size=7)
        qd = np.clip(qd_c + rng.normal(scale=0.4, size=7) * VELOCITY_LIMIT_RADPS, -0.999 * VELOCITY_LIMIT_RADPS,
                     0.999 * VELOCITY_LIMIT_RADPS)
        try:
            out.append(ruckig_segment.ruckig_throw(0.0, q, qd, rng.normal(scale=20, size=7), q_r, qd_r)[0])
        except ruckig_segment.RuckigUnsolved:
            pass
    return out


def test_ruckig_profile_check_agrees_with_the_exact_cubic_check(design):
    """The check at the transition reads Ruckig's phases; it answers as the
    exact check of the converted cubic does, for the rated limits and
    tighter ones, and the playback evaluates as the cubic does."""
    throws = _perturbed_ruckig_throws(design, 600, seed=1)
    braking = sum(any(p.brake.duration > 0 for p in t._parts[0].profiles[0]) for t in throws)
    assert braking > 100
    outcomes = set()
    rng = np.random.default_rng(3)
    for traj in throws:
        for scale in (1.0, 0.9, 0.8):
            fast = traj.within_limits(POSITION_LIMIT_RAD, scale * VELOCITY_LIMIT_RADPS)
            exact = not traj.pieces.exact_limit_violations(POSITION_LIMIT_RAD, scale * VELOCITY_LIMIT_RADPS)
            assert fast == exact
            outcomes.add(fast)
        for t in rng.uniform(traj.start_time_s, traj.end_time_s, 3):
            np.testing.assert_allclose(traj.position(t), traj.pieces.position(t), atol=1e-9)
            np.testing.assert_allclose(traj.velocity(t), traj.pieces.velocity(t), atol=1e-9)
    assert outcomes == {True, False}


def test_ruckig_profile_check_does_not_trust_ruckigs_position_extrema(design):
    """Ruckig's `position_extrema` misses some joints' minima (ruckig 0.19.4);
    the check finds them from the phases, as the exact cubic check does."""
    missed = 0
    for traj in _perturbed_ruckig_throws(design, 3000, seed=1):
        first = traj._parts[0]
        violations = traj.pieces.exact_limit_violations(POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS)
        in_first = [v for v in violations if v.kind == "position" and v.t_s < first.duration]
        if ruckig_segment.within_position_limits(first) and in_first:
            missed += 1
            assert not traj.within_limits(POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS)
    assert missed >= 1


def test_ruckig_conversion_refuses_a_missing_breakpoint(design, monkeypatch):
    """The conversion's own check fails when a jerk change falls inside a piece."""
    fixed = design.fixed_release
    q_c, qd_c = design.catch_states[0]
    raw = ruckig_segment.to_release(q_c, qd_c, np.zeros(7), fixed.release.q_r_rad, fixed.release.qd_r_radps)
    every = ruckig_segment._breakpoints(raw)
    monkeypatch.setattr(ruckig_segment, "_breakpoints", lambda traj: np.delete(every, len(every) // 2))
    with pytest.raises(RuntimeError, match="conversion failed"):
        ruckig_segment.chain(0.0, [raw])


def _random_trajectory_and_limits(cls, seed):
    """A random two-segment trajectory of this order and random symmetric limits."""
    rng = np.random.default_rng(seed)
    traj = cls([0.0, 0.3, 0.5], rng.normal(size=(3, 7)), 2 * rng.normal(size=(3, 7)))
    return traj, np.abs(rng.normal(size=7)) + 0.5, 3 * np.abs(rng.normal(size=7)) + 0.5


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_exact_limit_check_finds_what_dense_sampling_finds(seed):
    traj, lim_p, lim_v = _random_trajectory_and_limits(CubicHermiteTrajectory, seed)
    t = np.linspace(0, 0.5, 20001)
    dense_p = np.abs(traj.position(t)).max(axis=0) > lim_p + 1e-6
    dense_v = np.abs(traj.velocity(t)).max(axis=0) > lim_v + 1e-6
    exact = traj.exact_limit_violations(lim_p, lim_v)
    # The quick yes/no answers as the full report does.
    assert traj._within_exactly(lim_p, lim_v, 1e-9) == (not exact)
    for kind, dense in (("position", dense_p), ("velocity", dense_v)):
        found = {v.joint for v in exact if v.kind == kind}
        assert set(np.nonzero(dense)[0]) <= found
        for v in exact:  # and nothing it reports is not there
            if v.kind == kind:
                peak = np.abs(traj.position(t) if kind == "position" else traj.velocity(t)).max(axis=0)[v.joint]
                assert peak >= v.limit - 1e-4


def test_throw_load_is_the_trajectorys_peak(design):
    fixed = design.fixed_release
    q_r, qd_r = np.array(fixed.release.q_r_rad), np.array(fixed.release.qd_r_radps)
    basis = throw_basis("cubic", 0.35, 0.15)
    for q_c, qd_c in design.catch_states[:5]:
        load, within = basis.load(q_c, qd_c, q_r, qd_r)
        traj = CubicHermiteTrajectory([0, 0.35, 0.5], [q_c, q_r, q_r + qd_r * 0.075], [qd_c, qd_r, np.zeros(7)])
        t = np.linspace(0, 0.5, 5001)
        true = max(
            np.max(np.abs(traj.velocity(t)) / VELOCITY_LIMIT_RADPS),
            THROW_SPEED_FRACTION * np.max(np.abs(traj.acceleration(t)) / THROW_ACCELERATION_LIMIT_RADPS2),
        )
        assert load == pytest.approx(true, rel=0.01)
        assert within == bool(np.all(np.abs(traj.position(t)) <= POSITION_LIMIT_RAD))
        loads, _ = levels_load([basis], q_c, qd_c, q_r[None], qd_r[None])
        assert loads[0, 0] == pytest.approx(load, rel=1e-12)


def test_null_space_velocity_keeps_the_ball_velocity_and_lowers_the_load(design):
    fixed = design.fixed_release
    q_r, qd_r = np.array(fixed.release.q_r_rad), np.array(fixed.release.qd_r_radps)
    basis = throw_basis("cubic", 0.40, 0.15)
    for q_c, qd_c in design.catch_states[:5]:
        before, _ = basis.load(q_c, qd_c, q_r, qd_r)
        qd_new, after = least_loaded_velocity(basis, q_c, qd_c, q_r, qd_r)
        np.testing.assert_allclose(kinematics.point_velocity(q_r, qd_new), kinematics.point_velocity(q_r, qd_r), atol=1e-9)
        assert basis.load(q_c, qd_c, q_r, qd_new)[0] <= before + 1e-12
        assert after == pytest.approx(basis.load(q_c, qd_c, q_r, qd_new)[0], abs=1e-9)


def test_every_library_entry_lands_on_the_target_by_eq_11(scenario, small_library):
    assert len(small_library) >= 8
    for e in small_library.entries:
        r = release_state(e.q_r_rad, e.qd_r_radps, scenario.base_position_m(), scenario.landing_aim_m())
        assert r.landing_error_m < 1e-6
        assert e.load <= THROW_SPEED_FRACTION + 1e-6
        assert small_library.nearest(e.q_c_rad, e.qd_c_radps, 1)[0] is e


def test_library_and_online_choices_from_a_catch_state(scenario, design, small_library):
    sc = dc.replace(scenario, throw=dc.replace(scenario.throw, planner="uct_library"))
    d = dc.replace(design, library=small_library)
    rng = np.random.default_rng(3)
    for q_c, qd_c in design.catch_states[:10]:
        q_c = q_c + rng.normal(scale=0.01, size=7)
        lib = online_release.library_choice(small_library, "cubic", q_c, qd_c, np.zeros(7))
        assert lib is not None and lib.load <= THROW_SPEED_FRACTION
        online = online_release.online_choice(small_library, "cubic", q_c, qd_c, np.zeros(7), fallback=lib)
        assert online.cost() <= lib.cost()  # never worse than the library's answer
        for choice in (lib, online):
            r = release_state(choice.q_r_rad, choice.qd_r_radps, scenario.base_position_m(), scenario.landing_aim_m())
            assert r.landing_error_m < 1e-6
        for planner in ("uct_library", "uct_online"):
            for order in ("cubic", "ruckig"):
                s = dc.replace(sc, throw=dc.replace(sc.throw, planner=planner, order=order))
                plan = plan_level3_throw(s, d, 2.0, q_c, qd_c, np.zeros(7))
                assert isinstance(plan, ThrowPlan), plan
                assert plan.release_source in ("library", "online")
                traj = plan.trajectory
                assert not traj.limit_violations(POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS)
                np.testing.assert_allclose(traj.position(2.0), q_c, atol=1e-9)
                np.testing.assert_allclose(traj.velocity(2.0), qd_c, atol=1e-9)
                np.testing.assert_allclose(traj.velocity(plan.t_release_s), plan.qd_r_radps, atol=1e-7)


def test_the_online_search_is_bounded_by_its_work_not_the_clock(design, small_library, monkeypatch):
    """The same measured state gives the same release however slow the
    machine is: the search never reads the clock (here a clock that jumps a
    second at every reading, and one that raises)."""
    import time

    states = [(q + 0.01, qd) for q, qd in design.catch_states[:4]]
    for order in ("cubic", "ruckig"):
        expected = [online_release.online_choice(small_library, order, q, qd, np.zeros(7)) for q, qd in states]
        assert any(choice is not None and choice.source == "online" for choice in expected)

        def no_clock():
            raise AssertionError("the online search read the clock")

        monkeypatch.setattr(time, "perf_counter", no_clock)
        monkeypatch.setattr(time, "monotonic", no_clock)
        monkeypatch.setattr(time, "time", no_clock)
        got = [online_release.online_choice(small_library, order, q, qd, np.zeros(7)) for q, qd in states]
        monkeypatch.undo()
        for a, b in zip(expected, got, strict=True):
            assert (a is None) == (b is None)
            if a is not None:
                assert a.cost() == b.cost() and a.source == b.source
                np.testing.assert_array_equal(a.qd_r_radps, b.qd_r_radps)


def test_sequential_with_ruckig_is_refused(scenario):
    from catchthrow.config import ScenarioError, validate

    bad = dc.replace(scenario, throw=dc.replace(scenario.throw, planner="sequential", order="ruckig"))
    with pytest.raises(ScenarioError, match="throw.order"):
        validate(bad)


def test_experiment_refuses_an_unreachable_target_before_writing(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "catchthrow.cli", "experiment", "--scenario_name", "paper_floor", "--trials", "2",
         "--out", str(out)],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "no release state" in lines[0] and "--force" in lines[0]
    assert not out.exists()


def test_uct_online_trial_lands_on_the_target(kinematic_scenario):
    """A whole kinematic trial with the online release (the shipped library;
    tests/test_shipped_designs.py builds one)."""
    scenario = kinematic_scenario
    from catchthrow.records import TrialRecord, landing_from_release
    from catchthrow.sim.trial import run_trial

    sc = dc.replace(
        scenario,
        throw=dc.replace(scenario.throw, planner="uct_online"),
        perception=dc.replace(scenario.perception, mode="ground_truth"),
    )
    result = run_trial(sc, 300)
    rec = result.record
    assert rec["success"], rec["failure"]
    assert rec["transition_latency_s"] < 0.05
    landing = landing_from_release(TrialRecord.from_json(rec), sc.landing_aim_m()[2])
    assert np.hypot(*(landing[:2] - np.asarray(rec["landing"]["point_m"])[:2])) < 1e-6


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_quintic_quick_check_answers_as_the_sampled_report(seed):
    traj, lim_p, lim_v = _random_trajectory_and_limits(QuinticHermiteTrajectory, seed)
    report = traj.limit_violations(lim_p, lim_v)
    assert traj._within_sampled(lim_p, lim_v, 1e-9) == (not report)
    assert traj.exact_limit_violations(lim_p, lim_v) == report
