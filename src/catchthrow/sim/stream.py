"""A stream of balls in one simulation: the launcher fires ball k at
t_k = k·Δ, and the robot catches it, throws it, and goes on to ball k+1
without a reset and without stopping.

One diagram, one simulator, one clock. The plant holds a few identical
balls, reused in turn (ball k flies in slot k mod n, n large enough that
a slot's last ball has had `simulation.max_time_s` before it is fired
again); until their first launch they lie on the floor behind the robot.
A launch is the only write into the plant's state, as in a single trial.

The controller moves on from ball k when its own FSM is done with it
(`planning.stream_motion.done_with_ball`: released RELEASE_CLEAR_S ago, or
failed) and ball k+1 is in the air. Moving on re-arms the per-ball
software, as a controller would: the FSM, the grasp selector, the
predictor and the tactile sensor start afresh with ball k+1's seed, and
perception reports ball k+1 (`systems.ball_slot`). The arm is not
touched: the planner follows the approach motion from the reference's
state then (C¹), and the next catch is planned from that motion's state
(`return_motion: direct`) or from rest at the ready posture (`ready`).
Nothing the simulator knows reaches that decision.

Each ball has a monitor of its own (sim/monitor.py, on its slot), from its
launch until it lands or its trial would end; its record is an ordinary
trial record in the ball's own time (launch at 0), the ball's seed being
`first_seed + k`, with `stream_ball`, `stream_t_launch_s` and
`stream_slot` beside the schema.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import EventStatus

from catchthrow.config import Scenario
from catchthrow.config.launcher import Launch, draw_launch
from catchthrow.perception.landing_sensor import LandingSensor
from catchthrow.planning import fsm as fsm_steps
from catchthrow.planning.catch_selection import SelectorState
from catchthrow.planning.design import load_design
from catchthrow.planning.fsm import FsmState
from catchthrow.planning.stream_motion import RETURN_MOTIONS, approach_motion, done_with_ball
from catchthrow.records import TrialRecord
from catchthrow.sim.diagram import build_diagram
from catchthrow.sim.monitor import SimulationMonitor
from catchthrow.sim.stream_aim import StreamAims
from catchthrow.sim.trial import TrialResult, monitored_record, perception_metrics

__all__ = ["StreamError", "StreamResult", "StreamSettings", "ball_slots", "run_stream"]

# Where the balls lie before their first launch: on the floor behind the camera, a row of them.
_PARKED_BEHIND_CAMERA_M, _PARKED_APART_M = 2.5, 0.25
# The floor's top face (systems/station.py): x in [-5, 7], y in [-6, 6], less a margin.
_FLOOR_XY_M = ((-4.8, 6.8), (-5.8, 5.8))
_BALLS_RANGE = (1, 500)
_INTERVAL_RANGE_S = (0.3, 10.0)
_SORT_APART_RANGE_M = (0.0, 2.0)


class StreamError(ValueError):
    """A stream setting out of its range, or a scenario a stream cannot run: one line naming the key."""


@dataclass(frozen=True)
class StreamSettings:
    """A stream: `balls` launches `interval_s` apart, the first with seed `first_seed` (ball k: first_seed + k).
    `sort_apart_m` > 0: the balls are thrown in turn to two bins this far apart, across the line from
    the base to the scenario's target and centred on it (each judged at its own bin). `learn`: each
    throw aimed where the landing correction says from `sensor`'s reports (sim/stream_aim.py)."""

    balls: int = 10
    interval_s: float = 1.2
    return_motion: str = "direct"
    first_seed: int = 300
    sort_apart_m: float = 0.0
    learn: bool = False
    sensor: LandingSensor = LandingSensor()

    def validate(self, prefix: str = "stream.") -> StreamSettings:
        """Self, or StreamError naming the first setting out of range (`prefix`: "--" for the flags)."""
        lo, hi = _BALLS_RANGE
        if not (isinstance(self.balls, int) and lo <= self.balls <= hi):
            raise StreamError(f"{prefix}balls = {self.balls!r}: out of range (allowed: an integer {lo} to {hi})")
        lo, hi = _INTERVAL_RANGE_S
        if not (isinstance(self.interval_s, (int, float)) and lo <= self.interval_s <= hi):
            raise StreamError(f"{prefix}interval_s = {self.interval_s!r}: out of range (allowed: {lo:g} to {hi:g} s)")
        if self.return_motion not in RETURN_MOTIONS:
            raise StreamError(f"{prefix}return_motion = {self.return_motion!r}: allowed: {', '.join(RETURN_MOTIONS)}")
        lo, hi = _SORT_APART_RANGE_M
        if not (isinstance(self.sort_apart_m, (int, float)) and lo <= self.sort_apart_m <= hi):
            raise StreamError(f"{prefix}sort_apart_m = {self.sort_apart_m!r}: out of range (allowed: {lo:g} to {hi:g} m)")
        if not (isinstance(self.first_seed, int) and 0 <= self.first_seed < 2**31 - self.balls):
            raise StreamError(f"{prefix}seed = {self.first_seed!r}: out of range (allowed: 0 to 2**31-1 for every ball)")
        return self


def check_scenario(scenario: Scenario) -> None:
    """StreamError unless a stream can run the scenario: contact physics
    (the kinematic fidelity writes the arm's state from t_c, which a stream's
    next catch cannot follow)."""
    if scenario.simulation.fidelity != "dynamic":
        raise StreamError("simulation.fidelity = kinematic: a stream runs the dynamic fidelity only")


def parked_m(scenario: Scenario, i: int) -> np.ndarray:
    """Where ball slot i lies before its first launch: on the floor, behind
    the camera (out of its view) and so out of every path; a row across."""
    eye = np.asarray(scenario.perception.camera_position_m, float)
    look = np.asarray(scenario.perception.camera_look_at_m, float) - eye
    back = -look[:2] / max(np.linalg.norm(look[:2]), 1e-9)
    side = np.array([-back[1], back[0]])
    xy = eye[:2] + _PARKED_BEHIND_CAMERA_M * back + _PARKED_APART_M * i * side
    xy = np.clip(xy, [_FLOOR_XY_M[0][0], _FLOOR_XY_M[1][0]], [_FLOOR_XY_M[0][1], _FLOOR_XY_M[1][1]])
    return np.array([xy[0], xy[1], scenario.ball.radius_m])


def ball_slots(scenario: Scenario, settings: StreamSettings) -> int:
    """How many balls the plant holds: a slot is fired again n·Δ after its
    last launch, which must be later than that ball's trial can last."""
    return min(settings.balls, 1 + math.ceil(scenario.simulation.max_time_s / settings.interval_s + 1e-9))


@dataclass
class StreamResult:
    """One record (and trace) per ball, in launch order, and the stream's wall time."""

    results: list[TrialResult]
    launch_times_s: list[float]
    wall_time_s: float


@dataclass
class _Ball:
    index: int
    seed: int
    slot: int
    launch: Launch
    t_launch_s: float
    monitor: SimulationMonitor
    handles: object  # the diagram's handles with this ball's slot as the station's ball (its monitor's)
    watching: bool = True
    t_on_s: float | None = None  # when the controller took this ball on (its launch, or the move from the last)
    t_off_s: float | None = None  # when it left it for the next
    final_fsm: FsmState | None = None  # the FSM the controller left this ball with
    perception: object = None  # what perception saw of it, taken when the controller left it
    learning: dict | None = None  # a learning stream's: where it was aimed, from what, and its landing's report


class _StreamDriver:
    """The simulator's monitor for the whole stream: each ball's monitor,
    the launches and the controller's moves from ball to ball."""

    def __init__(self, simulator, handles, scenario: Scenario, settings: StreamSettings, design, aims: StreamAims):
        self._sim, self._h, self._s, self._settings = simulator, handles, scenario, settings
        self._design = design
        self._aims = aims
        self._slots = len(handles.station.balls)
        dt = scenario.simulation.time_step_s
        self.launch_times_s = [round(k * settings.interval_s / dt) * dt for k in range(settings.balls)]
        self.balls: list[_Ball] = []
        self.current = 0  # the ball the controller is on
        self._returning = False  # `ready`: the arm is on its way back for the current ball
        self._speed_fraction = scenario.catch.speed_fraction_max

    # --- the launcher -------------------------------------------------------
    def launch_next(self, root) -> _Ball:
        k = len(self.balls)
        seed = self._settings.first_seed + k
        slot = k % self._slots
        if any(other.slot == slot and other.watching for other in self.balls):  # ball_slots() rules it out
            raise RuntimeError(f"ball {k}'s slot {slot} still holds a ball in play")
        launch = draw_launch(self._s, seed)
        handles = dataclasses.replace(self._h, station=self._h.station.for_ball(slot))
        station = handles.station
        station.launch_ball(station.plant.GetMyMutableContextFromRoot(root), launch, self._s.flight.spin_radps)
        monitor = SimulationMonitor(
            self._sim, handles, self._s, fsm_of=lambda r, k=k: self._fsm_of(r, k), clear_torque_log=False
        )
        ball = _Ball(k, seed, slot, launch, self.launch_times_s[k], monitor, handles)
        if k == 0:
            ball.t_on_s = ball.t_launch_s
            ball.learning = self._aims.turn_to(0, ball.t_launch_s)
        self.balls.append(ball)
        return ball

    def _fsm_of(self, root, k: int) -> FsmState:
        ball = self.balls[k]
        if ball.final_fsm is not None:
            return ball.final_fsm
        if k == self.current:
            planner = self._h.planner
            return planner.fsm(planner.GetMyContextFromRoot(root))
        return FsmState()  # launched, not yet the controller's

    # --- the controller's move to the next ball --------------------------------
    def _approach_from(self, planner_ctx, fsm: FsmState, t: float):
        """The way on from the reference's state now (planning/stream_motion.py)."""
        current = self._h.planner._trajectory(planner_ctx, fsm)
        q, qd, _ = fsm_steps.reference(current, t, self._design.q_ready_rad)
        return approach_motion(t, q, qd, current, self._design.q_ready_rad, self._speed_fraction)

    def _return_to_ready(self, root, t: float) -> None:
        """`ready`: done with its ball, the arm heads for the ready posture at
        once, before the next ball is in the air (`direct` waits for the next
        ball and plans its catch from wherever the throw left the arm)."""
        planner = self._h.planner
        planner_ctx = planner.GetMyMutableContextFromRoot(root)
        planner.set_approach(planner_ctx, self._approach_from(planner_ctx, planner.fsm(planner_ctx), t))
        self._returning = True

    def _move_on(self, root, t: float) -> None:
        h = self._h
        planner = h.planner
        planner_ctx = planner.GetMyMutableContextFromRoot(root)
        fsm = planner.fsm(planner_ctx)
        left = self.balls[self.current]
        left.final_fsm, left.t_off_s = fsm, t
        left.perception = perception_metrics(self._s, h, root, fsm, left.launch, t_launch_s=left.t_launch_s)
        approach = self._approach_from(planner_ctx, fsm, t)
        self.current += 1
        self._returning = False
        nxt = self.balls[self.current]
        nxt.t_on_s = t
        nxt.learning = self._aims.turn_to(nxt.index, t)
        camera = self._s.perception.mode == "camera"
        afresh = [planner, h.selector, *h.seeded, h.predictor]
        for system in dict.fromkeys(afresh):  # each once
            if camera and system is h.predictor:
                continue  # the camera's tracker keeps what it has seen of the next ball (below)
            system.SetDefaultContext(system.GetMyMutableContextFromRoot(root))
        if camera:
            h.predictor.move_on(h.predictor.GetMyMutableContextFromRoot(root))
        for system in h.seeded:
            system.trial_seed.set(system.GetMyMutableContextFromRoot(root), nxt.seed)
        planner_ctx = planner.GetMyMutableContextFromRoot(root)
        planner.set_approach(planner_ctx, approach)
        not_before_s = t if self._settings.return_motion == "direct" else approach.end_time_s
        selector_ctx = h.selector.GetMyMutableContextFromRoot(root)
        h.selector.set_state(selector_ctx, SelectorState(start=approach, not_before_s=not_before_s))
        if h.ball_slot is not None:
            h.ball_slot.set_slot(h.ball_slot.GetMyMutableContextFromRoot(root), nxt.slot)

    def _controller_done(self, root, t: float) -> bool:
        """The controller's own decision to leave the current ball: its FSM is
        done with it (`done_with_ball`: from the time it took the ball on)."""
        ball = self.balls[self.current]
        planner = self._h.planner
        fsm = planner.fsm(planner.GetMyContextFromRoot(root))
        return done_with_ball(fsm, t, ball.t_on_s)

    # --- after every step ------------------------------------------------------
    def __call__(self, root):
        t = root.get_time()
        for ball in self.balls:
            if ball.watching:
                status = ball.monitor(root)
                if status.severity() == EventStatus.Severity.kReachedTermination:
                    ball.watching = False
                    landing = ball.monitor.landing
                    if landing is not None and ball.learning is not None:
                        ball.learning["landing_report"] = self._aims.landed(
                            ball.index, ball.seed, ball.t_launch_s, landing.point_m, landing.t_s - ball.t_launch_s,
                            ball.learning["aim_m"],
                        )
                elif t >= ball.t_launch_s + self._s.simulation.max_time_s - 1e-9:
                    ball.watching = False  # its trial's time is up, as a single trial's
        done = self._controller_done(root, t)
        if done and self._settings.return_motion == "ready" and not self._returning:
            self._return_to_ready(root, t)
        if done and self.current + 1 < len(self.balls):
            self._move_on(root, t)
        if len(self.balls) < self._settings.balls and t >= self.launch_times_s[len(self.balls)] - 1e-9:
            self.launch_next(root).monitor(root)  # its first look, at the launch instant
        if self.finished(root, t):
            return EventStatus.ReachedTermination(self._h.diagram, "stream done")
        return EventStatus.Succeeded()

    def finished(self, root, t: float) -> bool:
        if len(self.balls) < self._settings.balls or any(b.watching for b in self.balls):
            return False
        return self.current == len(self.balls) - 1 and self._controller_done(root, t)

    def close(self, root) -> None:
        """The last ball's FSM and perception, as the controller has them at the end."""
        last = self.balls[self.current]
        if last.t_off_s is None:
            last.t_off_s = root.get_time()
        if last.final_fsm is None:
            planner = self._h.planner
            last.final_fsm = planner.fsm(planner.GetMyContextFromRoot(root))
            last.perception = perception_metrics(
                self._s, self._h, root, last.final_fsm, last.launch, t_launch_s=last.t_launch_s
            )


def run_stream(scenario: Scenario, settings: StreamSettings, *, progress=None) -> StreamResult:
    """The stream of `settings` on `scenario`'s geometry, planner and perception."""
    settings.validate()
    check_scenario(scenario)
    wall0 = time.perf_counter()
    design = load_design(scenario)
    aims = StreamAims(scenario, design, sort_apart_m=settings.sort_apart_m, learn=settings.learn, sensor=settings.sensor)
    handles = build_diagram(
        scenario, design, settings.first_seed, ball_slots=ball_slots(scenario, settings), throw_planner=aims.throw_planner
    )
    simulator = Simulator(handles.diagram)
    simulator.set_target_realtime_rate(0.0)
    root = simulator.get_mutable_context()
    handles.start_trial(root, settings.first_seed)
    station = handles.station
    plant = station.plant
    ctx = plant.GetMyMutableContextFromRoot(root)
    plant.SetPositions(ctx, station.iiwa, design.q_ready_rad)
    plant.SetVelocities(ctx, station.iiwa, np.zeros(7))
    half = scenario.gripper.preclose_width_m / 2
    plant.SetPositions(ctx, station.wsg, [half, half])
    for i, body in enumerate(station.ball_bodies):
        plant.SetFreeBodyPose(ctx, body, RigidTransform(parked_m(scenario, i)))
    ResetIntegratorFromFlags(simulator, "runge_kutta2", scenario.simulation.time_step_s)
    driver = _StreamDriver(simulator, handles, scenario, settings, design, aims)
    driver.launch_next(root)  # ball 0 at t = 0, before the first step, as a single trial's
    simulator.set_monitor(driver)
    t_end = driver.launch_times_s[-1] + scenario.simulation.max_time_s + 1.0
    simulator.Initialize()
    reported = 0
    while root.get_time() < t_end - 1e-9:
        status = simulator.AdvanceTo(min(t_end, root.get_time() + 0.5))
        if progress is not None:
            done = sum(1 for b in driver.balls if not b.watching)
            if done > reported:
                progress(done, settings.balls)
                reported = done
        if status.reason() == status.ReturnReason.kReachedTerminationCondition:
            break
    driver.close(root)
    results = []
    for ball in driver.balls:
        fsm = ball.final_fsm if ball.final_fsm is not None else FsmState()
        record, trace = monitored_record(
            aims.judged(ball.index), ball.seed, ball.launch, fsm, ball.monitor, ball.handles, root, error=None,
            perception=ball.perception, arm_window_s=_arm_window(ball),
        )
        record, trace = in_ball_time(record, trace, ball.t_launch_s)
        on_s, off_s = _arm_window(ball)
        record = dataclasses.replace(record, extras={
            "stream_ball": ball.index, "stream_t_launch_s": ball.t_launch_s, "stream_slot": ball.slot,
            # When the controller took this ball on and left it, in the ball's time: the arm's metrics are from then.
            "stream_controller_on_s": [on_s - ball.t_launch_s, off_s - ball.t_launch_s],
            **({} if ball.learning is None else {"learning": ball.learning}),
        })
        results.append(TrialResult(trial=record, trace=trace))
    return StreamResult(results, driver.launch_times_s, time.perf_counter() - wall0)


def _arm_window(ball: _Ball) -> tuple[float, float]:
    """The stretch of the stream's clock the controller spent on this ball
    (none at all: an empty stretch at its launch)."""
    if ball.t_on_s is None:
        return (ball.t_launch_s, ball.t_launch_s - 1.0)
    t_off = ball.t_off_s if ball.t_off_s is not None else float("inf")
    return (ball.t_on_s, t_off)


def in_ball_time(record: TrialRecord, trace: dict, t0_s: float) -> tuple[TrialRecord, dict]:
    """The record and trace of a ball launched at `t0_s` on the stream's
    clock, in the ball's own time (its launch at 0), as a single trial's."""
    if t0_s == 0.0:
        return record, trace

    def shift(x):
        return None if x is None else float(x) - t0_s

    changes = {
        "fsm": tuple(dataclasses.replace(e, t_s=shift(e.t_s)) for e in record.fsm),
        "t_c_s": shift(record.t_c_s),
        "phases": tuple(
            dataclasses.replace(p, t_start_s=shift(p.t_start_s), t_end_s=shift(p.t_end_s)) for p in record.phases
        ),
    }
    if record.release is not None:
        changes["release"] = dataclasses.replace(record.release, t_r_s=shift(record.release.t_r_s))
    if record.landing is not None:
        changes["landing"] = dataclasses.replace(record.landing, t_s=shift(record.landing.t_s))
    if record.perception_metrics is not None:
        pm = record.perception_metrics
        changes["perception_metrics"] = dataclasses.replace(
            pm, t_first_detection_s=shift(pm.t_first_detection_s), t_usable_prediction_s=shift(pm.t_usable_prediction_s)
        )
    if record.contact_metrics is not None:
        cm = record.contact_metrics
        changes["contact_metrics"] = dataclasses.replace(
            cm, release_disturbed_t_s=shift(cm.release_disturbed_t_s), ball_collision_t_s=shift(cm.ball_collision_t_s)
        )
    trace = dict(trace)
    if "t_s" in trace:
        trace["t_s"] = np.asarray(trace["t_s"]) - t0_s
    return dataclasses.replace(record, **changes), trace
