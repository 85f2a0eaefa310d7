"""The catch planner at the edge of reach: the cone IK, the time-optimal
rescue motion, the ready posture from the launch distribution, and failure
labels that agree with the catchability oracle."""

import numpy as np
import pytest

from catchthrow.config import load_scenario
from catchthrow.config.launcher import draw_launch, launch_from_values, nominal_launch
from catchthrow.coverage.catchability import catchability
from catchthrow.coverage.grid import cone_half_angle_deg
from catchthrow.planning import catch as catch_planner
from catchthrow.planning import design as design_module
from catchthrow.planning import ruckig_segment
from catchthrow.planning.design import load_design
from catchthrow.planning.failure import FailureReason
from catchthrow.robot import kinematics
from catchthrow.robot.ik import solve_cone_ik
from catchthrow.robot.limits import POSITION_LIMIT_RAD, VELOCITY_LIMIT_RADPS
from catchthrow.sim.trial import run_trial


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(scenario_name="default", scenario_text="perception: {mode: ground_truth}")


@pytest.fixture(scope="module")
def design(scenario):
    return load_design(scenario)


def test_cone_ik_puts_the_ball_point_on_the_ball_with_the_palm_in_the_cone(design):
    q_ready = design.q_ready_rad
    p_target = kinematics.point_position(q_ready) + np.array([0.10, -0.15, 0.05])
    facing = np.array([1.0, 0.3, -0.2]) / np.linalg.norm([1.0, 0.3, -0.2])
    cone = np.deg2rad(20.0)
    q = solve_cone_ik(p_target, facing, cone, q_ready, q_ready)
    assert q is not None
    assert np.linalg.norm(kinematics.point_position(q) - p_target) < 1e-3
    axis = kinematics.gripper_pose(q)[:3, 1]
    assert axis @ facing >= np.cos(cone) - 1e-6
    assert np.all(np.abs(q) <= POSITION_LIMIT_RAD)
    # A point 2 m from the shoulder has no configuration.
    assert solve_cone_ik(np.array([2.0, 0.0, 0.4]), facing, cone, q_ready, q_ready) is None


def test_the_time_optimal_catch_motion_arrives_on_time_and_stops_within_the_limits(design):
    q_ready = design.q_ready_rad
    q_i = q_ready + np.array([0.4, -0.2, 0.1, 0.3, -0.2, 0.2, 0.0])
    qd_i = 0.3 * VELOCITY_LIMIT_RADPS * np.array([1, -1, 0, 1, 0, -1, 0])
    traj, t_arrive = catch_planner.time_optimal_catch_motion(0.1, q_ready, np.zeros(7), 0.7, q_i, qd_i, 0.95)
    assert t_arrive == pytest.approx(0.7, abs=1e-6)
    np.testing.assert_allclose(traj.position(t_arrive), q_i, atol=1e-7)
    np.testing.assert_allclose(traj.velocity(t_arrive), qd_i, atol=1e-7)
    np.testing.assert_allclose(traj.velocity(traj.end_time_s), 0.0, atol=1e-7)
    assert not traj.exact_limit_violations(POSITION_LIMIT_RAD, 0.95 * VELOCITY_LIMIT_RADPS)
    # Too little time: none.
    assert catch_planner.time_optimal_catch_motion(0.1, q_ready, np.zeros(7), 0.2, q_i, qd_i, 0.95) is None


def test_a_state_the_arm_cannot_brake_from_inside_its_limits_is_refused():
    q = np.zeros(7)
    q[3] = POSITION_LIMIT_RAD[3] - 0.01
    qd = np.zeros(7)
    assert ruckig_segment.stop_from(q, qd) is not None
    qd[3] = 0.9 * VELOCITY_LIMIT_RADPS[3]  # towards the limit 0.01 rad away
    assert ruckig_segment.stop_from(q, qd) is None
    assert ruckig_segment.stop_from(q, -qd) is not None


def test_the_default_launcher_keeps_its_nominal_ready_posture(scenario):
    launches = [nominal_launch(scenario)] + [draw_launch(scenario, 10_000 + k) for k in range(design_module.DESIGN_SAMPLES)]
    candidates, scores = design_module.ready_posture_scores(scenario, launches)
    # From the nominal path's posture every design launch is catchable in time: no other is tried.
    assert scores == [len(launches)]


def test_the_early_stop_of_the_reach_margin_gives_the_same_answer(scenario, design):
    """`reach_margin_s(enough_s=0)` stops at the first intercept reached in
    time: whether the margin is ≥ 0 is what the full search says, and the
    margin it returns is one of those the full search took the largest of."""
    t_first = scenario.perception.delay_s
    base = scenario.base_position_m()
    q_far = design.q_ready_rad + np.array([0.0, 0.0, 0.0, 0.9, 0.0, 0.0, 0.0])  # the elbow 0.9 rad away: less margin
    too_fast = launch_from_values(scenario, 7.5, 15.0, 0.0)  # in reach, never in time (a margin of about -0.39 s)
    answers = []
    for launch in [nominal_launch(scenario), draw_launch(scenario, 10_001), too_fast]:
        prediction = design_module._prediction_from_launch(launch)
        for q_from in (design.q_ready_rad, q_far):
            full = catch_planner.reach_margin_s(prediction, q_from, t_first, base, scenario.catch)
            early = catch_planner.reach_margin_s(prediction, q_from, t_first, base, scenario.catch, enough_s=0.0)
            assert (early >= 0.0) == (full >= 0.0)
            assert early <= full
            answers.append(full >= 0.0)
    assert answers[0] and not answers[-1]  # both answers are asked: the nominal launch is caught in time, the fast one not


@pytest.mark.slow
def test_a_wide_launcher_waits_where_more_of_its_launches_are_catchable(scenario, monkeypatch):
    from catchthrow.coverage.grid import CoverageGrid, height_scenario

    wide = height_scenario(scenario, CoverageGrid(), 1.0)
    launches = [nominal_launch(wide)] + [draw_launch(wide, 10_000 + k) for k in range(design_module.DESIGN_SAMPLES)]
    # The first two candidates of the eight the design tries, scored once
    # (about 10 s; all eight score [5, 8, 12, 4, 5, 11, 11, 3] of 25, in about
    # 40 s): the nominal path's posture and one that catches more launches.
    # choose_ready_posture is best_ready_posture of the scores.
    monkeypatch.setattr(design_module, "READY_CANDIDATES", 2)
    candidates, scores = design_module.ready_posture_scores(wide, launches)
    assert len(candidates) == 2
    chosen = design_module.best_ready_posture(candidates, scores)
    k = next(i for i, q in enumerate(candidates) if np.array_equal(q, chosen))
    assert scores[k] == max(scores) > scores[0]


# (speed, elevation, azimuth) with the default scenario's muzzle, and what the
# oracle says of each (checked by the test itself).
FIXED_LAUNCHES = [
    (6.3, 23.5, 9.0),  # the default launcher's middle: catchable
    (7.5, 30.0, 15.0),  # over the robot: no intercept
    (7.5, 15.0, 0.0),  # within reach, too fast to get there in time
    (5.5, 15.0, 0.0),  # short, reached only late
]
EXPECTED_LABEL = {"no_intercept": FailureReason.WORKSPACE_BOUNDARY.value, "too_late": FailureReason.PERCEPTION_LATENCY.value}


@pytest.mark.parametrize("speed, elevation, azimuth", FIXED_LAUNCHES)
def test_the_planners_label_matches_the_oracle(scenario, design, speed, elevation, azimuth):
    launch = launch_from_values(scenario, speed, elevation, azimuth)
    record = run_trial(scenario, 7, launch=launch).record
    answer = catchability(
        launch.position_m, launch.velocity_mps, base_m=scenario.base_position_m(), q_ready_rad=design.q_ready_rad,
        t_first_prediction_s=record["perception_t_usable_prediction_s"],
        ee_velocity_fraction=scenario.catch.ee_velocity_fraction, cone_half_angle_deg=cone_half_angle_deg(scenario),
    )
    if answer.catchable:
        assert record["caught"], record["failure"]
    else:
        assert not record["caught"]
        assert record["failure"]["reason"] == EXPECTED_LABEL[answer.reason], (answer.reason, record["failure"])


def test_a_launch_only_the_time_optimal_motion_reaches_in_time_is_caught(scenario, design):
    """Fast and steep: no cubic catch motion is within 95 % of rated speed
    in time from the first prediction; the time-optimal one is, and the ball
    is caught."""
    launch = launch_from_values(scenario, 7.0, 28.0, 6.0)
    record = run_trial(scenario, 7, launch=launch).record
    assert record["caught"], record["failure"]
    assert record["catch_motion"] == "time_optimal"
    assert record["max_joint_speed_ratio"] <= 1.0


# Coverage muzzle height 1.0 m: the ready posture its design chose before
# the rescue had its own speed cap, as a literal (the test needs no design).
READY_AT_1M = [0.595108017572748, 0.10196274436830316, 0.29151429020347885, -1.579574084411578,
               0.8586177948656805, -1.1455409426860386, 0.0]


def test_the_rescue_may_use_rated_speed_where_the_cubic_margin_is_too_slow(scenario):
    """Coverage cell (1.0 m, 7.0 m/s, 30°, 0°): the oracle reaches it at rated
    speed with 24 ms to spare; at 95 % of rated speed nothing arrives in
    time. The rescue's own cap (`catch.rescue_speed_fraction_max`, rated less
    0.1 %) catches it, and its motion stays under that cap."""
    from catchthrow.coverage.grid import CoverageGrid, height_scenario
    from catchthrow.planning.prediction import BallPrediction

    at_1m = height_scenario(scenario, CoverageGrid(), 1.0)
    launch = launch_from_values(at_1m, 7.0, 30.0, 0.0)
    prediction = BallPrediction(0.0, np.asarray(launch.position_m, float), np.asarray(launch.velocity_mps, float))
    q_ready = np.array(READY_AT_1M)

    def plan(**kwargs):
        return catch_planner.plan_catch_for(
            at_1m.catch, prediction, t_now_s=0.032, q_now_rad=q_ready, qd_now_radps=np.zeros(7),
            base_m=at_1m.base_position_m(), rng=np.random.default_rng(0), q_ready_rad=q_ready, **kwargs,
        )

    at_margin = plan(rescue_speed_fraction_max=at_1m.catch.speed_fraction_max)
    assert isinstance(at_margin, catch_planner.NoCatch)
    assert at_margin.reason == FailureReason.PERCEPTION_LATENCY
    rescued = plan()
    assert isinstance(rescued, catch_planner.CatchPlan) and rescued.motion == "time_optimal"
    cap = at_1m.catch.rescue_speed_fraction_max
    assert 0.95 < rescued.trajectory.peak_speed_ratio(VELOCITY_LIMIT_RADPS) <= cap + 1e-9
    assert not rescued.trajectory.exact_limit_violations(POSITION_LIMIT_RAD, cap * VELOCITY_LIMIT_RADPS)
    answer = catchability(
        launch.position_m, launch.velocity_mps, base_m=at_1m.base_position_m(), q_ready_rad=q_ready,
        t_first_prediction_s=0.031, ee_velocity_fraction=at_1m.catch.ee_velocity_fraction,
        cone_half_angle_deg=cone_half_angle_deg(at_1m),
    )
    assert answer.catchable


def test_the_ready_posture_of_the_highest_score_wins_and_the_nominal_one_on_a_tie():
    candidates = [np.zeros(7), np.ones(7), 2.0 * np.ones(7)]
    assert design_module.best_ready_posture(candidates, [3, 5, 5]) is candidates[1]
    assert design_module.best_ready_posture(candidates, [5, 5, 1]) is candidates[0]


@pytest.mark.parametrize("nudge_rad", [0.0, 1e-9, -1e-9])
def test_the_min_norm_joint_velocity_of_a_stretched_arm_is_the_closest_one_not_an_error(nudge_rad):
    """The wide launcher's ready-posture search met this configuration (elbow
    and wrist straight): there the exact solve divided by zero on this
    machine's BLAS, and a nanoradian away it gives a q̇ of ~1e5 rad/s. Both
    are the least-squares answer now, whatever the rounding."""
    from catchthrow.robot import ik, kinematics

    q = np.array([-2.0487172628944704e-05, 0.89947813102997787, 0.035991263911423349, 0.0, -0.015192570923946989, 0.0, 0.0])
    q[3] += nudge_rad
    v = np.array([-0.6005216961323364, 0.0, -0.2319457689626918])
    qd = ik.min_norm_joint_velocity(q, v)
    assert np.all(np.abs(qd) < 10.0)
    achieved = kinematics.spatial_jacobian(q)[3:] @ qd
    assert np.linalg.norm(achieved - v) < np.linalg.norm(v)  # closer than standing still
    # Away from the stretch the answer is exact, as before.
    q_bent = q.copy()
    q_bent[3] = -1.2
    np.testing.assert_allclose(kinematics.spatial_jacobian(q_bent)[3:] @ ik.min_norm_joint_velocity(q_bent, v), v, atol=1e-12)
