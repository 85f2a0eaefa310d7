"""The ball's Drake model, generated from the scenario's `ball` section.

Pure math plus one SDF string (no pydrake import): the station parses the
string with `Parser.AddModelsFromString(ball_sdf(...), "sdf")`.

Mass properties. A tennis ball is a hollow rubber core under a felt cover;
we treat core and cover as one uniform thick shell of outer radius r and
wall w (inner radius a = r − w, a ≥ 0), whose moment of inertia about any
axis through its centre is

    I = 2/5 m (r⁵ − a⁵) / (r³ − a³)

(the difference of two solid spheres of equal density; a = 0 gives the solid
sphere 2/5 m r², a → r the thin shell 2/3 m r²). We use w = 6 mm: for the
default ball (r = 35 mm, m = 58 g) that gives 4.02e-5 kg m², within 0.5 % of
the 4.0e-5 kg m² of the hand-written model this replaces (a uniform shell
needs w = 6.2 mm for exactly that value).

Contact (point contact; Drake's continuous plant uses the Hunt–Crossley model
f = k x (1 + d ẋ), x the penetration, f ≥ 0):

* point_contact_stiffness k = 1.2e4 N/m: ITF forward-deformation test, a
  ball deforms 5.6–7.4 mm under 8.165 kg (80 N) → ~12 kN/m.
* μ = 0.8 (felt), static and dynamic.
* hunt_crossley_dissipation d from the restitution: with a linear spring the
  impact m ẍ = −k x (1 + d ẋ)₊ scales (x = v/ω ξ, t = τ/ω, ω² = k/m) to
  ξ'' = −ξ (1 + c ξ')₊ with ξ(0) = 0, ξ'(0) = 1 and c = d·v_impact, so the
  restitution e = −ξ'(end) depends on c alone (Hunt & Crossley, "Coefficient
  of restitution interpreted as damping in vibroimpact", ASME J. Appl. Mech.
  42(2), 1975). `restitution_for_dissipation_product` integrates that ODE;
  `dissipation_for_restitution` root-finds c for the scenario's e and divides
  by a reference impact speed of 7 m/s (the launch speeds are 6.0–6.6 m/s,
  and the ITF rebound test — dropped from 254 cm, rebound 135–147 cm,
  e ≈ 0.73–0.76 — hits the floor at 7.06 m/s). For e = 0.75 that is
  c = 0.496, d = 0.0708 s/m (the hand-written model had d = 0.07 s/m, e = 0.752
  at 7 m/s). At lower speeds the model ball is more elastic (e ≈ 0.86 at
  3.5 m/s), as real balls are. Drake combines pair properties as
  k = k₁k₂/(k₁ + k₂) and d = (k₂d₁ + k₁d₂)/(k₁ + k₂), so against a much stiffer
  partner the ball's values dominate.
"""

from __future__ import annotations

import functools
import math

from scipy.integrate import solve_ivp
from scipy.optimize import brentq

WALL_THICKNESS_M = 0.006
POINT_CONTACT_STIFFNESS_NPM = 1.2e4
FRICTION_COEFFICIENT = 0.8
REFERENCE_IMPACT_SPEED_MPS = 7.0
# A penalty contact cannot be perfectly plastic (e → 0 needs d → ∞; for large
# c the ball leaves at ξ' = −1/c, so e ≈ 1/c): lower restitutions are raised
# to this one, c ≈ 100.
MIN_RESTITUTION = 0.01
BALL_RGBA = (0.8, 0.93, 0.16, 1.0)

MODEL_NAME = "tennis_ball"
BODY_NAME = "ball"


def shell_inertia_kgm2(mass_kg: float, radius_m: float, wall_m: float = WALL_THICKNESS_M) -> float:
    """Moment of inertia of a uniform thick spherical shell about a diameter:
    I = 2/5 m (r⁵ − a⁵)/(r³ − a³), a = max(r − wall, 0) (solid when the wall
    reaches the centre)."""
    r = float(radius_m)
    a = max(r - float(wall_m), 0.0)
    return 0.4 * float(mass_kg) * (r**5 - a**5) / (r**3 - a**3)


@functools.cache
def restitution_for_dissipation_product(c: float) -> float:
    """Hunt–Crossley restitution of a linear-spring impact for c = d·v_impact
    (dimensionless): integrates ξ'' = −max(0, ξ (1 + c ξ')) from ξ = 0,
    ξ' = 1 until ξ returns to 0 and returns −ξ' there. The force is clamped
    at zero as in Drake (the surface does not pull): for c > 1 it vanishes
    once ξ' < −1/c and the ball then coasts out at that speed."""
    c = float(c)
    if c < 0:
        raise ValueError(f"d·v must be ≥ 0, got {c}")

    def rhs(_t, y):
        xi, xi_dot = y
        force = xi * (1.0 + c * xi_dot) if xi > 0.0 else 0.0
        return [xi_dot, -max(force, 0.0)]

    def separated(_t, y):
        return y[0]

    separated.terminal = True
    separated.direction = -1.0
    # The undamped contact lasts τ = π; damping and the coast at 1/c lengthen
    # it (to ~14 at c = 100): 50 + 2c is ample.
    sol = solve_ivp(rhs, (0.0, 50.0 + 2.0 * c), [0.0, 1.0], method="DOP853", events=separated, rtol=1e-10, atol=1e-12)
    if not sol.t_events[0].size:
        raise RuntimeError(f"impact ODE did not separate for c = {c}")
    return float(-sol.y_events[0][0][1])


@functools.cache
def dissipation_for_restitution(restitution: float, impact_speed_mps: float = REFERENCE_IMPACT_SPEED_MPS) -> float:
    """Hunt–Crossley dissipation d (s/m) that gives `restitution` at
    `impact_speed_mps` against a rigid partner (see the module docstring)."""
    e = min(max(float(restitution), MIN_RESTITUTION), 1.0)
    if e >= 1.0:
        return 0.0
    # e(c) falls monotonically from 1 (c = 0); for large c, e ≈ 1/c, so
    # e(2/e) < e brackets the root.
    c = brentq(lambda c: restitution_for_dissipation_product(c) - e, 0.0, 2.0 / e + 1.0, xtol=1e-12, rtol=1e-12)
    return c / float(impact_speed_mps)


def ball_sdf(radius_m: float, mass_kg: float, restitution: float, *, dissipation_s_per_m: float | None = None) -> str:
    """SDF text of the free ball body (`tennis_ball` / `ball`) for the scenario's
    `ball` section: sphere collision and visual of `radius_m`, the thick-shell
    inertia, Hunt–Crossley contact with d for `restitution` at 7 m/s (the
    continuous plant's model), or `dissipation_s_per_m` when given (the
    discrete plant's, calibrated to its time step: `robot.ball_contact`)."""
    r, m = float(radius_m), float(mass_kg)
    if not (r > 0 and m > 0 and math.isfinite(r) and math.isfinite(m)):
        raise ValueError(f"ball radius and mass must be positive, got r = {r}, m = {m}")
    inertia = shell_inertia_kgm2(m, r)
    d = dissipation_for_restitution(restitution) if dissipation_s_per_m is None else float(dissipation_s_per_m)
    rgba = " ".join(repr(x) for x in BALL_RGBA)
    return f"""<?xml version="1.0"?>
<!-- Generated by catchthrow.robot.models.ball.ball_sdf: r = {r!r} m, m = {m!r} kg,
     e = {float(restitution)!r} at {REFERENCE_IMPACT_SPEED_MPS} m/s (see that module for the sources). -->
<sdf version="1.7" xmlns:drake="http://drake.mit.edu">
  <model name="{MODEL_NAME}">
    <link name="{BODY_NAME}">
      <inertial>
        <mass>{m!r}</mass>
        <inertia>
          <ixx>{inertia!r}</ixx><ixy>0</ixy><ixz>0</ixz>
          <iyy>{inertia!r}</iyy><iyz>0</iyz>
          <izz>{inertia!r}</izz>
        </inertia>
      </inertial>
      <visual name="ball_visual">
        <geometry><sphere><radius>{r!r}</radius></sphere></geometry>
        <material><diffuse>{rgba}</diffuse></material>
      </visual>
      <collision name="ball_collision">
        <geometry><sphere><radius>{r!r}</radius></sphere></geometry>
        <drake:proximity_properties>
          <drake:point_contact_stiffness>{POINT_CONTACT_STIFFNESS_NPM!r}</drake:point_contact_stiffness>
          <drake:hunt_crossley_dissipation>{d!r}</drake:hunt_crossley_dissipation>
          <drake:mu_dynamic>{FRICTION_COEFFICIENT!r}</drake:mu_dynamic>
          <drake:mu_static>{FRICTION_COEFFICIENT!r}</drake:mu_static>
        </drake:proximity_properties>
      </collision>
    </link>
  </model>
</sdf>
"""
