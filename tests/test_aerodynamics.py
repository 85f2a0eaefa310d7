"""The §7 effects (issue 17): drag and the Magnus force on the ball, the
drag-aware predictor, and the late or noisy t_c state.

Pure math first (the force laws, the flight integration, the drag-aware
fit), then the real simulation: a trial's ball flies under the force the
plant was given, and lands where an independent integration says, short of
eq. (11)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catchthrow.flight import ballistics
from catchthrow.flight.aerodynamics import (
    AIR_DENSITY_KGPM3,
    TENNIS_BALL_DRAG_COEFFICIENT,
    BallAerodynamics,
    drag_flight_state,
    drag_force_n,
    landing_with_aerodynamics,
    magnus_force_n,
    position_with_aerodynamics,
)
from catchthrow.perception.ball_estimation import BallisticEstimator

R_M, M_KG = 0.035, 0.058
DRAG = BallAerodynamics(R_M, M_KG, drag=True)
velocities = st.lists(st.floats(-30, 30, allow_nan=False), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 1e-3
)


@settings(max_examples=200, deadline=None)
@given(velocities)
def test_drag_is_half_rho_cd_a_v_squared_against_the_velocity(v):
    v = np.asarray(v)
    f = drag_force_n(v, radius_m=R_M, drag_coefficient=0.55, air_density_kgpm3=1.2)
    speed = np.linalg.norm(v)
    expected = 0.5 * 1.2 * 0.55 * math.pi * R_M**2 * speed**2
    assert np.linalg.norm(f) == pytest.approx(expected, rel=1e-12)
    # Straight against the velocity: antiparallel, nothing across it.
    assert f @ v == pytest.approx(-np.linalg.norm(f) * speed, rel=1e-12)


def test_the_tennis_ball_numbers_and_the_drag_deceleration_they_give():
    assert (TENNIS_BALL_DRAG_COEFFICIENT, AIR_DENSITY_KGPM3) == (0.55, 1.2)
    # k = ½ ρ C_d A / m ≈ 0.022 1/m: 0.9 m/s² at the launcher's 6.4 m/s.
    assert DRAG.drag_per_m == pytest.approx(0.5 * 1.2 * 0.55 * math.pi * R_M**2 / M_KG)
    assert DRAG.drag_per_m * 6.4**2 == pytest.approx(0.90, abs=0.01)
    assert BallAerodynamics(R_M, M_KG).drag_per_m == 0.0


@settings(max_examples=200, deadline=None)
@given(velocities, velocities)
def test_magnus_is_across_both_the_path_and_the_spin_axis(v, w):
    v, w = np.asarray(v), np.asarray(w) * 10
    f = magnus_force_n(v, w, radius_m=R_M, air_density_kgpm3=1.2)
    assert abs(f @ v) <= 1e-9 * np.linalg.norm(f) * np.linalg.norm(v) + 1e-12
    assert abs(f @ w) <= 1e-9 * np.linalg.norm(f) * np.linalg.norm(w) + 1e-12
    wxv = np.cross(w, v)
    if np.linalg.norm(wxv) > 1e-9:
        assert f @ wxv > 0  # along ω × v (topspin pushes the ball down)
        speed, spin_speed = np.linalg.norm(v), R_M * np.linalg.norm(wxv) / np.linalg.norm(v)
        c_l = 1.0 / (2.0 + speed / spin_speed)
        assert np.linalg.norm(f) == pytest.approx(0.5 * 1.2 * c_l * math.pi * R_M**2 * speed**2, rel=1e-9)


def test_no_magnus_force_for_a_spin_along_the_path():
    assert np.all(magnus_force_n([5.0, 0, 0], [100.0, 0, 0], radius_m=R_M, air_density_kgpm3=1.2) == 0.0)


def test_drag_flight_matches_an_independent_integration_and_is_eq11_without_drag():
    p0, v0 = np.array([3.8, 0.0, 1.0]), np.array([-6.0, 0.6, 2.4])
    taus = np.array([0.0, 0.013, 0.2, 0.55, 0.9])
    p, _ = drag_flight_state(p0, v0, taus, DRAG.drag_per_m)
    for tau, p_i in zip(taus, p, strict=True):
        np.testing.assert_allclose(p_i, position_with_aerodynamics(DRAG, p0, v0, np.zeros(3), tau), atol=1e-7)
    p_free, v_free = drag_flight_state(p0, v0, taus, 0.0)
    np.testing.assert_allclose(p_free, ballistics.position_at(p0, v0, taus), atol=1e-12)
    np.testing.assert_allclose(v_free, ballistics.velocity_at(v0, taus), atol=1e-12)
    # Drag slows it: after 0.9 s the ball is tens of centimetres short.
    assert 0.2 < np.linalg.norm(p_free[-1] - p[-1]) < 0.5


def test_the_drag_aware_fit_recovers_the_state_and_the_unaware_one_is_biased():
    p0, v0 = np.array([3.8, 0.0, 1.0]), np.array([-6.2, 0.8, 2.3])
    taus = np.arange(0.0, 0.4, 1 / 30)
    points, _ = drag_flight_state(p0, v0, taus, DRAG.drag_per_m)
    measurements = [(t, p, 0.002) for t, p in zip(taus, points, strict=True)]
    _, p_aware, v_aware, _ = BallisticEstimator(list(measurements), drag_per_m=DRAG.drag_per_m).estimate(0.0)
    _, p_unaware, v_unaware, _ = BallisticEstimator(list(measurements)).estimate(0.0)
    assert np.linalg.norm(p_aware - p0) < 1e-6 and np.linalg.norm(v_aware - v0) < 1e-5
    assert np.linalg.norm(v_unaware - v0) > 0.05  # eq. (11) fitted to a dragged path


# --- The simulation ---------------------------------------------------------


def _trial(text: str, seed: int = 300):
    """A trial of the text's fidelity, state-written (kinematic) unless it says: there the release is
    eq. (10), so the flight alone moves the landing."""
    from catchthrow.config import load_scenario, with_overrides
    from catchthrow.sim.trial import run_trial

    scenario = load_scenario(scenario_name="default", scenario_text=text)
    if "fidelity" not in text:
        scenario = with_overrides(scenario, simulation={"fidelity": "kinematic"})
    result = run_trial(scenario, seed)
    return scenario, result.record, result.trace


def test_a_ball_thrown_with_drag_lands_short_of_eq11_where_an_independent_integration_says():
    from catchthrow.records import TrialRecord, landing_from_release

    scenario, rec, trace = _trial("{perception: {mode: ground_truth, model_drag: true}, flight: {drag: true}}")
    assert rec["caught"] and rec["landing"] is not None
    z = rec["target_m"][2] + scenario.ball.radius_m
    rel = rec["release"]
    landed = np.asarray(rec["landing"]["point_m"])
    drag_free, _ = ballistics.landing(rel["p_r_m"], rel["ball_velocity_mps"], z)
    independent, _ = landing_with_aerodynamics(DRAG, rel["p_r_m"], rel["ball_velocity_mps"], np.zeros(3), z)
    # Short: nearer the release point than eq. (11)'s landing, by what scipy's integration says.
    reach = lambda p: np.hypot(*(np.asarray(p)[:2] - np.asarray(rel["p_r_m"])[:2]))  # noqa: E731
    shortfall_m = reach(drag_free) - reach(landed)
    assert shortfall_m > 0.01
    assert shortfall_m == pytest.approx(reach(drag_free) - reach(independent), abs=1e-5)
    np.testing.assert_allclose(landed, independent, atol=1e-5)
    np.testing.assert_allclose(landing_from_release(TrialRecord.from_json(rec), z, scenario), landed, atol=1e-5)
    # Before the catch the plant's ball flew the same law from the launch.
    t = np.asarray(trace["t_s"])
    i = int(np.searchsorted(t, 0.3))
    launch = rec["launch"]
    expected, _ = drag_flight_state(launch["position_m"], launch["velocity_mps"], t[i], DRAG.drag_per_m)
    np.testing.assert_allclose(trace["ball_p_m"][i], expected, atol=1e-5)
    free = ballistics.position_at(launch["position_m"], launch["velocity_mps"], t[i])
    assert np.linalg.norm(trace["ball_p_m"][i] - free) > 0.02


def test_a_predictor_that_knows_the_drag_predicts_the_intercept_and_one_that_does_not_is_off():
    _, aware, _ = _trial("{perception: {mode: ground_truth, model_drag: true}, flight: {drag: true}}")
    _, unaware, _ = _trial("{perception: {mode: ground_truth}, flight: {drag: true}}")
    assert aware["intercept_prediction_error_m"] < 1e-5
    assert unaware["intercept_prediction_error_m"] > 5e-3


def test_a_spinning_ball_curves_and_the_release_records_its_spin():
    from catchthrow.records import TrialRecord, landing_from_release

    text = "{perception: {mode: ground_truth}, flight: {magnus: true, spin_radps: [0.0, 0.0, 60.0]}}"
    scenario, rec, trace = _trial(text)
    launch = rec["launch"]
    t = np.asarray(trace["t_s"])
    i = int(np.searchsorted(t, 0.3))
    free = ballistics.position_at(launch["position_m"], launch["velocity_mps"], t[i])
    magnus = BallAerodynamics(R_M, M_KG, magnus=True)
    curved = position_with_aerodynamics(magnus, launch["position_m"], launch["velocity_mps"], [0, 0, 60.0], t[i])
    np.testing.assert_allclose(trace["ball_p_m"][i], curved, atol=1e-5)
    assert np.linalg.norm(curved - free) > 0.005
    # The released ball spins as the hand did (the gripper's ω at t_r, as the monitor set it), and lands where
    # the full model flown from that release says.
    assert rec["landing"] is not None, rec["failure"]
    spin = np.asarray(rec["release"]["ball_angular_velocity_radps"])
    assert spin.shape == (3,) and 0.1 < np.linalg.norm(spin) < 30.0
    z = rec["target_m"][2] + scenario.ball.radius_m
    np.testing.assert_allclose(landing_from_release(TrialRecord.from_json(rec), z, scenario), rec["landing"]["point_m"], atol=1e-5)
    without_spin = landing_with_aerodynamics(magnus, rec["release"]["p_r_m"], rec["release"]["ball_velocity_mps"],
                                             np.zeros(3), z)[0]
    assert np.linalg.norm(without_spin - rec["landing"]["point_m"]) > 1e-4  # the hand's spin steers the throw


def test_the_default_flight_adds_no_force_and_no_record_field():
    from catchthrow.config import load_scenario
    from catchthrow.planning.design import load_design
    from catchthrow.sim.diagram import build_diagram

    _, rec, _ = _trial("{perception: {mode: ground_truth}}")
    assert "ball_angular_velocity_radps" not in rec["release"]
    assert "t_c_state_error_rad" not in rec
    names = lambda s: {system.get_name() for system in build_diagram(s, load_design(s), 300).diagram.GetSystems()}  # noqa: E731
    default = load_scenario(scenario_name="default")
    assert "ball_aerodynamics" not in names(default) and "iiwa_state_delay" not in names(default)
    dragged = load_scenario(scenario_name="default", scenario_text="flight: {drag: true}")
    assert "ball_aerodynamics" in names(dragged)


@pytest.mark.slow
def test_the_throw_is_planned_from_the_state_measured_that_much_earlier():
    """Dynamic fidelity: q_c is the joint state exactly `state_delay_s` before
    t_c, as the trace sampled it, and the recorded error is the distance to the state at t_c."""
    delay_s = 0.010
    dynamic_gt = "simulation: {fidelity: dynamic}, perception: {mode: ground_truth}"  # the ball's perception is not the point
    text = f"{{{dynamic_gt}, throw: {{state_delay_s: {delay_s}}}}}"
    _, rec, trace = _trial(text)
    t, q, qd = np.asarray(trace["t_s"]), np.asarray(trace["q_rad"]), np.asarray(trace["qd_radps"])
    then = int(np.argmin(np.abs(t - (rec["t_c_s"] - delay_s))))
    now = int(np.argmin(np.abs(t - rec["t_c_s"])))
    assert t[now] - t[then] == pytest.approx(delay_s, abs=1e-12)
    np.testing.assert_array_equal(rec["q_c"], q[then])
    np.testing.assert_array_equal(rec["qd_c"], qd[then])
    assert rec["t_c_state_error_rad"] == float(np.max(np.abs(q[now] - q[then])))
    assert rec["t_c_state_error_radps"] == float(np.max(np.abs(qd[now] - qd[then])))
    assert rec["t_c_state_error_rad"] > 1e-3  # the arm moved on in those 10 ms


def test_state_noise_is_drawn_from_the_trial_seed():
    sigma = 0.002
    dynamic_gt = "simulation: {fidelity: dynamic}, perception: {mode: ground_truth}"  # the noise is on the t_c joint state
    text = f"{{{dynamic_gt}, throw: {{state_noise_position_std_rad: {sigma}}}}}"
    _, a, _ = _trial(text, 301)
    _, b, _ = _trial(text, 301)
    _, c, _ = _trial(text, 302)
    assert a["t_c_state_error_rad"] == b["t_c_state_error_rad"] != c["t_c_state_error_rad"]
    assert 0 < a["t_c_state_error_rad"] < 5 * sigma  # the largest of 7 draws of σ
    assert a["t_c_state_error_radps"] == 0.0


@pytest.mark.parametrize(
    "text, key",
    [
        ("{simulation: {fidelity: kinematic}, throw: {state_delay_s: 0.01}}", "throw.state_delay_s"),
        ("{simulation: {fidelity: dynamic}, throw: {state_delay_s: 0.0102}}", "throw.state_delay_s"),
        ("{simulation: {fidelity: kinematic}, throw: {state_noise_velocity_std_radps: 0.1}}",
         "throw.state_noise_velocity_std_radps"),
        ("flight: {spin_radps: [0, 0, 100]}", "flight.spin_radps"),
        ("perception: {model_drag: true}", "perception.model_drag"),
        ("flight: {drag: yes_please}", "flight.drag"),
        ("flight: {drag_coefficient: 0}", "flight.drag_coefficient"),
        ("{simulation: {fidelity: kinematic}, gripper: {finger_stiffness_npm: 500.0}}", "gripper.finger_stiffness_npm"),
        ("flight: {drag_coefficient: 0.4}", "flight.drag_coefficient"),
        ("flight: {air_density_kgpm3: 1.0}", "flight.air_density_kgpm3"),
        (
            "{simulation: {fidelity: dynamic, plant_time_step_s: 0.0003}, throw: {state_delay_s: 0.0003}}",
            "simulation.plant_time_step_s",
        ),
    ],
)
def test_bad_flight_and_state_settings_are_one_line_naming_the_key(text, key, tmp_path, capsys):
    from catchthrow.cli import main

    out = tmp_path / "run"
    code = main(["experiment", "--scenario_text", text, "--trials", "1", "--preflight", "0", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and key in err, err
    assert not out.exists()


def test_the_kinematic_friction_setting_is_refused_where_contact_friction_acts(tmp_path, capsys):
    from catchthrow.cli import main

    out = tmp_path / "run"
    text = "{simulation: {fidelity: dynamic}, gripper: {friction_coefficient: 0.3}}"
    assert main(["experiment", "--scenario_text", text, "--trials", "1", "--preflight", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "gripper.friction_coefficient" in err and "grip_force_n" in err
    assert not out.exists()


def test_a_simulated_joint_over_its_rated_speed_fails_the_trial_whatever_the_landing():
    """Dynamic fidelity: the iiwa's safety controller would have stopped the arm."""
    from types import SimpleNamespace

    from catchthrow.config import Scenario
    from catchthrow.planning.failure import FailureReason
    from catchthrow.sim.classify import contact_failure

    contact = SimpleNamespace(drop_t_s=None, ball_slip_in_hand_m=0.0, disturbed_t_s=None, torque_saturation_in_throw_s=0.0)
    on_target_m = 0.001
    assert contact_failure(None, contact, on_target_m, Scenario(), max_joint_speed_ratio=0.999) is None
    failure = contact_failure(None, contact, on_target_m, Scenario(), max_joint_speed_ratio=1.021)
    assert failure.reason == FailureReason.JOINT_SPEED_EXCEEDED and "1.021" in failure.message
    failure = contact_failure(None, contact, on_target_m, Scenario(), 1.021, fastest_joint_at=(1, 0.812))
    assert "joint 2 at t = 0.812 s" in failure.message
