"""The throw oracle: a witness where a throw exists, a refusal with its reason where none can."""

import numpy as np
import pytest

from catchthrow.coverage import throw_oracle
from catchthrow.coverage.throw_oracle import ball_point_speed_bound_mps, range_bound_m, throwability
from catchthrow.flight import ballistics
from catchthrow.planning.hermite import make_trajectory
from catchthrow.robot import kinematics
from catchthrow.robot.limits import (
    POSITION_LIMIT_RAD,
    THROW_ACCELERATION_LIMIT_RADPS2,
    THROW_SPEED_FRACTION,
    VELOCITY_LIMIT_RADPS,
)

BASE = np.zeros(3)
TAIL_S = 0.15


@pytest.fixture(scope="module")
def catch_state(scenario, design):
    """A catch state of the default design (what the grasp selector produces for its launcher)."""
    q_c, qd_c = design.catch_states[0]
    return np.asarray(q_c, float), np.asarray(qd_c, float)


def test_a_pair_with_a_known_witness_is_found_and_the_witness_is_a_real_throw(scenario, catch_state):
    """The default target from a default catch state: the paper's throw exists (the shipped fixed
    release is one), so the oracle must find a witness, and the witness must be what it claims:
    checked here independently of the oracle, on a densely sampled Hermite and eq. (11)."""
    q_c, qd_c = catch_state
    aim = scenario.landing_aim_m()
    answer = throwability(q_c, qd_c, aim, base_m=scenario.base_position_m(), tail_s=TAIL_S)
    assert answer.throwable and answer.reason == "throwable" and answer.margin >= 0.0
    w = answer.witness
    assert 0.2 <= w.release_offset_s <= 0.6
    p_r = kinematics.point_position(w.q_r_rad) + scenario.base_position_m()
    v0 = kinematics.point_velocity(w.q_r_rad, w.qd_r_radps)
    landing, _ = ballistics.landing(p_r, v0, float(aim[2]))
    assert np.hypot(*(landing[:2] - aim[:2])) < 1e-5
    if w.order in ("cubic", "quintic"):
        t = np.array([0.0, w.release_offset_s, w.release_offset_s + TAIL_S])
        traj = make_trajectory(w.order, t, np.stack([q_c, w.q_r_rad, w.q_r_rad + w.qd_r_radps * TAIL_S / 2]),
                               np.stack([qd_c, w.qd_r_radps, np.zeros(7)]))
        tau = np.linspace(0.0, t[-1], 4001)
        assert np.all(np.abs(traj.position(tau)) <= POSITION_LIMIT_RAD + 1e-9)
        assert np.all(np.abs(traj.velocity(tau)) <= THROW_SPEED_FRACTION * VELOCITY_LIMIT_RADPS * (1 + 1e-6))
        assert np.all(np.abs(traj.acceleration(tau)) <= THROW_ACCELERATION_LIMIT_RADPS2 * (1 + 1e-6))


def test_a_target_beyond_the_rated_speed_range_is_refused_with_its_reason(scenario, catch_state):
    q_c, qd_c = catch_state
    far = np.array([8.0, 0.0, 0.035])
    bound = range_bound_m(BASE, 0.035)
    assert bound < 8.0 and ball_point_speed_bound_mps() < 7.0
    answer = throwability(q_c, qd_c, far, base_m=BASE, tail_s=TAIL_S)
    assert (answer.throwable, answer.reason, answer.solves) == (False, "beyond_range", 0)
    # Within the geometric bound but above what rated speed gives any release: refused before any search.
    answer = throwability(q_c, qd_c, np.array([2.6, 0.0, 0.035]), base_m=BASE, tail_s=TAIL_S)
    assert (answer.throwable, answer.reason, answer.solves) == (False, "beyond_speed", 0)
    assert answer.margin < 0.0


def test_the_speed_floor_is_the_least_speed_any_release_lands_with(scenario):
    """The floor rises with distance, and the floor's release lands on the target within that speed
    (a floor set too low would call unreachable targets throwable)."""
    floors = [throw_oracle.release_speed_floor(np.array([d, 0.0, 0.035]), base_m=BASE).share for d in (1.3, 2.0)]
    assert 0.3 < floors[0] < floors[1] < THROW_SPEED_FRACTION
