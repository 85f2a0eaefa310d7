"""Simulation monitor (paper §4A): a simulator callback run after every step.

It logs the trace, and in `kinematic` fidelity it does what the paper's
monitor does:
- from t_c to the end of the throw trajectory it writes the planned arm
  state into the plant (bypassing the inverse dynamics controller);
- from t_c to t_r the ball rides with the gripper: the fingers centre it,
  moving it from where it was caught to p_GB over the closing time, then it
  is held rigidly at p_GB — as long as the grip can carry it: when the
  force the ride needs, m ‖a_ball − g‖, exceeds the friction grip 2 μ F_grip,
  the monitor lets go of the ball (it flies on from where it was) and the
  planner sees it leave the hand (`grasp_slip`);
- at t_r it sets the ball's free-body velocity from the gripper motion at
  p_GB (eq. 10) and lets it fly;
- in free flight it detects the landing (ball centre at z_target + r), solving
  eq. (11) inside the last step, and ends the simulation.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.framework import EventStatus

from catchthrow.planning import ballistics
from catchthrow.planning.fsm import Mode
from catchthrow.robot import kinematics

TRACE_FIELDS = ("t_s", "q_rad", "qd_radps", "ee_p_m", "ee_v_mps", "ball_p_m", "ball_v_mps", "wsg_width_m")


class SimulationMonitor:
    def __init__(self, simulator, handles, scenario):
        self._sim = simulator
        self._h = handles
        self._s = scenario
        self._plant = handles.station.plant
        self._trace = {k: [] for k in TRACE_FIELDS}
        self._p_G_ball = None  # ball centre in G when caught
        self._t_caught = None
        self._t_ride = None  # last ride step (for the grip-force check)
        self._v_ride = None
        self._released = False
        self._slipped = False
        self.peak_grip_force_n = 0.0  # m ‖a_ball − g‖ over the ride
        self._grip_capacity_n = 2 * scenario.gripper.friction_coefficient * scenario.gripper.grip_force_n
        self.landing = None  # (point_m, t_s)
        self.release_ball_velocity_mps = None
        self.end_reason = None
        r = scenario.ball.radius_m
        g = scenario.gripper
        self._close_time_s = max((g.open_width_m - g.closed_width_m) / 2 / g.finger_speed_mps, 1e-3)
        self._landing_z = scenario.target.height_m + r

    def trace(self) -> dict:
        return {k: np.asarray(v) for k, v in self._trace.items()}

    def __call__(self, root_context):
        t = root_context.get_time()
        h, plant = self._h, self._plant
        fsm = h.planner.fsm(h.planner.GetMyContextFromRoot(root_context))
        ctx = plant.GetMyMutableContextFromRoot(self._sim.get_mutable_context())
        station = h.station
        if fsm.throw is not None and fsm.t_c_s is not None and t > fsm.t_c_s:
            traj = fsm.throw.trajectory
            if t <= traj.end_time_s + 1e-9:
                plant.SetPositions(ctx, station.iiwa, traj.position(t))
                plant.SetVelocities(ctx, station.iiwa, traj.velocity(t))
            if not self._released and not self._slipped:
                self._ride(ctx, t, fsm)
                if t >= fsm.throw.t_release_s - 1e-9:
                    self._release(ctx, t)
        self._record(ctx, t)
        if self._released and self.landing is None:
            self._check_landing()
        if self.landing is not None:
            self.end_reason = "landed"
            return EventStatus.ReachedTermination(h.diagram, "landed")
        if fsm.mode == Mode.FAILED:
            self.end_reason = "failed"
            return EventStatus.ReachedTermination(h.diagram, fsm.failure or "failed")
        return EventStatus.Succeeded()

    # --- kinematic ball handling ------------------------------------------
    def _gripper(self, ctx):
        body = self._h.station.gripper_body
        X = self._plant.EvalBodyPoseInWorld(ctx, body)
        V = self._plant.EvalBodySpatialVelocityInWorld(ctx, body)
        return X, V

    def _ride(self, ctx, t, fsm):
        X_WG, V_WG = self._gripper(ctx)
        ball = self._h.station.ball_body
        if self._p_G_ball is None:
            p_W = self._plant.EvalBodyPoseInWorld(ctx, ball).translation()
            self._p_G_ball = X_WG.inverse().multiply(p_W)
            self._t_caught = t
            self._t_ride = None
        # Smoothstep from where it was caught to p_GB over the closing time:
        # the ball's velocity in G is continuous (zero at both ends).
        tau = min(1.0, (t - self._t_caught) / self._close_time_s)
        s = tau * tau * (3 - 2 * tau)
        ds = 6 * tau * (1 - tau) / self._close_time_s
        p_G = (1 - s) * self._p_G_ball + s * kinematics.P_GB_M
        pd_G = ds * (kinematics.P_GB_M - self._p_G_ball)
        R = X_WG.rotation().matrix()
        p_W = X_WG.translation() + R @ p_G
        w = V_WG.rotational()
        v_W = V_WG.translational() + kinematics.cross3(w, R @ p_G) + R @ pd_G
        if self._grip_exceeded(t, v_W):
            self._slipped = True  # the ball keeps the state it has: it flies on
            return
        self._plant.SetFreeBodyPose(ctx, ball, RigidTransform(X_WG.rotation(), p_W))
        self._plant.SetFreeBodySpatialVelocity(ctx, ball, SpatialVelocity(w, v_W))
        self._v_ride, self._t_ride = v_W, t

    def _grip_exceeded(self, t, v_W) -> bool:
        """Does carrying the ball from the last ride step to this one need more
        force than the fingers' friction can give?"""
        if t <= self._t_caught or self._t_ride is None:
            return False
        a = (v_W - self._v_ride) / (t - self._t_ride)
        force = self._s.ball.mass_kg * float(np.linalg.norm(a - ballistics.GRAVITY_MPS2))
        self.peak_grip_force_n = max(self.peak_grip_force_n, force)
        return force > self._grip_capacity_n

    def _release(self, ctx, t):
        X_WG, V_WG = self._gripper(ctx)
        ball = self._h.station.ball_body
        R = X_WG.rotation().matrix()
        r = R @ kinematics.P_GB_M
        v = V_WG.translational() + kinematics.cross3(V_WG.rotational(), r)  # = J_v(q_r) q̇_r
        self._plant.SetFreeBodyPose(ctx, ball, RigidTransform(X_WG.rotation(), X_WG.translation() + r))
        self._plant.SetFreeBodySpatialVelocity(ctx, ball, SpatialVelocity(V_WG.rotational(), v))
        self._released = True
        self.release_ball_velocity_mps = v.copy()
        self.release_time_s = t

    def _check_landing(self):
        bp, bv, ts = self._trace["ball_p_m"], self._trace["ball_v_mps"], self._trace["t_s"]
        if len(bp) < 2 or bp[-1][2] > self._landing_z:
            return
        # Free flight under gravity only: eq. (11) from the previous sample is exact.
        p0, v0, t0 = np.asarray(bp[-2]), np.asarray(bv[-2]), ts[-2]
        if p0[2] < self._landing_z:
            p0, v0, t0 = np.asarray(bp[-1]), np.asarray(bv[-1]), ts[-1]
        tau = ballistics.time_to_height(p0, v0, self._landing_z)
        if not np.isfinite(tau):
            tau = 0.0
        self.landing = (ballistics.position_at(p0, v0, tau), t0 + tau)

    # --- trace --------------------------------------------------------------
    def _record(self, ctx, t):
        plant, st = self._plant, self._h.station
        q = plant.GetPositions(ctx, st.iiwa)
        qd = plant.GetVelocities(ctx, st.iiwa)
        X_WG, V_WG = self._gripper(ctx)
        r = X_WG.rotation().matrix() @ kinematics.P_GB_M
        ee_p = X_WG.translation() + r
        ee_v = V_WG.translational() + kinematics.cross3(V_WG.rotational(), r)
        ball = st.ball_body
        ball_p = plant.EvalBodyPoseInWorld(ctx, ball).translation()
        ball_v = plant.EvalBodySpatialVelocityInWorld(ctx, ball).translational()
        fingers = plant.GetPositions(ctx, st.wsg)
        tr = self._trace
        if tr["t_s"] and abs(tr["t_s"][-1] - t) < 1e-12:
            for k in TRACE_FIELDS:
                tr[k].pop()
        tr["t_s"].append(t)
        tr["q_rad"].append(q.copy())
        tr["qd_radps"].append(qd.copy())
        tr["ee_p_m"].append(ee_p)
        tr["ee_v_mps"].append(ee_v)
        tr["ball_p_m"].append(ball_p.copy())
        tr["ball_v_mps"].append(ball_v.copy())
        tr["wsg_width_m"].append(float(fingers.sum()))
