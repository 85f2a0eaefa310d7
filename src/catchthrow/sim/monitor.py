"""Simulation monitor (paper §4A): a simulator callback run after every step.

It logs the trace, and in `kinematic` fidelity it does what the paper's
monitor does, applying the pure functions of sim/kinematic_ball.py to the
plant:
- at the first step after t_c it checks eq. (1) on the TRUE ball
  (`grasp_misses`): the planner confirmed from what perception published, and
  if the real ball was not within ε_c of the hand at t_c the fingers close on
  nothing: the ball is not attached and the simulation ends there (the trial
  records `missed_grasp`, not caught);
- from t_c to the end of the throw trajectory it writes the planned arm
  state into the plant (bypassing the inverse dynamics controller);
- from t_c to t_r the ball rides with the gripper (`ride_state`): the
  fingers centre it on p_GB over the closing time, then hold it there — as
  long as the grip can carry it: when the force the ride needs,
  m ‖a_ball − g‖, exceeds the friction grip 2 μ F_grip (`grip_slips`), the
  ball slips and the simulation ends there (nothing more to measure; the
  trial records `grasp_slip` from this monitor's outcome);
- at t_r it sets the ball's free-body velocity from the gripper motion at
  p_GB (eq. 10, `release_state`) and lets it fly;
- in free flight it detects the landing (ball centre at z_target + r),
  solving eq. (11) inside the last step (`landing_in_step`), and ends the
  simulation.

What it measured is returned once, as a frozen `MonitorOutcome`
(`SimulationMonitor.outcome()`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.framework import EventStatus

from catchthrow.planning.failure import FailureReason
from catchthrow.planning.fsm import FsmState, Mode
from catchthrow.robot import batched_kinematics, kinematics
from catchthrow.robot.limits import TORQUE_LIMIT_NM
from catchthrow.sim import kinematic_ball
from catchthrow.sim.plant_state import StateColumns
from catchthrow.sim.trace import SAME_TIME_S, TRACE_FIELDS
from catchthrow.systems.tactile_sensor import ball_contacts


class EndReason(str, enum.Enum):
    """Why the monitor ended the simulation (None in the outcome: it did not;
    the simulator ran to max_time_s or raised)."""

    LANDED = "landed"  # the released ball reached the target plane
    SLIPPED = "slipped"  # the held ball slipped from the grip before release
    MISSED_GRASP = "missed_grasp"  # confirmed from the estimate, but the true ball was not in the hand
    DROPPED = "dropped"  # dynamic: the held ball left the hand before release
    FAILED = "failed"  # the planner's FSM failed


@dataclass(frozen=True)
class ReleaseEvent:
    t_s: float  # t_r as simulated (dynamic: when the fingers let go of the ball)
    ball_velocity_mps: np.ndarray  # (3,) kinematic: eq. (10), as set on the ball; dynamic: as simulated
    ball_position_m: np.ndarray | None = None  # dynamic: where the ball was when let go (kinematic: p_GB at q_r)
    ball_angular_velocity_radps: np.ndarray | None = None  # its spin (kinematic: the hand's ω at t_r)


@dataclass(frozen=True)
class LandingEvent:
    point_m: np.ndarray  # (3,) ball centre on the plane z_target + r
    t_s: float


@dataclass(frozen=True)
class SlipEvent:
    t_s: float  # the step at which the grip could no longer carry the ball
    force_n: float  # m ‖a − g‖ the ride needed there
    capacity_n: float  # 2 μ F_grip


@dataclass(frozen=True)
class MissedGraspEvent:
    t_c_s: float  # the planner's confirmation (eq. 1 on the estimate)
    distance_m: float  # the TRUE ‖p_o − p_c‖ at t_c
    epsilon_c_m: float


@dataclass(frozen=True)
class ContactMeasurements:
    """Dynamic fidelity: what the contact simulation did, measured on the plant
    (nothing is written; these are the physics' own results)."""

    touched_hand: bool  # the ball touched the gripper (fingers or palm) at some point
    peak_contact_force_n: float  # largest ball–robot contact force
    ball_slip_in_hand_m: float | None  # max motion of the ball in the gripper frame from t_c to t_r
    drop_t_s: float | None  # the held ball left the hand before release
    disturbed_t_s: float | None  # first ball–robot contact after separation
    tracking_error_at_release_rad: float | None  # max_j |q_j(t_r) − q_r,j|
    peak_torque_demand_ratio: np.ndarray  # (7,) max |τ_cmd,j| / τ_max,j before the saturation
    torque_saturation_s: float  # time with some joint's demand above its limit
    torque_saturation_in_throw_s: float  # ... of it between t_c and t_r
    restitution_by_surface: dict[str, float | None]  # each surface the ball touched → its rebound in this plant
    hold_point_at_release_m: np.ndarray | None  # the held ball's centre in the gripper frame just before t_r
    contact_relative_speed_mps: float | None  # ‖v_ball − v_hand‖ at the ball, the step before it first touched the hand
    ball_collision_t_s: float | None = None  # a stream's: when another ball first touched this one


@dataclass(frozen=True)
class MonitorOutcome:
    """What the monitor measured in one trial."""

    release: ReleaseEvent | None
    landing: LandingEvent | None
    slip: SlipEvent | None
    peak_grip_force_n: float  # max m ‖a − g‖ over the ride (0 without a ride)
    end_reason: EndReason | None
    missed_grasp: MissedGraspEvent | None = None  # set: nothing was attached, the trial ended at t_c
    contact: ContactMeasurements | None = None  # dynamic fidelity only


class SimulationMonitor:
    """`handles`: the diagram's (`diagram`, `station`, `torque_log`: a
    per-step log of the arm's torque command before its limit, `planner`).
    `fsm_of(root_context)`: where the planner's FSM comes from (default:
    the diagram's planner; the hardware station's is the controller's,
    received over LCM). `t0_s`: the launch time in the
    simulator's clock (the trace and the events are in the trial's time,
    from the launch)."""

    def __init__(self, simulator, handles, scenario, *, fsm_of=None, t0_s: float = 0.0, clear_torque_log: bool = True):
        self._sim = simulator
        self._h = handles
        self._fsm_of = fsm_of or (lambda root: handles.planner.fsm(handles.planner.GetMyContextFromRoot(root)))
        self._t0_s = float(t0_s)
        self._s = scenario
        self._plant = handles.station.plant
        # The trace: the plant's whole state [q; v] at each step, one read a step; its
        # columns (and the ball point's motion, batched) are taken out in `trace()`.
        self._t_s: list[float] = []
        self._x: list[np.ndarray] = []
        self._columns = StateColumns(handles.station)
        self._base_m = scenario.base_position_m()
        g = scenario.gripper
        self._close_time_s = max((g.open_width_m - g.closed_width_m) / 2 / g.finger_speed_mps, 1e-3)
        self._grip_capacity_n = kinematic_ball.grip_capacity_n(g.friction_coefficient, g.grip_force_n)
        self._landing_z_m = float(scenario.landing_aim_m()[2])
        # Ride state: where in G the ball was caught, and the last ride step
        # (the grip-force check differences the ball velocity across steps).
        self._p_G_caught_m: np.ndarray | None = None
        self._t_caught_s: float | None = None
        self._t_ride_s: float | None = None
        self._v_ride_mps: np.ndarray | None = None
        # What the trial reads, through outcome().
        self._peak_grip_force_n = 0.0
        self._release: ReleaseEvent | None = None
        self._landing: LandingEvent | None = None
        self._slip: SlipEvent | None = None
        self._grasp_checked = False
        self._missed_grasp: MissedGraspEvent | None = None
        self._end_reason: EndReason | None = None
        # Dynamic fidelity: the contact simulation is observed, never written.
        self._dynamic = scenario.simulation.fidelity == "dynamic"
        station = handles.station
        plant = self._plant
        self._ball_body_index = station.ball_body.index()
        self._robot_body_indices = {int(b) for inst in (station.iiwa, station.wsg) for b in plant.GetBodyIndices(inst)}
        # What each body the ball can touch is, as the records name the surfaces.
        self._surface_of_body = {int(b): "arm" for b in plant.GetBodyIndices(station.iiwa)}
        self._surface_of_body.update({int(b): "finger_pad" for b in plant.GetBodyIndices(station.wsg)})
        self._surface_of_body[int(station.gripper_body.index())] = "palm"
        self._surface_of_body[int(plant.world_body().index())] = "floor"
        others = [b for inst in station.balls if inst != station.ball for b in plant.GetBodyIndices(inst)]
        self._surface_of_body.update({int(b): "ball" for b in others})  # a stream's other balls
        self._ball_collision_t_s: float | None = None
        self._surfaces: set[str] = set()
        # The plant's state the step before the ball first touched the hand (its relative speed, in outcome()).
        self._x_before_touch: np.ndarray | None = None
        self._x_previous: np.ndarray | None = None
        self._p_G_hold_m: np.ndarray | None = None
        self._p_G_last_m: np.ndarray | None = None
        self._touched = False
        self._peak_contact_force_n = 0.0
        self._slip_max_m = 0.0
        self._drop_t_s: float | None = None
        self._disturbed_t_s: float | None = None
        self._tracking_error_rad: float | None = None
        # The torque audit: each call's (simulator time, step, in the throw); the torques themselves are
        # the diagram's log of the command (`torque_log`, a C++ sink read once, in outcome()).
        self._audit_calls: list[tuple[float, float, bool]] = []
        if self._dynamic and clear_torque_log:  # a stream's monitors share the log from the start
            handles.torque_log.FindMutableLog(simulator.get_mutable_context()).Clear()
        self._t_prev_s: float | None = None
        self._t_launch_call_s: float | None = None  # the first call's time: before any step
        # A stream's ball: the torque audit within this stretch of the simulator's clock alone (the
        # time the controller was on this ball; None: every call).
        self.arm_window_s: tuple[float, float] | None = None

    def trace(self) -> dict:
        t, x = np.asarray(self._t_s), np.asarray(self._x)
        if not len(t):
            return {k: np.asarray([]) for k in TRACE_FIELDS}
        c = self._columns
        q, qd = x[:, c.iiwa_q], x[:, c.iiwa_v]
        ee_p, ee_v = batched_kinematics.point_states(q, qd)
        return {
            "t_s": t,
            "q_rad": q,
            "qd_radps": qd,
            "ee_p_m": ee_p + self._base_m,
            "ee_v_mps": ee_v,
            "ball_p_m": x[:, c.ball_p],
            "ball_v_mps": x[:, c.ball_v],
            "wsg_width_m": x[:, c.wsg_q[0]] + x[:, c.wsg_q[1]],
        }

    @property
    def landing(self) -> LandingEvent | None:
        """The landing, once the released ball has landed (the outcome's, without the rest of it)."""
        return self._landing

    def outcome(self) -> MonitorOutcome:
        return MonitorOutcome(
            release=self._release,
            landing=self._landing,
            slip=self._slip,
            peak_grip_force_n=float(self._peak_grip_force_n),
            end_reason=self._end_reason,
            missed_grasp=self._missed_grasp,
            contact=self._contact_measurements() if self._dynamic else None,
        )

    def _contact_measurements(self) -> ContactMeasurements:
        bc = self._h.station.ball_contact
        return ContactMeasurements(
            touched_hand=self._touched,
            peak_contact_force_n=float(self._peak_contact_force_n),
            ball_slip_in_hand_m=None if self._p_G_hold_m is None else float(self._slip_max_m),
            drop_t_s=self._drop_t_s,
            disturbed_t_s=self._disturbed_t_s,
            tracking_error_at_release_rad=self._tracking_error_rad,
            **self._torque_audit(),
            restitution_by_surface={
                surface: (None if bc is None else bc.by_surface.get(surface)) for surface in sorted(self._surfaces)
            },
            hold_point_at_release_m=self._p_G_last_m,
            contact_relative_speed_mps=self._relative_speed_mps(self._x_before_touch),
            ball_collision_t_s=self._ball_collision_t_s,
        )

    def _relative_speed_mps(self, x) -> float | None:
        """‖v_ball − v_hand‖ in the plant state `x`, v_hand the gripper body's velocity at the ball's centre
        (None without a state)."""
        if x is None:
            return None
        plant, station = self._plant, self._h.station
        ctx = self._columns.scratch_context(plant)
        plant.SetPositionsAndVelocities(ctx, x)
        X_WG, V_WG = self._gripper(ctx)
        ball_p = plant.EvalBodyPoseInWorld(ctx, station.ball_body).translation()
        ball_v = plant.EvalBodySpatialVelocityInWorld(ctx, station.ball_body).translational()
        v_hand = V_WG.translational() + np.cross(V_WG.rotational(), ball_p - X_WG.translation())
        return float(np.linalg.norm(ball_v - v_hand))

    def __call__(self, root_context):
        t = root_context.get_time() - self._t0_s
        h, plant = self._h, self._plant
        fsm = self._fsm_of(root_context)
        ctx = plant.GetMyMutableContextFromRoot(self._sim.get_mutable_context())
        station = h.station
        if self._dynamic:
            return self._observe(root_context, ctx, t, fsm)
        confirmed = fsm.t_c_s is not None and t > fsm.t_c_s
        if confirmed and not self._grasp_checked:
            self._check_grasp(fsm.t_c_s)
        if confirmed and fsm.throw is not None and self._missed_grasp is None:
            traj = fsm.throw.trajectory
            if t <= traj.end_time_s + SAME_TIME_S:
                q, qd = traj.state(t)
                plant.SetPositions(ctx, station.iiwa, q)
                plant.SetVelocities(ctx, station.iiwa, qd)
            if self._release is None:
                self._ride(ctx, t)
                if self._slip is None and t >= fsm.throw.t_release_s - SAME_TIME_S:
                    self._release_ball(ctx, t)
        self._record(ctx, t)
        if self._missed_grasp is not None:
            self._end_reason = EndReason.MISSED_GRASP
            return EventStatus.ReachedTermination(h.diagram, FailureReason.MISSED_GRASP.value)
        if self._slip is not None:
            self._end_reason = EndReason.SLIPPED
            return EventStatus.ReachedTermination(h.diagram, FailureReason.GRASP_SLIP.value)
        return self._land_or_go_on(fsm)

    def _land_or_go_on(self, fsm: FsmState):
        """Both fidelities, after the step's own checks: end the trial when the
        released ball has landed (eq. 11 inside the step) or the FSM failed."""
        if self._release is not None and self._landing is None:
            self._check_landing()
        if self._landing is not None:
            self._end_reason = EndReason.LANDED
            return EventStatus.ReachedTermination(self._h.diagram, "landed")
        if fsm.mode == Mode.FAILED:
            self._end_reason = EndReason.FAILED
            return EventStatus.ReachedTermination(self._h.diagram, _failure_name(fsm))
        return EventStatus.Succeeded()

    # --- dynamic fidelity: observe the contact simulation --------------------
    def _observe(self, root_context, ctx, t, fsm: FsmState):
        """Measure what the plant did this step; end the trial at landing, a
        drop or the FSM's failure. No state of the plant is written."""
        h = self._h
        x_before = self._x_previous  # the last step's state (this one's comes next)
        self._record(ctx, t)
        force_n = self._ball_contacts(ctx, t)
        in_contact = force_n > 0.0
        if in_contact and not self._touched:
            self._x_before_touch = x_before
        elif not self._touched:
            self._x_previous = self._x[-1]
        self._touched |= in_contact
        self._peak_contact_force_n = max(self._peak_contact_force_n, force_n)
        dt = 0.0 if self._t_prev_s is None else t - self._t_prev_s
        self._t_prev_s = t
        throw = fsm.throw
        in_throw = throw is not None and fsm.t_c_s is not None and fsm.t_c_s <= t <= throw.t_release_s
        self._audit_calls.append((root_context.get_time(), dt, in_throw))
        if throw is not None and fsm.t_c_s is not None and t >= fsm.t_c_s and self._release is None:
            X_WG, _ = self._gripper(ctx)
            p_G = X_WG.inverse().multiply(self._plant.EvalBodyPoseInWorld(ctx, h.station.ball_body).translation())
            if self._p_G_hold_m is None:
                self._p_G_hold_m = p_G
            moved_m = float(np.linalg.norm(p_G - self._p_G_hold_m))
            if t < throw.t_release_s:
                self._p_G_last_m = p_G
                self._slip_max_m = max(self._slip_max_m, moved_m)
                if moved_m > self._s.ball.radius_m:  # the ball is no longer between the fingers
                    self._drop_t_s = float(t)
                    self._end_reason = EndReason.DROPPED
                    return EventStatus.ReachedTermination(h.diagram, FailureReason.DROP.value)
            else:
                if self._tracking_error_rad is None:
                    q = self._plant.GetPositions(ctx, h.station.iiwa)
                    self._tracking_error_rad = float(np.max(np.abs(q - throw.q_r_rad)))
                if not in_contact:  # the fingers have let go: the ball flies from here
                    ball = h.station.ball_body
                    V = self._plant.EvalBodySpatialVelocityInWorld(ctx, ball)
                    p = self._plant.EvalBodyPoseInWorld(ctx, ball).translation()
                    self._release = ReleaseEvent(
                        t_s=float(t), ball_velocity_mps=V.translational().copy(), ball_position_m=p.copy(),
                        ball_angular_velocity_radps=V.rotational().copy(),
                    )
        elif self._release is not None and in_contact and self._disturbed_t_s is None:
            self._disturbed_t_s = float(t)
        return self._land_or_go_on(fsm)

    def _ball_contacts(self, ctx, t: float) -> float:
        """Note the surfaces the ball touches now; return the largest contact
        force between it and any body of the robot (0: no contact).

        Nothing at the launch instant itself, before the trial's first step:
        a discrete plant reports the contact results of its last step, which
        on a reused diagram is the previous trial's (measured: 49 N of the
        ball in the fingers, at trial 308's launch after 307)."""
        if self._t_launch_call_s is None:
            self._t_launch_call_s = t
        if t <= self._t_launch_call_s:
            return 0.0
        results = self._plant.get_contact_results_output_port().Eval(ctx)
        peak = 0.0
        for other, info in ball_contacts(results, self._ball_body_index):
            surface = self._surface_of_body.get(int(other), "other")
            self._surfaces.add(surface)
            if surface == "ball" and self._ball_collision_t_s is None:
                self._ball_collision_t_s = t
            if other in self._robot_body_indices:
                peak = max(peak, float(np.linalg.norm(info.contact_force())))
        return peak

    def _torque_audit(self) -> dict:
        """The inverse dynamics controller's demand before the torque limit, at each step the monitor saw:
        its peak per joint and how long some joint asked for more than its rated torque (the Saturation
        block then cut it to the limit), in all and between t_c and t_r. The demand is the diagram's log
        of it (the value the monitor's context holds at each call, evaluated in C++ at the step's end)."""
        peak, saturated_s, saturated_in_throw_s = np.zeros(7), 0.0, 0.0
        calls = self._audit_calls
        if self.arm_window_s is not None:
            lo, hi = self.arm_window_s
            calls = [c for c in calls if lo - 1e-9 <= c[0] <= hi + 1e-9]
        if calls:
            log = self._h.torque_log.FindLog(self._sim.get_context())
            times, tau = log.sample_times(), log.data()
            t_calls = np.array([call[0] for call in calls])
            # The latest sample at each call's time: the state the call saw.
            i = np.searchsorted(times, t_calls, side="right") - 1
            if np.any(i < 0) or np.any(np.abs(times[i] - t_calls) > 1e-12):
                raise RuntimeError("the torque log has no sample at a monitored step")
            ratio = np.abs(tau[:, i]).T / TORQUE_LIMIT_NM
            peak = np.max(ratio, axis=0)
            for (_, dt, in_throw), over in zip(calls, np.any(ratio > 1.0, axis=1), strict=True):
                if over:  # summed in step order, as the steps come
                    saturated_s += dt
                    if in_throw:
                        saturated_in_throw_s += dt
        return {
            "peak_torque_demand_ratio": peak,
            "torque_saturation_s": float(saturated_s),
            "torque_saturation_in_throw_s": float(saturated_in_throw_s),
        }

    # --- kinematic ball handling ------------------------------------------
    def _gripper(self, ctx):
        """(X_WG, V_WG): the gripper body's pose and spatial velocity in the world."""
        body = self._h.station.gripper_body
        X = self._plant.EvalBodyPoseInWorld(ctx, body)
        V = self._plant.EvalBodySpatialVelocityInWorld(ctx, body)
        return X, V

    def _check_grasp(self, t_c_s):
        """Eq. (1) on the truth, once: is the real ball within ε_c of the grasp
        point at t_c? Read from the trace sample at t_c, the plant state the
        planner decided on (this call is one step later). If not, the planner
        was misled by its estimate and nothing is attached (`missed_grasp`)."""
        self._grasp_checked = True
        i = int(np.argmin(np.abs(np.asarray(self._t_s) - t_c_s)))
        x, c = self._x[i], self._columns
        ee_p, _ = batched_kinematics.point_states(x[c.iiwa_q], x[c.iiwa_v])
        distance = kinematic_ball.grasp_distance_m(x[c.ball_p], ee_p[0] + self._base_m)
        eps = self._s.catch.epsilon_c_m
        if kinematic_ball.grasp_misses(distance, eps):
            self._missed_grasp = MissedGraspEvent(t_c_s=float(t_c_s), distance_m=distance, epsilon_c_m=eps)

    def _ride(self, ctx, t):
        X_WG, V_WG = self._gripper(ctx)
        ball = self._h.station.ball_body
        if self._p_G_caught_m is None:
            p_W = self._plant.EvalBodyPoseInWorld(ctx, ball).translation()
            self._p_G_caught_m = X_WG.inverse().multiply(p_W)
            self._t_caught_s = t
        state = kinematic_ball.ride_state(
            *_arrays(X_WG, V_WG), self._p_G_caught_m, kinematics.P_GB_M, t - self._t_caught_s, self._close_time_s
        )
        if self._grip_exceeded(t, state.v_mps):
            return  # the ball keeps the state it has; the simulation ends after this step's record
        self._plant.SetFreeBodyPose(ctx, ball, RigidTransform(X_WG.rotation(), state.p_m))
        self._plant.SetFreeBodySpatialVelocity(ctx, ball, SpatialVelocity(V_WG.rotational(), state.v_mps))
        self._v_ride_mps, self._t_ride_s = state.v_mps, t

    def _grip_exceeded(self, t, v_W) -> bool:
        """Does carrying the ball from the last ride step to this one need more
        force than the fingers' friction can give? (Records the slip if so.)"""
        if t <= self._t_caught_s or self._t_ride_s is None:
            return False  # the catch step itself: no previous ride velocity to difference
        force = kinematic_ball.grip_force_n(self._s.ball.mass_kg, self._v_ride_mps, v_W, t - self._t_ride_s)
        self._peak_grip_force_n = max(self._peak_grip_force_n, force)
        if not kinematic_ball.grip_slips(force, self._grip_capacity_n):
            return False
        self._slip = SlipEvent(t_s=float(t), force_n=force, capacity_n=self._grip_capacity_n)
        return True

    def _release_ball(self, ctx, t):
        X_WG, V_WG = self._gripper(ctx)
        ball = self._h.station.ball_body
        state = kinematic_ball.release_state(*_arrays(X_WG, V_WG), kinematics.P_GB_M)
        self._plant.SetFreeBodyPose(ctx, ball, RigidTransform(X_WG.rotation(), state.p_m))
        self._plant.SetFreeBodySpatialVelocity(ctx, ball, SpatialVelocity(V_WG.rotational(), state.v_mps))
        self._release = ReleaseEvent(
            t_s=float(t), ball_velocity_mps=state.v_mps.copy(), ball_angular_velocity_radps=V_WG.rotational().copy()
        )

    def _check_landing(self):
        ts, xs, c = self._t_s, self._x, self._columns
        if len(ts) < 2:
            return
        x0, x1 = xs[-2], xs[-1]
        hit = kinematic_ball.landing_in_step(
            x0[c.ball_p], x0[c.ball_v], ts[-2], x1[c.ball_p], x1[c.ball_v], ts[-1], self._landing_z_m
        )
        if hit is not None:
            self._landing = LandingEvent(point_m=hit[0], t_s=float(hit[1]))

    # --- trace --------------------------------------------------------------
    def _record(self, ctx, t):
        x = self._plant.GetPositionsAndVelocities(ctx)
        if self._t_s and abs(self._t_s[-1] - t) < 1e-12:
            # The simulator calls the monitor again at the same time (e.g. at
            # Initialize and after an event): keep the latest state only.
            self._t_s.pop()
            self._x.pop()
        self._t_s.append(t)
        self._x.append(x)


def _arrays(X_WG, V_WG):
    """(R_WG, p_WG, v_WG, ω_WG) as numpy arrays, the frame arguments of kinematic_ball."""
    return X_WG.rotation().matrix(), X_WG.translation(), V_WG.translational(), V_WG.rotational()


def _failure_name(fsm: FsmState) -> str:
    return fsm.failure.value if fsm.failure is not None else "failed"
