"""`catchthrow controller`: the catch-to-throw planner as a controller that
talks to an iiwa and a WSG 50 through their LCM drivers.

It reads only LCM: IIWA_STATUS (the joints, 200 Hz), SCHUNK_WSG_STATUS (the
fingers, 20 Hz), BALL_MOCAP (the ball tracker's frames) and
CATCHTHROW_LAUNCH (which trial runs); and publishes only commands:
IIWA_COMMAND (joint positions and feed-forward torques) and
SCHUNK_WSG_COMMAND (width and force), with CATCHTHROW_FSM and
CATCHTHROW_CONTROLLER for the station's record. Its clock is the status
messages' `utime`: it runs the same against a station slower than real time.

Each IIWA_STATUS is a tick, answered at once:
1. the ball frames that have arrived go to the tracker's back end
   (perception/ball_track.py, the in-process trackers');
2. the newest finished catch plan comes from the planning process
   (hardware/catch_planning_process.py) and a new request goes out when one
   is due (planning/catch_selection.py's rules, the grasp selector's);
3. one FSM transition (planning/fsm.py, the in-process planner's), the
   throw planned inline at the grasp confirmation;
4. the command: the reference for the instant it will act (the driver
   latches it at its next tick and holds it for a period: the middle of
   that period), with the inverse dynamics of its acceleration as the
   feed-forward torque (the driver compensates gravity with its own model;
   the held ball's share is added), and the gripper's target for the WSG's
   next loop tick.
Its compute per tick and the status-to-command latency are measured against
the 5 ms period and sent to the station after each trial.
"""

from __future__ import annotations

import gc
import json
import time
from dataclasses import dataclass, field

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status, lcmt_schunk_wsg_command, lcmt_schunk_wsg_status, lcmt_scope
from pydrake.lcm import DrakeLcm
from pydrake.multibody.tree import MultibodyForces

from catchthrow.config import Scenario, dump_scenario
from catchthrow.hardware import bus
from catchthrow.hardware.catch_planning_process import CatchPlanningProcess
from catchthrow.hardware.motions import Move, return_move, wsg_target_m
from catchthrow.hardware.realtime import realtime_scheduling
from catchthrow.hardware.release_rig import release_delay_s
from catchthrow.perception import ball_track, mocap
from catchthrow.planning import fsm as fsm_steps
from catchthrow.planning.catch import CatchPlan
from catchthrow.planning.catch_selection import SelectorState
from catchthrow.planning.design import load_design
from catchthrow.planning.fsm import FsmSettings, FsmState, Mode
from catchthrow.planning.throw_planner import ScenarioThrowPlanner
from catchthrow.robot import kinematics
from catchthrow.robot.control_plant import make_control_plant

MODES = list(Mode)
# The command acts from the driver's next tick for one period: aim it at the middle.
COMMAND_LEAD_PERIODS = 1.5
# The mocap frame is taken as the held ball when its centre is this close to p_GB.
IN_HAND_RADIUS_M = 0.05
STATUS_HISTORY = 64  # joint states kept for the mocap frames' exposure times
HEARTBEAT_PERIOD_S = 0.05
# A catch is planned for an instant this many times the recent plans' wall time ahead (on the
# station's clock); a plan that comes back more than LATE_PLAN_S after its start is not used
# (the arm did not start from where it starts) and is asked for again.
PLAN_LEAD_FACTOR = 1.5
LATE_PLAN_S = 2 * 0.005


@dataclass
class _Trial:
    seed: int
    t_launch_s: float
    running: bool = True
    fsm: FsmState = field(default_factory=FsmState)
    track: ball_track.Track = field(default_factory=ball_track.Track)
    selector: SelectorState = field(default_factory=SelectorState)
    in_force: object = None  # the catch plan the arm follows (None before the first)
    next_replan_s: float = 0.0
    tick_compute_s: list = field(default_factory=list)
    late_plans: int = 0
    plans: int = 0
    plan_wall_s: list = field(default_factory=list)
    plan_cpu_s: list = field(default_factory=list)  # the planner's CPU time for each
    missed_statuses: int = 0
    move: Move | None = None
    section_ms: list = field(default_factory=list)


class HardwareController:
    def __init__(
        self, scenario: Scenario, *, lcm_url: str = bus.DEFAULT_URL, wsg_schedule: str = "nearest",
        release_lead_s: float | None = None,
    ):
        if wsg_schedule not in ("nearest", "next"):
            raise ValueError(f"--wsg_schedule: {wsg_schedule!r} (allowed: nearest, next)")
        self.scenario = scenario
        self.wsg_schedule = wsg_schedule
        self.design = load_design(scenario)
        self.q_ready = np.asarray(self.design.q_ready_rad, float)
        self.settings = FsmSettings.of_scenario(scenario, self.q_ready)
        # No release preparation inside a 5 ms tick (it takes ~0.2 s): a run-time target throws
        # from its re-aimed library only here.
        self.throw_planner = ScenarioThrowPlanner(scenario, self.design, prepares=False)
        self.throw_planner.warm_up()
        self.planning = CatchPlanningProcess(dump_scenario(scenario))
        # How long before t_r the WSG's opening starts: measured on the simulated gripper unless given.
        self.release_lead_s = (
            release_delay_s(scenario, 2 * scenario.gripper.finger_speed_mps) if release_lead_s is None
            else float(release_lead_s)
        )
        self._free = make_control_plant(scenario)
        self._holding = make_control_plant(scenario, holding_ball=True)
        self._free_ctx, self._holding_ctx = self._free.CreateDefaultContext(), self._holding.CreateDefaultContext()
        self._forces = (MultibodyForces(self._free), MultibodyForces(self._holding))
        # The station's driver: the scenario's kp, Drake's critically damped kd (SimIiwaDriver).
        self._driver_kd = 2.0 * np.sqrt(scenario.controller.kp)
        self._sent: list = []  # the last commanded positions
        self.lcm = DrakeLcm(bus.check_local(lcm_url))
        self.lcm.Subscribe(bus.IIWA_STATUS, self._on_status)
        self.lcm.Subscribe(bus.WSG_STATUS, self._on_wsg)
        self.lcm.Subscribe(bus.BALL_MOCAP, self._on_mocap)
        self.lcm.Subscribe(bus.LAUNCH, self._on_launch)
        P = scenario.perception
        self._sigma_m = mocap.measurement_sigma_m(P.mocap_noise_std_m)
        self._min_detections, self._usable_std = P.min_detections, P.usable_position_std_m
        self.trial: _Trial | None = None
        self._ended_seeds: set[int] = set()
        self._t_first_status_s: float | None = None
        self._last_utime: int | None = None
        self._history: list = []  # (t_abs, q) of recent statuses
        self._wall_history: list = []  # (wall s, t_abs) of the same
        self._plan_wall_s: list = []  # every catch plan's wall time, submitted to answered
        self._wsg: tuple | None = None  # (t_abs, width_m, rate_mps)
        self._wsg_tick_s: float | None = None
        self._wsg_period_s = bus.WSG_PERIOD_S
        self._frames: list = []  # (t_exposure_abs, p) not yet delivered
        self._last_frame: tuple | None = None  # the newest (t_exposure_abs, p)
        self._q = self.q_ready.copy()
        self._qd = np.zeros(7)
        self._move: Move | None = None
        self._next_heartbeat_s = 0.0
        self.stopped = False

    # --- the loop ------------------------------------------------------------
    def run(self, *, max_wall_s: float | None = None) -> None:
        """Serve the bus. Where the OS permits (root, or CAP_SYS_NICE) the loop runs as a real-time
        process (SCHED_FIFO), as a robot's controller does: a status is answered at once, not when a
        busy core's time slice ends (the planner, started before, keeps its own lower priority).
        Python's collector runs between trials, not inside a tick."""
        self.realtime_scheduling = realtime_scheduling()
        gc.collect()
        gc.freeze()  # what exists now (models, plants, designs) is never scanned again
        wall0 = time.monotonic()
        try:
            while not self.stopped:
                self.lcm.HandleSubscriptions(50)
                if max_wall_s is not None and time.monotonic() - wall0 > max_wall_s:
                    break
        finally:
            self.planning.close()

    # --- inputs --------------------------------------------------------------
    def _on_launch(self, data: bytes) -> None:
        msg = lcmt_scope.decode(data)
        seed, running = int(msg.value[0]), msg.value[1] == 1.0
        t_launch = msg.utime * 1e-6
        trial = self.trial
        if running and (trial is None or trial.seed != seed) and seed not in self._ended_seeds:
            self.planning.forget()
            self.trial = _Trial(seed=seed, t_launch_s=t_launch)
            self._frames, self._last_frame, self._move = [], None, None
        elif not running and trial is not None and trial.seed == seed and trial.running:
            trial.running = False
            self._ended_seeds.add(seed)
            self._end_trial(trial)
            gc.enable()
            gc.collect()  # between trials, where a pause costs nothing
        if running and self.trial is not None and self.trial.running:
            gc.disable()

    def _on_wsg(self, data: bytes) -> None:
        msg = lcmt_schunk_wsg_status.decode(data)
        t = msg.utime * 1e-6
        self._wsg = (t, msg.actual_position_mm / 1e3, msg.actual_speed_mm_per_s / 1e3)
        if self._wsg_tick_s is not None and t > self._wsg_tick_s:
            self._wsg_period_s = round(t - self._wsg_tick_s, 4)  # its loop's period, as measured
        self._wsg_tick_s = t  # the WSG's loop publishes at its ticks: its phase

    def _on_mocap(self, data: bytes) -> None:
        msg = lcmt_scope.decode(data)
        frame = (msg.utime * 1e-6, np.array(msg.value[:3], float))
        self._frames.append(frame)
        self._last_frame = frame

    # --- the tick --------------------------------------------------------------
    def _on_status(self, data: bytes) -> None:
        wall0 = time.perf_counter()
        msg = lcmt_iiwa_status.decode(data)
        if self._last_utime is not None and msg.utime <= self._last_utime:
            return
        t_abs = msg.utime * 1e-6
        if self._last_utime is not None and self.trial is not None and self.trial.running:
            gap = round((msg.utime - self._last_utime) * 1e-6 / bus.IIWA_PERIOD_S)
            self.trial.missed_statuses += max(0, gap - 1)
        self._last_utime = msg.utime
        if self._t_first_status_s is None:
            self._t_first_status_s = t_abs
        self._q = np.array(msg.joint_position_measured, float)
        self._qd = np.array(msg.joint_velocity_estimated, float)
        self._history.append((t_abs, self._q))
        del self._history[:-STATUS_HISTORY]
        self._wall_history.append((wall0, t_abs))
        del self._wall_history[:-STATUS_HISTORY]
        if t_abs < self._t_first_status_s + bus.FIRST_COMMAND_DELAY_S + bus.IIWA_PERIOD_S:
            return  # the real driver refuses a command this soon after its first status
        t_cmd = t_abs + COMMAND_LEAD_PERIODS * bus.IIWA_PERIOD_S
        trial = self.trial
        if trial is not None and trial.running:
            q_d, qd_d, qdd_d, holding, marks = self._trial_tick(trial, t_abs, t_cmd)
            width, force = self._wsg_command(trial.fsm, t_abs - trial.t_launch_s, t_cmd - trial.t_launch_s)
        else:
            q_d, qd_d, qdd_d = self._idle_reference(t_abs, t_cmd)
            holding = False
            width, force = self.settings.preclose_width_m, self.scenario.gripper.grip_force_n
        self._publish_commands(msg.utime, t_abs, q_d, qd_d, qdd_d, holding, width, force)
        if trial is not None and trial.running:
            trial.tick_compute_s.append(time.perf_counter() - wall0)
            w1, w2, w3 = marks
            trial.section_ms.append(((w1 - wall0) * 1e3, (w2 - w1) * 1e3, (w3 - w2) * 1e3,
                                     (time.perf_counter() - w3) * 1e3))
        if t_abs >= self._next_heartbeat_s:
            self._heartbeat(t_abs)

    def _trial_tick(self, trial: _Trial, t_abs: float, t_cmd: float):
        t = t_abs - trial.t_launch_s
        fsm = trial.fsm
        # 1. perception: what has arrived, while the FSM still looks for the ball.
        if self._frames:
            if fsm.mode in (Mode.IDLE, Mode.PRE_GRASP):
                arrived = [(te - trial.t_launch_s, p, self._sigma_m) for te, p in self._frames if te >= trial.t_launch_s]
                trial.track = ball_track.deliver(
                    trial.track, arrived, t, min_detections=self._min_detections, usable_position_std_m=self._usable_std,
                )
            self._frames = []
        w1 = time.perf_counter()
        # 2. the catch plan: the newest answer, and a request when one is due.
        self._catch_planning(trial, t)
        w2 = time.perf_counter()
        # 3. one transition.
        new = fsm_steps.step(fsm, t, _Observed(self, trial, t), self.settings, self.throw_planner)
        w3 = time.perf_counter()
        if new is not fsm:
            trial.fsm = new
            self._send_fsm(trial)
        # 4. the reference at the command's instant.
        traj = fsm_steps.reference_trajectory(trial.fsm, lambda: trial.in_force)
        q_d, qd_d, qdd_d = fsm_steps.reference(traj, t_cmd - trial.t_launch_s, self.q_ready)
        holding = trial.fsm.t_c_s is not None and trial.fsm.mode in (Mode.GRASP_SUCCESS, Mode.THROW)
        if trial.fsm.mode == Mode.FAILED and trial.move is None:
            # A failed trial: stop where the reference is and go back to ready.
            trial.move = return_move(t_abs, q_d, qd_d, self.q_ready)
        if trial.move is not None:
            q_d, qd_d, qdd_d = trial.move.at(t_cmd)
        return q_d, qd_d, qdd_d, holding, (w1, w2, w3)

    def _catch_planning(self, trial: _Trial, t: float) -> None:
        done = self.planning.poll()
        if done is not None:
            _, t_plan, new, compute_s, cpu_s, wall_s = done
            trial.plan_wall_s.append(wall_s)
            trial.plan_cpu_s.append(cpu_s)
            self._plan_wall_s.append(wall_s)
            if new is not None:
                plan = new.plan
                if isinstance(plan, CatchPlan) and plan.t_plan_s < t - LATE_PLAN_S and trial.fsm.catch_plan is None:
                    # Too late: the arm did not start from where this plan starts. Ask again, further ahead.
                    trial.late_plans += 1
                else:
                    trial.selector = new
                    trial.plans += 1
        # The newest plan takes over at the instant it was planned from (C¹ there with the one
        # before); until t_c the FSM reads the plan in force.
        newest = trial.selector.plan
        if trial.fsm.catch_plan is None and newest is not None and newest is not trial.in_force:
            if isinstance(newest, CatchPlan):
                if t >= newest.t_plan_s - 1e-9:
                    trial.in_force = newest
            elif not isinstance(trial.in_force, CatchPlan):
                trial.in_force = newest  # a NoCatch, with no catch in hand
        if self.planning.in_flight is not None or trial.track.prediction is None or trial.fsm.catch_plan is not None:
            return
        first = trial.selector.plan is None
        if not first and t < trial.next_replan_s:
            return
        period = self.scenario.catch.replan_period_s
        trial.next_replan_s = (np.floor(t / period + 1e-9) + 1) * period
        # Plan for an instant the answer will be back by: the last plans' wall time on this
        # station's clock (a slower station gives more simulated time per wall second).
        recent = self._plan_wall_s[-5:] or [self.planning.warm_plan_wall_s]
        lead = PLAN_LEAD_FACTOR * float(np.max(recent)) * self._station_rate()
        lead = float(np.clip(lead, 2 * bus.IIWA_PERIOD_S, 0.3))
        t_plan = float(np.ceil((t + lead) / bus.IIWA_PERIOD_S) * bus.IIWA_PERIOD_S)
        self.planning.submit(trial.selector, trial.track.prediction, t_plan, trial.seed)

    def _station_rate(self) -> float:
        """Simulated seconds per wall second over the recent statuses (1 for a real robot)."""
        h = self._wall_history
        if len(h) < 16 or h[-1][0] - h[0][0] <= 0:
            return 1.0
        return float(np.clip((h[-1][1] - h[0][1]) / (h[-1][0] - h[0][0]), 0.05, 2.0))

    def _idle_reference(self, t_abs: float, t_cmd: float):
        if self._move is None:
            self._move = return_move(t_abs, self._q, np.zeros(7), self.q_ready)
        return self._move.at(t_cmd)

    def _end_trial(self, trial: _Trial) -> None:
        """The station ended the trial: go back to ready from the reference, and report."""
        t_abs = self._history[-1][0] if self._history else trial.t_launch_s
        traj = fsm_steps.reference_trajectory(trial.fsm, lambda: trial.in_force)
        q, qd, _ = fsm_steps.reference(traj, t_abs - trial.t_launch_s, self.q_ready)
        if trial.move is not None:
            q, qd, _ = trial.move.at(t_abs)
        self._move = return_move(t_abs, q, qd, self.q_ready)
        compute = np.array(trial.tick_compute_s) * 1e3
        stats = {
            "seed": trial.seed,
            "ticks": int(compute.size),
            "tick_compute_ms_p50": float(np.percentile(compute, 50)) if compute.size else None,
            "tick_compute_ms_p99": float(np.percentile(compute, 99)) if compute.size else None,
            "tick_compute_ms_max": float(compute.max()) if compute.size else None,
            "deadline_misses": int(np.sum(compute > bus.IIWA_PERIOD_S * 1e3)),
            "missed_statuses": trial.missed_statuses,
            "catch_plans": trial.plans,
            "late_catch_plans": trial.late_plans,
            "catch_plan_wall_ms_p50": float(np.median(trial.plan_wall_s) * 1e3) if trial.plan_wall_s else None,
            "catch_plan_wall_ms_max": float(np.max(trial.plan_wall_s) * 1e3) if trial.plan_wall_s else None,
            # The planner's own CPU time: against the wall time, whether a plan waited for a core.
            "catch_plan_cpu_ms_p50": float(np.median(trial.plan_cpu_s) * 1e3) if trial.plan_cpu_s else None,
            "catch_plan_cpu_ms_max": float(np.max(trial.plan_cpu_s) * 1e3) if trial.plan_cpu_s else None,
            "wsg_schedule": self.wsg_schedule,
            "release_lead_s": self.release_lead_s,
            "realtime_scheduling": getattr(self, "realtime_scheduling", False),
            # Where a tick's time goes: perception, catch planning's hand-off, the FSM, the command.
            "section_ms_p99": [float(x) for x in np.percentile(np.array(trial.section_ms), 99, axis=0)]
            if trial.section_ms else None,
            "section_ms_max": [float(x) for x in np.max(np.array(trial.section_ms), axis=0)] if trial.section_ms else None,
        }
        self.lcm.Publish(bus.CONTROLLER + "_STATS", json.dumps(stats).encode(), t_abs)

    # --- outputs ---------------------------------------------------------------
    def _publish_commands(self, utime, t_abs, q_d, qd_d, qdd_d, holding, width_m, force_n) -> None:
        msg = lcmt_iiwa_command()
        msg.utime = utime
        msg.num_joints = 7
        msg.joint_position = [float(x) for x in q_d]
        msg.num_torques = 7
        msg.joint_torque = [float(x) for x in self._feed_forward(q_d, qd_d, qdd_d, holding)]
        self.lcm.Publish(bus.IIWA_COMMAND, msg.encode(), t_abs)
        wsg = lcmt_schunk_wsg_command()
        wsg.utime = utime
        wsg.target_position_mm = float(width_m) * 1e3
        wsg.force = float(force_n)
        self.lcm.Publish(bus.WSG_COMMAND, wsg.encode(), t_abs)

    def _feed_forward(self, q_d, qd_d, qdd_d, holding: bool) -> np.ndarray:
        """τ = ID(q, q̇, q̈_d + kd (q̇_d − v_c)) of the arm's model now (holding the ball from t_c
        to release), less what the driver's own model already gives (gravity and Coriolis of
        the free arm).

        v_c is the velocity the driver will aim at while this command is in force: the
        difference of the two commands before it over its period (its discrete derivative
        samples the latched command at each tick, before the tick's own latch). Its PD
        pulls towards v_c with kd = 2 √kp; the term kd (q̇_d − v_c) moves that pull to the
        reference's velocity, which v_c trails by a period and a half."""
        q, qd = self._q, self._qd
        sent = self._sent
        sent.append(np.asarray(q_d, float))
        del sent[:-2]
        v_c = (sent[-1] - sent[-2]) / bus.IIWA_PERIOD_S if len(sent) >= 2 else np.zeros(7)
        qdd_d = np.asarray(qdd_d, float) + self._driver_kd * (np.asarray(qd_d, float) - v_c)
        free, fctx = self._free, self._free_ctx
        free.SetPositions(fctx, q)
        free.SetVelocities(fctx, qd)
        forces = self._forces[0]
        free.CalcForceElementsContribution(fctx, forces)
        base = free.CalcInverseDynamics(fctx, np.zeros(7), forces)
        if holding:
            plant, ctx, forces = self._holding, self._holding_ctx, self._forces[1]
            plant.SetPositions(ctx, q)
            plant.SetVelocities(ctx, qd)
            plant.CalcForceElementsContribution(ctx, forces)
        else:
            plant, ctx = free, fctx
        return plant.CalcInverseDynamics(ctx, np.asarray(qdd_d, float), forces) - base

    def _wsg_command(self, fsm: FsmState, t: float, t_cmd: float) -> tuple[float, float]:
        """The width to send now: the FSM's target at the instant this command stands for.

        A command sent now takes effect at the WSG's first loop tick after now (T_now); the
        next command, a status period later, at the first tick after that (T_later). With
        `nearest` a change is sent now when the FSM wants it before the midpoint of the two
        (so it happens at the effect instant nearest to when it is wanted); with `next`, when
        it is wanted by T_now (never early, up to a loop period late)."""
        force = self.scenario.gripper.grip_force_n
        lead = self.release_lead_s
        trial = self.trial
        t_close = None
        if (trial is not None and isinstance(trial.in_force, CatchPlan) and fsm.t_close_s is None
                and fsm.mode in (Mode.IDLE, Mode.PRE_GRASP) and self.settings.close_trigger == "timed"):
            t_close = fsm_steps.closing_time_s(trial.in_force, _Observed(self, trial, t), self.settings)
        if self._wsg_tick_s is None or trial is None:
            return wsg_target_m(fsm, t_cmd, self.settings, lead, t_close), force
        period = self._wsg_period_s
        t_launch = self.trial.t_launch_s

        def next_tick(t_rel: float) -> float:
            ticks = np.floor((t_rel + t_launch - self._wsg_tick_s) / period + 1e-9) + 1
            return self._wsg_tick_s + ticks * period - t_launch

        t_now = next_tick(t)
        t_later = next_tick(max(t + bus.IIWA_PERIOD_S, t_now))
        when = 0.5 * (t_now + t_later) if self.wsg_schedule == "nearest" else t_now
        return wsg_target_m(fsm, when, self.settings, lead, t_close), force

    def _send_fsm(self, trial: _Trial) -> None:
        """The FSM to the station, on each change (the station records the trial with it)."""
        self.lcm.Publish(bus.FSM, bus.encode_fsm((trial.seed, trial.fsm)), 0.0)

    def _heartbeat(self, t_abs: float) -> None:
        self._next_heartbeat_s = t_abs + HEARTBEAT_PERIOD_S
        trial = self.trial
        running = trial is not None and trial.running
        at_ready = (
            not running and self._move is not None and t_abs >= self._move.t0_s + self._move.duration_s
            and float(np.max(np.abs(self._q - self.q_ready))) < 2e-3
        )
        msg = lcmt_scope()
        msg.utime = int(round(t_abs * 1e6))
        msg.size = 3
        msg.value = [
            float(trial.seed) if trial is not None else -1.0,
            float(MODES.index(trial.fsm.mode)) if trial is not None else 0.0,
            1.0 if at_ready else 0.0,
        ]
        self.lcm.Publish(bus.CONTROLLER, msg.encode(), t_abs)

    # --- what the FSM senses ----------------------------------------------------
    def arm_state_at(self, t_abs: float) -> np.ndarray:
        """The measured joint positions at `t_abs`, interpolated between statuses."""
        h = self._history
        if not h or t_abs >= h[-1][0]:
            return self._q
        ts = np.array([x[0] for x in h])
        i = int(np.searchsorted(ts, t_abs))
        if i == 0:
            return h[0][1]
        (t0, q0), (t1, q1) = h[i - 1], h[i]
        a = (t_abs - t0) / (t1 - t0)
        return q0 + a * (q1 - q0)


class _Observed:
    """The FSM's observations, from the latest messages."""

    __slots__ = ("_c", "_trial", "_t")

    def __init__(self, controller: HardwareController, trial: _Trial, t: float):
        self._c, self._trial, self._t = controller, trial, t

    def prediction(self):
        return self._trial.track.prediction

    def catch_plan(self):
        return self._trial.in_force

    def arm_state(self):
        return self._c._q.copy(), self._c._qd.copy()

    def state_at_t_c(self, q, qd):
        return q, qd, {}

    def finger_state(self):
        w = self._c._wsg
        return (self._c.settings.preclose_width_m, 0.0) if w is None else (w[1], w[2])

    def ball_in_hand(self):
        """The newest ball frame in the gripper frame, with the arm as it was at the frame's exposure."""
        frame = self._c._last_frame
        if frame is None:
            return None
        t_exposure, p_W = frame
        X_0G = kinematics.gripper_pose(self._c.arm_state_at(t_exposure))
        p_G = X_0G[:3, :3].T @ (p_W - self._c.settings.base_m - X_0G[:3, 3])
        return p_G if np.linalg.norm(p_G - kinematics.P_GB_M) < IN_HAND_RADIUS_M else None
