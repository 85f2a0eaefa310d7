"""Issue 14: every bad input is refused in one line, exit 2, with nothing
written — scenario files, inline text, flags and run directories, through the
CLI's own entry point. And the loader, fed random YAML, accepts or refuses in
one line, never a traceback."""

import json
import shutil
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from catchthrow import cli
from catchthrow.config import ScenarioError, load_scenario

# name: file text written as scen.yaml (None: no file)
FILES = {
    "unknown": "a:\n  throw: {planner: uct}\n  bogus: 1\n",
    "two": "a: {}\nb: {}\n",
    "dup": "a:\n  throw: {planner: uct}\n  throw: {order: quintic}\n",
    "list": "a: [1, 2]\n",
    "string": "a: hello\n",
    "bad_yaml": "a: {b: [\n",
    "big_ball": "a:\n  ball: {radius_m: 0.07}\n",
    "open_narrow": "a:\n  gripper: {open_width_m: 0.05}\n",
    "closed_wide": "a:\n  gripper: {closed_width_m: 0.08}\n",
    "seed_negative": "a:\n  catch: {selector_seed: -1}\n",
    "huge_float": "a:\n  ball: {radius_m: 1.0e400}\n",
    "mass_string": "a:\n  ball: {mass_kg: heavy}\n",
    "nested_bad": "a:\n  throw: 3\n",
}

# (id, argv with {d} for the case's directory, what the one stderr line must name)
CASES = [
    # --- scenario files -------------------------------------------------------
    ("file_unknown_key", ["feasibility", "--scenario_file", "{d}/unknown.yaml"], "bogus: unknown key"),
    ("file_without_name_two_scenarios", ["feasibility", "--scenario_file", "{d}/two.yaml"], "--scenario_name"),
    ("file_duplicate_key", ["feasibility", "--scenario_file", "{d}/dup.yaml", "--scenario_name", "a"], "appears twice"),
    ("file_scenario_is_list", ["feasibility", "--scenario_file", "{d}/list.yaml", "--scenario_name", "a"], "expected a mapping"),
    ("file_scenario_is_string", ["feasibility", "--scenario_file", "{d}/string.yaml"], "expected a mapping"),
    ("file_bad_yaml", ["feasibility", "--scenario_file", "{d}/bad_yaml.yaml"], "not valid YAML"),
    ("file_not_utf8", ["feasibility", "--scenario_file", "{d}/binary.yaml"], "not UTF-8"),
    ("file_is_directory", ["feasibility", "--scenario_file", "{d}"], "is a directory"),
    ("file_missing", ["feasibility", "--scenario_file", "{d}/nope.yaml"], "does not exist"),
    ("file_unknown_name", ["feasibility", "--scenario_file", "{d}/two.yaml", "--scenario_name", "c"], "--scenario_name"),
    ("file_names_itself", ["feasibility", "--scenario_file", "{d}/big_ball.yaml"], "big_ball.yaml: scenario 'a'"),
    ("ball_too_big_for_gripper", ["feasibility", "--scenario_file", "{d}/big_ball.yaml"], "ball.radius_m"),
    ("open_narrower_than_closed", ["feasibility", "--scenario_file", "{d}/open_narrow.yaml"], "gripper.open_width_m"),
    ("closed_wider_than_ball", ["feasibility", "--scenario_file", "{d}/closed_wide.yaml"], "gripper.closed_width_m"),
    ("selector_seed_negative", ["trial", "--scenario_file", "{d}/seed_negative.yaml", "--out", "{d}/t"], "catch.selector_seed"),
    ("float_overflow", ["feasibility", "--scenario_file", "{d}/huge_float.yaml"], "ball.radius_m: inf"),
    ("float_not_a_number", ["feasibility", "--scenario_file", "{d}/mass_string.yaml"], "ball.mass_kg"),
    ("section_not_a_mapping", ["feasibility", "--scenario_file", "{d}/nested_bad.yaml"], "throw"),
    # --- inline text ----------------------------------------------------------
    ("text_unknown_section", ["feasibility", "--scenario_text", "bogus: {a: 1}"], "--scenario_text: bogus"),
    ("text_bad_yaml", ["feasibility", "--scenario_text", "ball: {radius_m: [1"], "--scenario_text"),
    ("text_is_a_list", ["feasibility", "--scenario_text", "[1, 2]"], "--scenario_text"),
    ("planner_unknown", ["feasibility", "--scenario_text", "throw: {planner: fast}"], "throw.planner"),
    ("sequential_with_ruckig", ["feasibility", "--scenario_text", "throw: {planner: sequential, order: ruckig}"], "throw.order"),
    ("preclose_below_ball", ["feasibility", "--scenario_text",
                             "simulation: {fidelity: dynamic}\ngripper: {preclose_width_m: 0.06}"], "gripper.preclose_width_m"),
    ("final_before_release", ["feasibility", "--scenario_text", "throw: {final_offset_s: 0.4}"], "throw.final_offset_s"),
    ("target_out_of_reach", ["feasibility", "--scenario_text", "target: {distance_m: 9.0}"], "target.distance_m"),
    ("camera_looks_at_itself", ["feasibility", "--scenario_text",
                                "perception: {camera_position_m: [1, 1, 1], camera_look_at_m: [1, 1, 1]}"],
     "perception.camera_look_at_m"),
    ("random_seed_too_big", ["feasibility", "--scenario_text", "random_seed: 4294967296"], "random_seed"),
    ("plant_step_above_control_step", ["feasibility", "--scenario_text",
                                       "simulation: {fidelity: dynamic, plant_time_step_s: 0.002}"],
     "simulation.plant_time_step_s"),
    ("exponent_float_accepted_then_ranged", ["feasibility", "--scenario_text", "ball: {mass_kg: 1e3}"], "ball.mass_kg: 1000.0"),
    # --- flags ----------------------------------------------------------------
    ("starts_zero", ["feasibility", "--starts", "0"], "--starts"),
    ("json_into_missing_dir", ["feasibility", "--starts", "2", "--json", "{d}/no/dir/out.json"], "--json"),
    ("json_onto_directory", ["feasibility", "--starts", "2", "--json", "{d}"], "--json"),
    ("seed_negative_flag", ["trial", "--seed", "-1", "--out", "{d}/t"], "--seed"),
    ("seed_not_int", ["trial", "--seed", "abc", "--out", "{d}/t"], "--seed"),
    ("trial_out_onto_file", ["trial", "--out", "{d}/unknown.yaml"], "--out"),
    ("trial_out_unwritable", ["trial", "--out", "/proc/catchthrow/t"], "--out"),
    ("graphviz_into_missing_dir", ["trial", "--out", "{d}/t", "--graphviz", "{d}/no/dir/g.dot"], "--graphviz"),
    ("planner_choice", ["trial", "--planner", "fast", "--out", "{d}/t"], "--planner"),
    ("trials_zero", ["experiment", "--trials", "0", "--out", "{d}/run"], "--trials"),
    ("trials_not_int", ["experiment", "--trials", "abc", "--out", "{d}/run"], "--trials"),
    ("workers_zero", ["experiment", "--workers", "0", "--trials", "2", "--out", "{d}/run"], "--workers"),
    ("seeds_past_int32", ["experiment", "--seed", "2147483647", "--trials", "2", "--out", "{d}/run"], "--seed"),
    ("experiment_out_onto_file", ["experiment", "--trials", "2", "--out", "{d}/unknown.yaml"], "--out"),
    ("experiment_out_unwritable", ["experiment", "--trials", "2", "--out", "/proc/catchthrow/run"], "--out"),
    ("rest_s_names_the_flag", ["experiment", "--planner", "sequential", "--rest_s", "-1", "--out", "{d}/run"], "--rest_s"),
    ("out_missing", ["experiment", "--trials", "2"], "--out"),
    ("unknown_command", ["fly"], "invalid choice"),
    # --- run directories given to report ---------------------------------------
    ("report_no_run", ["report", "{d}"], "has no trials.jsonl"),
    ("report_empty", ["report", "{d}/run_empty"], "holds no records"),
    ("report_garbage", ["report", "{d}/run_garbage"], "trials.jsonl:1: not a JSON record"),
    ("report_garbage_mid_file", ["report", "{d}/run_garbage_mid"], "trials.jsonl:2: not a JSON record"),
    ("report_record_missing_fields", ["report", "{d}/run_seed_only"], "trials.jsonl:1: scenario: missing"),
    ("report_success_yes", ["report", "{d}/run_success_yes"], "success: 'yes'"),
    ("report_other_perception", ["report", "{d}/run_other_perception"], "perception: 'camera', but scenario.yaml says"),
    ("report_torn_last_line", ["report", "{d}/run_torn"], "torn last line"),
    ("report_vs_itself", ["report", "{d}/run_good", "--vs", "{d}/run_good/"], "--vs"),
    ("report_vs_not_a_run", ["report", "{d}/run_good", "--vs", "{d}/nope"], "--vs"),
]


@pytest.fixture(scope="module")
def good_run(tmp_path_factory):
    """Two real trials (ground truth, state-written: about 1 s each) as run_experiment lays them out."""
    from catchthrow.runner.experiment import run_experiment

    out = tmp_path_factory.mktemp("good") / "run"
    scenario = load_scenario(scenario_text="{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}")
    run_experiment(scenario, trials=2, base_seed=300, workers=0, out_dir=out, progress=False)
    return out


def _run_variant(d: Path, good: Path, name: str, lines: list[bytes]) -> None:
    run = d / name
    run.mkdir()
    shutil.copy(good / "scenario.yaml", run / "scenario.yaml")
    (run / "trials.jsonl").write_bytes(b"".join(lines))


def _case_dir(root: Path, good: Path) -> Path:
    d = root / "case"
    d.mkdir()
    for name, text in FILES.items():
        (d / f"{name}.yaml").write_text(text)
    (d / "binary.yaml").write_bytes(b"\xff\xfe not text")
    lines = (good / "trials.jsonl").read_bytes().splitlines(keepends=True)
    rec = json.loads(lines[0])
    _run_variant(d, good, "run_empty", [])
    _run_variant(d, good, "run_garbage", [b"garbage\n"])
    _run_variant(d, good, "run_garbage_mid", [lines[0], b"xx\n", lines[1]])
    _run_variant(d, good, "run_seed_only", [b'{"seed": 1}\n'])
    _run_variant(d, good, "run_success_yes", [json.dumps({**rec, "success": "yes"}).encode() + b"\n"])
    _run_variant(d, good, "run_other_perception", [json.dumps({**rec, "perception": "camera"}).encode() + b"\n"])
    _run_variant(d, good, "run_torn", [lines[0], lines[1][:40]])
    shutil.copytree(good, d / "run_good")
    return d


def _snapshot(root: Path) -> dict:
    """Every path, and each file's size and mtime (a directory's own mtime
    moves when the output-path probe creates and removes its temporary entry)."""
    return {
        str(p.relative_to(root)): None if p.is_dir() else (p.stat().st_size, p.stat().st_mtime_ns)
        for p in root.rglob("*")
    }


@pytest.mark.parametrize("case_id, argv, names", CASES, ids=[c[0] for c in CASES])
def test_a_bad_input_is_refused_in_one_line_and_writes_nothing(case_id, argv, names, good_run, tmp_path, capsys):
    d = _case_dir(tmp_path, good_run)
    before = _snapshot(tmp_path)
    rc = cli.main([a.replace("{d}", str(d)) for a in argv])
    out, err = capsys.readouterr()
    assert rc == cli.EXIT_BAD_INPUT, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("catchthrow"), err
    assert names in lines[0], err
    assert "Traceback" not in err
    assert _snapshot(tmp_path) == before  # nothing created or changed


def test_there_are_at_least_40_cases():
    assert len(CASES) >= 40


def test_a_file_with_one_scenario_needs_no_name(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("mine:\n  ball: {mass_kg: 0.06}\n")
    s = load_scenario(scenario_file=path)
    assert s.name == "mine" and s.ball.mass_kg == 0.06


def test_yaml_exponents_are_numbers():
    assert load_scenario(scenario_text="ball: {mass_kg: 6e-2}").ball.mass_kg == 0.06


# --- random YAML into the loader ----------------------------------------------

_scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
_keys = st.sampled_from(
    ["ball", "gripper", "throw", "launcher", "target", "radius_m", "mass_kg", "planner", "order", "open_width_m",
     "speed_mps", "seed", "random_seed", "name", "simulation", "fidelity", "x", "perception", "mode"]
)
_trees = st.recursive(
    _scalars, lambda children: st.one_of(st.lists(children, max_size=3), st.dictionaries(_keys, children, max_size=4)),
    max_leaves=12,
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tree=_trees)
def test_random_yaml_is_accepted_or_refused_in_one_line(tree):
    text = yaml.safe_dump(tree)
    try:
        load_scenario(scenario_text=text, validate_reach=False)
    except ScenarioError as e:
        assert len(str(e).splitlines()) == 1 and str(e).strip(), repr(str(e))
