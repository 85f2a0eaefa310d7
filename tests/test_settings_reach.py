"""Every setting a user writes reaches the simulation (issue 11).

* the `ball` section builds the station's ball (radius of its collision and
  visual spheres, mass, inertia, contact dissipation from the restitution);
* `gripper.grip_force_n` is where the finger controller saturates, in the
  wired diagram too;
* the station's and the controller's plants use the package's one gravity;
* the throw-design cache key covers every scenario value the design reads:
  the slow tests run the design on a scenario that records each value read
  (the default scenario's design computed afresh, conftest's
  `fresh_default_design`, shared with test_shipped_designs) and check that
  perturbing any of them changes the key, and that a design made for a
  bigger ball lands on the target raised by its radius.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from pydrake.geometry import Sphere
from pydrake.systems.framework import DiagramBuilder

from catchthrow.config import Scenario, load_scenario
from catchthrow.flight.gravity import GRAVITY_MPS2
from catchthrow.planning import design as design_module
from catchthrow.planning.design import NOT_DESIGN_INPUTS, compute_design, design_key, scenario_values
from catchthrow.planning.throw_design import ThrowDesign
from catchthrow.robot import kinematics
from catchthrow.robot.control_plant import make_control_plant
from catchthrow.robot.models import ball as ball_model
from catchthrow.sim.diagram import build_diagram
from catchthrow.systems import station as station_mod
from catchthrow.systems.gripper_controller import GripperController
from catchthrow.systems.station import add_station

BIG_BALL_TEXT = "ball: {radius_m: 0.04, mass_kg: 0.07}"


def _kinematic(**kwargs) -> Scenario:
    """The scenario in the state-written fidelity, whose continuous plant and ball these tests read
    (the dynamic plant calibrates the ball's dissipation to its step, and checks the ball against the
    pre-closed fingers)."""
    import yaml

    text = yaml.safe_load(kwargs.pop("scenario_text", None) or "{}") or {}
    text.setdefault("simulation", {}).setdefault("fidelity", "kinematic")
    return load_scenario(scenario_text=yaml.safe_dump(text), **kwargs)


@pytest.fixture(scope="module")
def default_scenario() -> Scenario:
    return _kinematic(scenario_name="default")


@pytest.fixture(scope="module")
def big_ball_scenario() -> Scenario:
    return _kinematic(scenario_text=BIG_BALL_TEXT)


def _station(scenario: Scenario):
    builder = DiagramBuilder()
    return add_station(builder, scenario)


# --------------------------------------------------------------------------
# The ball.


def test_ball_section_builds_the_station_ball(big_ball_scenario):
    station = _station(big_ball_scenario)
    plant, inspector = station.plant, station.scene_graph.model_inspector()
    body = station.ball_body
    assert body.default_mass() == pytest.approx(0.07)
    np.testing.assert_allclose(
        body.default_rotational_inertia().get_moments(), [ball_model.shell_inertia_kgm2(0.07, 0.04)] * 3, rtol=1e-12
    )
    (collision,) = plant.GetCollisionGeometriesForBody(body)
    (visual,) = plant.GetVisualGeometriesForBody(body)
    for geometry in (collision, visual):
        shape = inspector.GetShape(geometry)
        assert isinstance(shape, Sphere)
        assert shape.radius() == pytest.approx(0.04)
    props = inspector.GetProximityProperties(collision)
    assert props.GetProperty("material", "hunt_crossley_dissipation") == pytest.approx(
        ball_model.dissipation_for_restitution(0.75)
    )


def test_ball_restitution_sets_the_contact_dissipation():
    dissipation = {}
    for e in (0.5, 0.75):
        station = _station(_kinematic(scenario_text=f"ball: {{restitution: {e}}}"))
        (collision,) = station.plant.GetCollisionGeometriesForBody(station.ball_body)
        props = station.scene_graph.model_inspector().GetProximityProperties(collision)
        dissipation[e] = props.GetProperty("material", "hunt_crossley_dissipation")
        product = dissipation[e] * ball_model.REFERENCE_IMPACT_SPEED_MPS
        assert ball_model.restitution_for_dissipation_product(product) == pytest.approx(e, abs=1e-6)
    assert dissipation[0.5] > dissipation[0.75]  # a deader ball dissipates more


# --------------------------------------------------------------------------
# The gripper.


def _finger_forces(controller, context, width_m, finger_q_m):
    controller.GetInputPort("desired_width").FixValue(context, [width_m])
    controller.GetInputPort("wsg_state").FixValue(context, [finger_q_m, finger_q_m, 0.0, 0.0])
    return controller.GetOutputPort("wsg_force").Eval(context)


def test_gripper_controller_saturates_its_squeeze_at_grip_force_and_opens_at_the_wsgs_force():
    controller = GripperController(force_limit_n=35.0)
    context = controller.CreateDefaultContext()
    # Width errors of about ±10 cm ask for about ±100 N per finger at kp = 2000 N/m: the squeeze
    # stops at the grip force, the opening at the WSG 50's 80 N (the grip-force setting holds, it does not slow the release).
    np.testing.assert_allclose(_finger_forces(controller, context, 0.11, 0.0), [80.0, 80.0])
    np.testing.assert_allclose(_finger_forces(controller, context, 0.0, 0.05), [-35.0, -35.0])


def test_diagram_wires_grip_force_into_the_gripper_controller():
    scenario = _kinematic(scenario_text="{gripper: {grip_force_n: 35.0}, perception: {mode: ground_truth}}")
    # No release state: the diagram builds, and the gripper does not depend on the design.
    design = ThrowDesign(q_ready_rad=np.zeros(kinematics.NUM_JOINTS), fixed_release=None, catch_states=[])
    built = build_diagram(scenario, design, 300)
    controller = built.diagram.GetSubsystemByName("gripper_controller")
    context = controller.CreateDefaultContext()
    np.testing.assert_allclose(_finger_forces(controller, context, 0.11, 0.0), [80.0, 80.0])
    np.testing.assert_allclose(_finger_forces(controller, context, 0.0, 0.05), [-35.0, -35.0])


# --------------------------------------------------------------------------
# Gravity.


def test_plants_use_the_package_gravity(default_scenario, monkeypatch):
    station = _station(default_scenario)
    np.testing.assert_array_equal(station.plant.gravity_field().gravity_vector(), GRAVITY_MPS2)
    control = make_control_plant(default_scenario)
    np.testing.assert_array_equal(control.gravity_field().gravity_vector(), GRAVITY_MPS2)
    # Drake's default is 9.81 too: a different package gravity must reach both plants.
    moon = np.array([0.0, 0.0, -1.62])
    monkeypatch.setattr(station_mod, "GRAVITY_MPS2", moon)
    monkeypatch.setattr("catchthrow.robot.control_plant.GRAVITY_MPS2", moon)
    np.testing.assert_array_equal(_station(default_scenario).plant.gravity_field().gravity_vector(), moon)
    np.testing.assert_array_equal(make_control_plant(default_scenario).gravity_field().gravity_vector(), moon)


# --------------------------------------------------------------------------
# The design cache key.


def _changed(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        return value + 0.01
    if isinstance(value, str):
        return value + "_changed"
    if isinstance(value, list):
        return [_changed(x) for x in value] if value else [0.0]
    raise TypeError(f"no perturbation for {value!r}")


def _perturbed(scenario: Scenario, path: str) -> Scenario:
    out = copy.deepcopy(scenario)
    *section, name = path.split(".")
    owner = getattr(out, section[0]) if section else out
    setattr(owner, name, _changed(getattr(owner, name)))
    return out


def _excluded(path: str) -> bool:
    return path in NOT_DESIGN_INPUTS or path.split(".")[0] in NOT_DESIGN_INPUTS


def test_key_changes_with_the_ball_and_the_order(default_scenario):
    key = design_key(default_scenario)
    assert design_key(_kinematic(scenario_text="ball: {radius_m: 0.045}")) != key
    assert design_key(_kinematic(scenario_text="throw: {order: quintic}")) != key
    # The design does not depend on these: they share the cached design.
    assert design_key(_kinematic(scenario_text="perception: {mode: ground_truth}")) == key
    assert design_key(_kinematic(scenario_text="throw: {planner: sequential}")) == key


def test_every_keyed_value_changes_the_key_and_no_other_does(default_scenario):
    key = design_key(default_scenario)
    for path in scenario_values(default_scenario):
        changed = design_key(_perturbed(default_scenario, path)) != key
        assert changed != _excluded(path), path


@pytest.mark.slow
def test_every_value_the_design_reads_changes_its_key(scenario, fresh_default_design):
    """`scenario` is the default one the shared design was computed (and its reads recorded) on."""
    _, reads = fresh_default_design
    assert {"ball.radius_m", "throw.order", "random_seed", "launcher.speed_mps_range"} <= reads  # the recorder works
    not_keyed = sorted(path for path in reads if _excluded(path))
    assert not not_keyed, f"planning.design.NOT_DESIGN_INPUTS lists values the design reads: {not_keyed}"
    key = design_key(scenario)
    for path in sorted(reads):
        assert design_key(_perturbed(scenario, path)) != key, path


@pytest.mark.slow
def test_design_for_a_bigger_ball_lands_on_the_raised_target(default_scenario, big_ball_scenario, monkeypatch):
    # The design for the 40 mm ball on 3 design launches besides the nominal one (all 24 take about a
    # minute): the release it designs lands on the raised target whatever the catch states it serves.
    monkeypatch.setattr(design_module, "DESIGN_SAMPLES", 3)
    design = compute_design(big_ball_scenario)
    assert design_key(big_ball_scenario) != design_key(default_scenario)
    assert design.fixed_release is not None
    release = design.fixed_release.release
    base = big_ball_scenario.base_position_m()
    # Eq. (10): the ball centre and velocity at release, from the joint state.
    q_r, qd_r = np.asarray(release.q_r_rad), np.asarray(release.qd_r_radps)
    p_r = kinematics.point_position(q_r) + base
    v0 = kinematics.point_velocity(q_r, qd_r)
    np.testing.assert_allclose(p_r, release.p_r_m, atol=1e-12)
    # Eq. (11): fly to the plane of the ball centre on landing, the target raised by r = 0.04 m.
    aim = big_ball_scenario.target_position_m() + np.array([0.0, 0.0, 0.04])
    g = -GRAVITY_MPS2[2]
    dz = p_r[2] - aim[2]
    t_flight = (v0[2] + np.sqrt(v0[2] ** 2 + 2 * g * dz)) / g
    landing = p_r[:2] + v0[:2] * t_flight
    assert np.hypot(*(landing - aim[:2])) < 1e-6
