"""Scenario loading, layering and validation (one clear line, exit code 2)."""

import subprocess
import sys

import numpy as np
import pytest

from catchthrow.config import ScenarioError, dump_scenario, load_scenario, scenario_from_yaml, shipped_scenario_names


def test_shipped_scenarios_load_and_round_trip():
    assert set(shipped_scenario_names()) >= {"default", "paper_floor", "pedestal_2p5"}
    for name in shipped_scenario_names():
        s = load_scenario(scenario_name=name)
        assert s.name == name
        assert scenario_from_yaml(dump_scenario(s)) == s


def test_geometry_of_the_shipped_scenarios():
    d = load_scenario(scenario_name="default")
    assert np.linalg.norm(d.target_position_m()[:2] - d.muzzle_position_m()[:2]) == pytest.approx(2.5)
    assert np.linalg.norm(d.target_position_m()[:2]) == pytest.approx(1.3)
    p = load_scenario(scenario_name="paper_floor")
    assert np.linalg.norm(p.target_position_m()[:2]) == pytest.approx(2.5)
    ped = load_scenario(scenario_name="pedestal_2p5")
    assert ped.robot.base_height_m > 0 and np.linalg.norm(ped.target_position_m()[:2]) == pytest.approx(2.5)


def test_layering_file_then_name_then_text(tmp_path):
    f = tmp_path / "mine.yaml"
    f.write_text("fast:\n  catch: {epsilon_c_m: 0.04}\n  simulation: {max_time_s: 3.0}\n")
    s = load_scenario(scenario_file=f, scenario_name="fast", scenario_text="simulation: {max_time_s: 2.5}")
    assert s.catch.epsilon_c_m == 0.04 and s.simulation.max_time_s == 2.5 and s.name == "fast"


@pytest.mark.parametrize(
    "text, key",
    [
        ("bogus: 1", "bogus: unknown key"),
        ("catch: {epsilon: 0.1}", "catch.epsilon: unknown key"),
        ("catch: {epsilon_c_m: 0}", "catch.epsilon_c_m"),
        ("catch: {epsilon_c_m: -0.01}", "catch.epsilon_c_m"),
        ("throw: {release_offset_s: -0.45}", "throw.release_offset_s"),
        ("simulation: {max_time_s: -1}", "simulation.max_time_s"),
        ("catch: {epsilon_c_m: abc}", "catch.epsilon_c_m"),
        ("target: {reference: base, distance_m: 8.0}", "target.distance_m"),
        ("throw: {planner: magic}", "throw.planner"),
        ("catch: {ramp_fraction: 0.6}", "catch.ramp_fraction"),
        ("catch: {approach_tilts_deg: [0, 60]}", "catch.approach_tilts_deg"),
        ("catch: {approach_tilts_deg: []}", "catch.approach_tilts_deg"),
        ("catch: {approach_tilts_deg: 10}", "catch.approach_tilts_deg"),
    ],
)
def test_bad_values_name_the_key(text, key):
    with pytest.raises(ScenarioError) as e:
        load_scenario(scenario_text=text)
    message = str(e.value)
    assert message.removeprefix("--scenario_text: ").startswith(key)
    assert "\n" not in message


@pytest.mark.parametrize(
    "text",
    ["bogus: 1", "throw: {release_offset_s: -1}", "catch: {epsilon_c_m: 0}", "target: {reference: base, distance_m: 9}"],
)
def test_cli_bad_scenario_is_one_line_exit_2_no_traceback(text):
    r = subprocess.run(
        [sys.executable, "-m", "catchthrow.cli", "feasibility", "--scenario_text", text],
        capture_output=True, text=True, timeout=120,
    )
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert r.stdout == ""
