"""A stream of balls without a reset (sim/stream.py): one record per ball,
the arm going from each throw to the next catch without stopping, and
nothing written into the plant but the launches."""

import json

import numpy as np
import pytest

from catchthrow.cli import main
from catchthrow.config import load_scenario
from catchthrow.planning.fsm import FsmState, Mode
from catchthrow.planning.hermite import CubicHermiteTrajectory
from catchthrow.planning.stream_motion import (
    CATCH_PATIENCE_S,
    RELEASE_CLEAR_S,
    approach_motion,
    done_with_ball,
    rest_to_rest_time_s,
)
from catchthrow.robot.limits import ACCELERATION_LIMIT_RADPS2, VELOCITY_LIMIT_RADPS
from catchthrow.runner.rundir import RunDir
from catchthrow.runner.stream_run import STREAM_SUMMARY_FILE, run_stream_into
from catchthrow.sim.stream import StreamError, StreamSettings, ball_slots, check_scenario

DYNAMIC_GT = "simulation: {fidelity: dynamic}\nperception: {mode: ground_truth}"


@pytest.fixture(scope="module")
def five_balls(tmp_path_factory):
    """Five balls 1.2 s apart, ground truth, with a spy on the plant's state
    around every call of the stream's monitor (the only code that holds the
    plant's context between steps): each change a step did not make, as
    (t, the indices of [q; v] that changed)."""
    from catchthrow.sim import stream

    writes = []
    original = stream._StreamDriver.__call__

    def watched(self, root):
        plant = self._h.station.plant
        ctx = plant.GetMyContextFromRoot(root)
        before = plant.GetPositionsAndVelocities(ctx).copy()
        status = original(self, root)
        changed = np.flatnonzero(plant.GetPositionsAndVelocities(ctx) != before)
        if changed.size:
            writes.append((root.get_time(), changed, self))
        return status

    scenario = load_scenario(scenario_text=DYNAMIC_GT)
    out = tmp_path_factory.mktemp("stream") / "run"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(stream._StreamDriver, "__call__", watched)
        run, summary = run_stream_into(scenario, StreamSettings(balls=5, interval_s=1.2), out)
    return run, summary, writes, scenario


@pytest.mark.slow
def test_a_stream_of_five_balls_catches_and_throws_at_least_four(five_balls):
    run, summary, _, _ = five_balls
    records = RunDir(run).trial_records()
    assert [r.seed for r in records] == [300, 301, 302, 303, 304]  # one record per ball, in launch order
    assert [r.extras["stream_ball"] for r in records] == [0, 1, 2, 3, 4]
    assert [r.extras["stream_t_launch_s"] for r in records] == pytest.approx([0.0, 1.2, 2.4, 3.6, 4.8])
    thrown = [r for r in records if r.caught and r.release is not None and r.landing is not None]
    assert len(thrown) >= 4
    for r in thrown:  # each in its own time, as a single trial's
        assert 0.3 < r.t_c_s < r.release.t_r_s < r.landing.t_s < 2.5
    on_disk = json.loads((run.file(STREAM_SUMMARY_FILE)).read_text())
    assert on_disk["on_target"] == sum(r.success for r in records) == summary["on_target"]
    assert on_disk["on_target_per_min"] == pytest.approx(60.0 * summary["on_target"] / (4 * 1.2 + 1.2))
    assert (run.file("scenario.yaml")).exists() and json.loads(run.file("stream.json").read_text())["balls"] == 5


@pytest.mark.slow
def test_the_arm_goes_from_each_throw_to_the_next_catch_without_stopping(five_balls):
    """Between ball k's release and ball k+1's catch the arm never comes to
    rest: the next catch is planned from the moving arm (`direct`)."""
    run, _, _, _ = five_balls
    records = RunDir(run).trial_records()
    for before, after in zip(records, records[1:], strict=False):
        if before.release is None or not after.caught:
            continue
        trace = RunDir(run).load_trace(after)
        t0 = after.extras["stream_t_launch_s"]
        t_from = before.extras["stream_t_launch_s"] + before.release.t_r_s - t0
        window = (trace["t_s"] >= max(t_from, 0.0)) & (trace["t_s"] <= after.t_c_s)
        speeds = np.max(np.abs(trace["qd_radps"][window]), axis=1)
        assert window.sum() > 100 and speeds.min() > 0.01


@pytest.mark.slow
def test_a_stream_writes_nothing_into_the_plant_but_its_launches(five_balls):
    _, _, writes, scenario = five_balls
    assert writes, "the spy saw no launch"
    driver = writes[0][2]
    station = driver._h.station
    plant = station.plant
    nq = plant.num_positions()
    launches = dict(zip(driver.launch_times_s, driver.balls, strict=True))
    assert len(writes) == len(launches) - 1  # ball 0 is launched before the first step
    for t, changed, _ in writes:
        ball = launches[min(launches, key=lambda t_k: abs(t_k - t))]
        assert t == pytest.approx(ball.t_launch_s, abs=1e-9)
        body = plant.GetBodyByName("ball", station.balls[ball.slot])
        allowed = set(range(body.floating_positions_start(), body.floating_positions_start() + 7))
        allowed |= set(nq + body.floating_velocities_start_in_v() + np.arange(6))
        assert set(changed.tolist()) <= allowed


def test_the_way_on_is_c1_with_the_throw_and_within_rated_limits():
    throw = CubicHermiteTrajectory([0.0, 0.4, 0.7], [np.zeros(7), np.full(7, 0.5), np.full(7, 0.65)],
                                   [np.zeros(7), np.full(7, 1.0), np.zeros(7)])
    t_h = 0.5
    q_h, qd_h = throw.state(t_h)
    q_ready = np.linspace(-0.4, 0.4, 7)
    motion = approach_motion(t_h, q_h, qd_h, throw, q_ready, 0.9)
    q0, qd0 = motion.state(t_h)
    assert np.allclose(q0, q_h) and np.allclose(qd0, qd_h)
    assert np.allclose(motion.position(0.6), throw.position(0.6))  # along the throw's tail
    assert np.allclose(motion.position(motion.end_time_s), q_ready) and np.allclose(motion.velocity(motion.end_time_s), 0)
    ts = np.linspace(throw.end_time_s, motion.end_time_s, 400)
    assert np.all(np.abs(motion.velocity(ts)) <= 0.9 * VELOCITY_LIMIT_RADPS + 1e-9)
    assert np.all(np.abs(motion.acceleration(ts)) <= 0.9 * ACCELERATION_LIMIT_RADPS2 + 1e-6)
    # the rest-to-rest time is the shortest within both limits: 1 ms less breaks one
    T = rest_to_rest_time_s(throw.position(0.7), q_ready, 0.9)
    shorter = CubicHermiteTrajectory([0.0, T - 0.002], [throw.position(0.7), q_ready], [np.zeros(7), np.zeros(7)])
    ts = np.linspace(0.0, T - 0.002, 400)
    assert np.any(np.abs(shorter.velocity(ts)) > 0.9 * VELOCITY_LIMIT_RADPS) or np.any(
        np.abs(shorter.acceleration(ts)) > 0.9 * ACCELERATION_LIMIT_RADPS2
    )


def test_the_controller_leaves_a_ball_only_when_its_fsm_is_done_with_it():
    class Throw:
        t_release_s = 1.0

    released = FsmState(mode=Mode.POST_RELEASE, throw=Throw())
    assert not done_with_ball(released, 1.0 + RELEASE_CLEAR_S - 0.001)
    assert done_with_ball(released, 1.0 + RELEASE_CLEAR_S)
    assert done_with_ball(FsmState(mode=Mode.FAILED), 0.2)
    assert not done_with_ball(FsmState(mode=Mode.THROW, throw=Throw()), 5.0)
    # a ball not caught CATCH_PATIENCE_S after the controller turned to it has gone by
    assert not done_with_ball(FsmState(mode=Mode.PRE_GRASP), 2.0 + CATCH_PATIENCE_S - 0.001, 2.0)
    assert done_with_ball(FsmState(mode=Mode.PRE_GRASP), 2.0 + CATCH_PATIENCE_S, 2.0)


def test_a_slot_is_not_fired_again_before_its_last_ball_could_have_ended():
    scenario = load_scenario(scenario_text=DYNAMIC_GT)
    for interval_s in (0.3, 0.8, 1.0, 1.2, 3.0, 10.0):
        n = ball_slots(scenario, StreamSettings(balls=500, interval_s=interval_s))
        assert n * interval_s > scenario.simulation.max_time_s


def test_a_stream_refuses_what_it_cannot_run():
    with pytest.raises(StreamError, match="kinematic"):
        check_scenario(load_scenario(scenario_text="simulation: {fidelity: kinematic}\nperception: {mode: ground_truth}"))


@pytest.mark.parametrize(
    "flags, says",
    [
        (["--balls", "0"], "--balls = 0: out of range"),
        (["--interval_s", "0.1"], "--interval_s = 0.1: out of range (allowed: 0.3 to 10 s)"),
        (["--seed", "2147483647", "--balls", "3"], "--seed"),
        (["--scenario_text", "simulation: {fidelity: kinematic}"], "simulation.fidelity = kinematic"),
    ],
)
def test_bad_stream_flags_are_one_line_exit_2_and_nothing_written(tmp_path, capsys, flags, says):
    out = tmp_path / "run"
    assert main(["stream", *flags, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err
    assert not out.exists()


# --- several balls in the camera's view ------------------------------------------

def _thrown(t_release_s=1.0):
    from catchthrow.flight.gravity import GRAVITY_MPS2
    from catchthrow.perception.ball_association import ThrownBall

    return ThrownBall.from_path(t_release_s, [0.5, 0.0, 1.2], [1.5, 0.0, 1.0], 0.02, 0.7, GRAVITY_MPS2)


def test_the_balls_in_one_frame_are_split_one_cluster_each():
    from catchthrow.perception.ball_association import split_balls

    rng = np.random.default_rng(0)
    r = 0.02
    centres = [np.array([0.5, 0.0, 1.0]), np.array([2.0, 0.5, 1.2]), np.array([0.6, 0.1, 1.05])]  # 2 close to 1
    pts = np.hstack([c[:, None] + rng.normal(0, r / 2, (3, 40)) for c in centres])
    clusters = split_balls(pts, r)
    assert sorted(c.shape[1] for c in clusters) == [40, 40, 40]


def test_a_detection_the_controller_can_explain_is_not_a_new_ball():
    from catchthrow.flight.gravity import GRAVITY_MPS2
    from catchthrow.perception.ball_association import excluded

    ball = _thrown()
    kw = {"radius_m": 0.02, "gravity_mps2": GRAVITY_MPS2}
    hand = np.array([0.4, 0.0, 1.0])
    assert excluded(hand + [0.05, 0, 0], 0.5, hand_m=hand, thrown=(), **kw)  # the ball in the hand
    assert not excluded(hand + [0.5, 0, 0], 0.5, hand_m=hand, thrown=(), **kw)
    assert excluded([2.0, 0.0, 0.02], 0.5, hand_m=None, thrown=(), **kw)  # on the floor
    t = 1.2
    assert excluded(ball.position_m(t, GRAVITY_MPS2) + [0.1, 0, 0], t, hand_m=None, thrown=(ball,), **kw)  # thrown
    assert not excluded(ball.position_m(t, GRAVITY_MPS2) + [0, 0, 0.5], t, hand_m=None, thrown=(ball,), **kw)
    # after the landing: bounced on, low, but not a ball high above the landing point
    later = ball.t_landing_s + 0.3
    bounced = ball.p_landing_m + [0.8 * ball.v_landing_mps[0] * 0.3, 0.0, 0.25]
    assert excluded(bounced, later, hand_m=None, thrown=(ball,), **kw)
    assert not excluded(ball.p_landing_m + [0.0, 0.0, 1.0], later, hand_m=None, thrown=(ball,), **kw)


def test_a_track_keeps_its_own_ball_and_a_new_track_takes_the_far_one():
    from catchthrow.perception.ball_association import expected_position_m, pick_detection

    hand = np.zeros(3)
    near, far = np.array([0.5, 0, 1]), np.array([3.0, 0, 1])
    assert pick_detection([near, far], 0.0, expected_m=None, hand_m=hand) == 1
    assert pick_detection([np.array([0.3, 0, 0.4])], 0.0, expected_m=None, hand_m=hand) is None  # near the arm
    measurements = ((0.0, np.array([3.0, 0, 1]), 1e-3), (0.033, np.array([2.8, 0, 1.05]), 1e-3))
    expected = expected_position_m(measurements, None, 0.066)
    assert np.allclose(expected, [2.6, 0, 1.1])
    assert pick_detection([near, np.array([2.62, 0, 1.1])], 0.066, expected_m=expected, hand_m=hand) == 1
    assert pick_detection([near], 0.066, expected_m=expected, hand_m=hand) is None  # gated: another ball


@pytest.mark.slow
def test_a_camera_stream_tracks_each_ball_from_its_own_launch(tmp_path):
    """Three balls 1.0 s apart under the camera: the thrown ball, the held one
    and the landed ones are in view while the next comes; each ball's track
    starts at its own launch (not before: another ball) and predicts its
    intercept within a centimetre."""
    scenario = load_scenario(scenario_text="simulation: {fidelity: dynamic}\nperception: {mode: camera}\n"
                                           "throw: {planner: uct_online}")
    run, _ = run_stream_into(scenario, StreamSettings(balls=3, interval_s=1.0), tmp_path / "run")
    records = RunDir(run).trial_records()
    assert sum(r.success for r in records) >= 2
    for r in records:
        pm = r.perception_metrics
        assert pm.t_first_detection_s is not None and 0.0 <= pm.t_first_detection_s < 0.1
        assert pm.intercept_prediction_error_m is not None and pm.intercept_prediction_error_m < 0.01


def test_a_learning_stream_aims_from_the_landing_sensors_reports_alone():
    """The stream's correction (sim/stream_aim.py) learns from what the landing
    sensor reports, at the time it reports it: a sensor that reports 30 mm
    long whatever the landing moves the next aim 30 mm short, and only once
    the report has arrived on the stream's clock."""
    from dataclasses import dataclass

    from catchthrow.perception.landing_sensor import LandingMeasurement
    from catchthrow.planning.design import load_design
    from catchthrow.sim.stream_aim import StreamAims

    @dataclass(frozen=True)
    class LongSensor:
        calls: list

        def measure(self, landing_point_m, t_landing_s, *, scenario_seed, trial_seed):
            self.calls.append(tuple(landing_point_m))
            return LandingMeasurement(point_xy_m=(1.33, 0.0), t_reported_s=t_landing_s + 0.1)

    scenario = load_scenario(scenario_text=DYNAMIC_GT)
    sensor = LongSensor([])
    aims = StreamAims(scenario, load_design(scenario), sort_apart_m=0.0, learn=True, sensor=sensor)
    target = scenario.target_position_m()
    first = aims.turn_to(0, 0.0)
    assert np.allclose(first["aim_m"], target)
    # ball 0 lands (truly) 5 mm short at t = 1.6 s; the sensor says 30 mm long, reported at 1.7 s
    aims.landed(0, 300, 0.0, [target[0] - 0.005, 0.0, 0.02], 1.6, first["aim_m"])
    assert sensor.calls == [(target[0] - 0.005, 0.0, 0.02)]
    assert np.allclose(aims.turn_to(1, 1.65)["aim_m"], target)  # not arrived yet
    later = aims.turn_to(2, 1.75)
    assert later["learned_from"] == 1
    along = (np.asarray(later["aim_m"]) - target)[:2] @ ((target - scenario.base_position_m())[:2] / np.hypot(
        *(target - scenario.base_position_m())[:2]))
    assert along == pytest.approx(-(1.33 - target[0]), abs=1e-9)


def test_each_bin_of_a_sorting_stream_throws_with_a_design_made_for_it(monkeypatch):
    """Bins known before the stream get their own designs (sim/stream_aim.py):
    the planner for ball k is its bin's design, not the scenario's re-aimed."""
    from catchthrow.config.targets import designed_at
    from catchthrow.planning.design import load_design
    from catchthrow.sim import stream_aim
    from catchthrow.sim.stream_aim import StreamAims

    scenario = load_scenario(scenario_text=DYNAMIC_GT)
    bin_m = np.array([1.2, -0.3, 0.1])
    assert np.allclose(designed_at(scenario, bin_m).design_target_position_m(), bin_m, atol=1e-12)
    default = load_design(scenario)
    asked = []

    def design_for(s):
        asked.append(s.design_target_position_m())
        return default  # the shipped default's, standing in for a 3-minute design per bin

    monkeypatch.setattr(stream_aim, "load_design", design_for)
    aims = StreamAims(scenario, default, sort_apart_m=0.5, learn=False, sensor=None)
    for k in range(4):
        aims.turn_to(k, float(k))
        planner = aims.throw_planner.current
        assert np.allclose(planner.scenario.design_target_position_m(), aims.target_m(k), atol=1e-12)
        assert not planner.scenario.target.throw_to_m  # its own design's target, not a re-aim
        assert np.allclose(aims.judged(k).target_position_m(), aims.target_m(k), atol=1e-12)
    assert len(asked) == 2 and abs(asked[0][1] - asked[1][1]) == pytest.approx(0.5)


def test_a_sorting_stream_says_which_bin_designs_it_must_compute():
    """`default`'s bins 0.5 m apart are shipped: nothing to compute; other bins are named first."""
    from catchthrow.sim.stream_aim import bins_to_design

    scenario = load_scenario(scenario_text=DYNAMIC_GT)
    assert bins_to_design(scenario, 0.5) == []
    assert bins_to_design(scenario, 0.0) == []
    wider = bins_to_design(scenario, 0.8)
    assert [round(float(b[1]), 9) for b in wider] == [0.4, -0.4]
