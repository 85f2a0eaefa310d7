"""Catch planning beside the control loop, in a process of its own.

A catch plan takes tens of milliseconds (about 90 IK solves per trial), far
more than the controller's 5 ms tick, so the tick never waits for one: it
hands the planner a request (the selector's state, the prediction, the time
the plan is to start at, the trial) and goes on with the plan in force; the
next ticks pick the answer up when it is there. A process and not a thread:
the IK solves hold Python's lock, and a tick waiting for it would miss its
deadline. The planning itself is planning/catch_selection.py's, the grasp
selector's in the in-process trial.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import time

from catchthrow.config import scenario_from_yaml
from catchthrow.hardware.realtime import realtime_permitted
from catchthrow.runner.pool import die_with_parent


def catch_selection_for(scenario, design, throw_planner):
    """The selector the in-process dynamic trial uses (sim/diagram.py's settings)."""
    from catchthrow.planning.catch import CONTACT_TILT_PENALTY_PER_RAD
    from catchthrow.planning.fsm import DYNAMIC_CONFIRMATION_DELAY_S
    from catchthrow.systems.grasp_selector import catch_selection

    return catch_selection(
        scenario.catch,
        scenario.base_position_m(),
        design.q_ready_rad,
        throw_speed_ratio=throw_planner.speed_ratio(),
        confirmation_delay_s=DYNAMIC_CONFIRMATION_DELAY_S,
        retry_after_no_catch=True,
        rescue_speed_fraction_max=min(scenario.catch.rescue_speed_fraction_max, scenario.catch.speed_fraction_max),
        tilt_penalty_per_rad=CONTACT_TILT_PENALTY_PER_RAD,
    )


def _serve(scenario_yaml: str, conn) -> None:
    # The parent ends this process (die_with_parent, and `close`); Ctrl-C is the parent's.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()
    # Below the control loop: a plan may wait for a core, a tick should not. Where the loop runs
    # SCHED_FIFO it preempts this process anyway, and a lower niceness would only hand the
    # planner's core to the machine's other work (every catch late); elsewhere the niceness is
    # what keeps the loop ahead. (Never SCHED_IDLE: on a busy machine it would get nothing.)
    if not realtime_permitted():
        os.nice(PLANNER_NICENESS)
    from catchthrow.planning.design import load_design
    from catchthrow.planning.throw_planner import ScenarioThrowPlanner

    scenario = scenario_from_yaml(scenario_yaml)
    design = load_design(scenario)
    selection = catch_selection_for(scenario, design, ScenarioThrowPlanner(scenario, design))
    conn.send(("ready", _warm_up(scenario, selection)))
    while True:
        try:
            request = conn.recv()
        except EOFError:
            return
        if request is None:
            return
        tag, state, prediction, t_s, trial_seed = request
        wall0, cpu0 = time.perf_counter(), time.process_time()
        new = selection.update(state, prediction, t_s, trial_seed)
        # Wall and CPU time: a plan that waited for a core differs from one that had more to do.
        conn.send((tag, None if new is state else new, time.perf_counter() - wall0, time.process_time() - cpu0))


WARM_UP_PLANS = 3
PLANNER_NICENESS = 10


def _warm_up(scenario, selection) -> float:
    """Plan the first catch of a few of the scenario's own launches, and drop them: a process's
    first plans run code and fill caches that later ones find ready. Each is planned from the
    first prediction the tracker publishes (its noisy frames, perception/mocap.py), as a trial's
    first plan is. Returns the longest one's wall time (s): the first plan lead's estimate."""
    from catchthrow.config.launcher import draw_launch
    from catchthrow.flight import ballistics
    from catchthrow.perception import ball_track, mocap
    from catchthrow.planning.catch_selection import SelectorState

    P = scenario.perception
    sigma = mocap.measurement_sigma_m(P.mocap_noise_std_m)
    longest = 0.0
    for k in range(WARM_UP_PLANS):
        seed = 2**31 - 1 - k  # seeds no trial uses
        launch = draw_launch(scenario, seed)
        track, frame = ball_track.Track(), 0
        while track.prediction is None and frame < 1000:
            t = frame / P.mocap_rate_hz
            p = mocap.measured_centre_m(
                ballistics.position_at(launch.position_m, launch.velocity_mps, t), P.mocap_noise_std_m,
                scenario.random_seed, seed, frame,
            )
            track = ball_track.deliver(track, [(t, p, sigma)], t + P.mocap_latency_s, min_detections=P.min_detections,
                                       usable_position_std_m=P.usable_position_std_m)
            frame += 1
        if track.prediction is None:
            continue
        wall0 = time.perf_counter()
        selection.update(SelectorState(), track.prediction, track.t_first_prediction_s, seed)
        longest = max(longest, time.perf_counter() - wall0)
    return longest


class CatchPlanningProcess:
    def __init__(self, scenario_yaml: str):
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(target=_serve, args=(scenario_yaml, child), daemon=True, name="catch-planner")
        self._process.start()
        child.close()
        answer = self._conn.recv()
        if not (isinstance(answer, tuple) and answer[0] == "ready"):
            raise RuntimeError("the catch planner did not start")
        self.warm_plan_wall_s = float(answer[1])  # a plan's wall time, warm: the first lead's estimate
        self._next_tag = 0
        self.in_flight: tuple | None = None  # (tag, t_s, wall submitted)

    def submit(self, state, prediction, t_s: float, trial_seed: int) -> None:
        self._next_tag += 1
        self._conn.send((self._next_tag, state, prediction, t_s, trial_seed))
        self.in_flight = (self._next_tag, t_s, time.perf_counter())

    def poll(self):
        """(tag, t_s, new state or None when unchanged, compute s, its CPU s, wall s submitted to
        answered) of a finished request, else None."""
        if self.in_flight is None or not self._conn.poll():
            return None
        tag, new, compute_s, cpu_s = self._conn.recv()
        sent_tag, t_s, wall0 = self.in_flight
        self.in_flight = None
        if tag != sent_tag:
            return None
        return tag, t_s, new, compute_s, cpu_s, time.perf_counter() - wall0

    def forget(self) -> None:
        """Drop the answer to the request in flight (a new trial): it is read and thrown away."""
        if self.in_flight is not None:
            self._conn.recv()
            self.in_flight = None

    def close(self) -> None:
        try:
            self._conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        self._process.join(timeout=2)
        if self._process.is_alive():
            os.kill(self._process.pid, signal.SIGKILL)
