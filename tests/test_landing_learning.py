"""Issue 36's learning from landings: the landing sensor, the correction it
feeds, and a learning run whose correction sees only what the sensor reports."""

from __future__ import annotations

import dataclasses as dc
import json
import subprocess
import sys

import numpy as np
import pytest

from catchthrow.config import load_scenario
from catchthrow.config.targets import throw_frame
from catchthrow.perception.landing_sensor import LandingMeasurement, LandingSensor
from catchthrow.planning.landing_correction import LandingCorrection, Observation
from catchthrow.runner.learning import LearningSettings, run_learning
from catchthrow.runner.rundir import RunDir

BASE = (0.0, 0.0, 0.0)
TARGET = np.array([1.2, 0.3, 0.0])
CHEAP = "{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}"


def _throw(aim, bias_along_across, rng, noise_m=0.006):
    """A synthetic landing model: the ball lands at aim + bias (in the throw's frame) + noise."""
    frame = throw_frame(BASE, aim)
    return np.asarray(aim)[:2] + frame.T @ np.asarray(bias_along_across) + rng.normal(scale=noise_m, size=2)


def _learn(bias, balls=50, seed=0, **kw):
    rng = np.random.default_rng(seed)
    c = LandingCorrection(base_m=BASE, **kw)
    errors = []
    for k in range(balls):
        aim = c.aim_for(TARGET, float(k))
        landed = _throw(aim, bias, rng)
        errors.append(float(np.hypot(*(landed - TARGET[:2]))))
        c.observe(Observation(k + 0.5, tuple(aim), tuple(landed)))
    return c, np.array(errors)


def test_a_steady_residual_is_learned_and_aimed_away():
    c, errors = _learn((-0.021, 0.004))  # drag's 21 mm short, a little to the side
    _, without = _learn((-0.021, 0.004), gate_m=1e-9)  # every report gated: never learns (the same draws)
    assert c.estimate_m == pytest.approx([-0.021, 0.004], abs=0.003)
    assert np.median(without) > 0.018
    assert np.median(errors[20:]) <= 0.5 * np.median(without[20:])


def test_with_the_model_right_the_correction_does_not_drift():
    """No bias: the errors with the correction stay those of the throw's own scatter (the same draws)."""
    _, with_c = _learn((0.0, 0.0), balls=200, seed=3)
    _, without = _learn((0.0, 0.0), balls=200, seed=3, gate_m=1e-9)
    assert np.median(with_c) <= 1.1 * np.median(without)
    assert np.median(with_c[-50:]) <= 1.1 * np.median(without[-50:])


def test_a_report_is_used_only_once_it_has_arrived_and_a_wild_one_is_not_learned():
    c = LandingCorrection(base_m=BASE)
    aim = tuple(TARGET)
    c.observe(Observation(2.0, aim, (TARGET[0] - 0.02, TARGET[1])))
    assert np.array_equal(c.aim_for(TARGET, 1.9), TARGET) and c.learned == 0  # not arrived yet
    assert c.aim_for(TARGET, 2.0)[0] != TARGET[0] and c.learned == 1
    c.observe(Observation(3.0, aim, (TARGET[0] + 0.5, TARGET[1])))  # a ball knocked 0.5 m off: not the model's
    before = c.estimate_m.copy()
    c.aim_for(TARGET, 3.0)
    assert c.gated == 1 and np.array_equal(c.estimate_m, before)


def test_the_throw_frame_runs_along_the_line_to_the_aim():
    frame = throw_frame((0.0, 0.0, 0.0), (0.0, 2.0, 0.0))
    assert frame[0] == pytest.approx([0.0, 1.0]) and frame[1] == pytest.approx([-1.0, 0.0])


def test_the_sensor_adds_its_stated_noise_from_the_trial_seed_and_its_latency():
    sensor = LandingSensor(noise_std_m=0.004, latency_s=0.1)
    reads = [sensor.measure([1.0, 0.5, 0.035], 1.5, scenario_seed=7, trial_seed=s) for s in range(400)]
    assert all(r.t_reported_s == pytest.approx(1.6) for r in reads)
    points = np.array([r.point_xy_m for r in reads])
    assert points.mean(axis=0) == pytest.approx([1.0, 0.5], abs=0.001)
    assert points.std(axis=0) == pytest.approx([0.004, 0.004], rel=0.15)
    assert sensor.measure([1.0, 0.5, 0], 1.5, scenario_seed=7, trial_seed=3) == reads[3]
    with pytest.raises(ValueError, match="noise_std_m"):
        LandingSensor(noise_std_m=-1.0)


def test_the_correction_reads_only_the_landing_sensor(tmp_path, monkeypatch):
    """Real trials whose balls land where the physics puts them, a sensor
    that reports every landing 40 mm to the left of where it fell: the next
    throws aim 40 mm to the right. The correction followed the report, not
    the simulated landing; and with the report the truth, it would not have moved."""
    scenario = load_scenario(scenario_text=CHEAP)
    left = np.array([-0.0, 0.040])  # world +y
    true_measure = LandingSensor.measure

    def biased(self, landing_point_m, t_landing_s, **kw):
        m = true_measure(self, landing_point_m, t_landing_s, **kw)
        return LandingMeasurement(tuple(np.asarray(m.point_xy_m) + left), m.t_reported_s)

    monkeypatch.setattr(LandingSensor, "measure", biased)
    settings = LearningSettings(balls=3, base_seed=301, interval_s=5.0, sensor=LandingSensor(noise_std_m=0.0),
                                gain_floor=1.0)  # gain 1: the last report alone sets the aim
    run = run_learning(scenario, settings, tmp_path / "run")
    records = sorted(run.trial_records(), key=lambda r: r.seed)
    assert [r.extras["learning"]["ball"] for r in records] == [0, 1, 2]
    target = scenario.target_position_m()
    first, second = records[0].extras["learning"], records[1].extras["learning"]
    assert first["aim_m"] == pytest.approx(list(target))
    assert records[0].landing is not None and first["landing_report"] is not None
    # The true landing's own residual (physics: kinematic eq. (11), ~0) plus the sensor's 40 mm, aimed away.
    truth = np.asarray(records[0].landing.point_m[:2]) - target[:2]
    assert np.asarray(second["aim_m"][:2]) - target[:2] == pytest.approx(-(truth + left), abs=1e-6)
    assert second["learned_from"] == 1
    assert json.loads((tmp_path / "run" / "learning.json").read_text())["balls"] == 3


def test_learn_refuses_a_bad_flag_in_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "learn"
    done = subprocess.run([sys.executable, "-m", "catchthrow", "learn", "--balls", "0", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["catchthrow learn: --balls: 0 is out of range (allowed: 1 to 10000)"]
    assert not out.exists()
    # A run already there: refused before any trial, the records left as they were.
    (out / "corrected").mkdir(parents=True)
    (out / "corrected" / "trials.jsonl").write_text('{"seed": 300}\n')
    again = subprocess.run([sys.executable, "-m", "catchthrow", "learn", "--balls", "2", "--out", str(out)],
                           capture_output=True, text=True, timeout=120)
    assert again.returncode == 2
    assert again.stderr.strip().splitlines() == [
        f"catchthrow learn: --out: {out / 'corrected'} holds a learning run already "
        "(a run starts from its first ball: another --out)"
    ]
    assert (out / "corrected" / "trials.jsonl").read_text() == '{"seed": 300}\n'
    assert sorted(p.name for p in out.iterdir()) == ["corrected"]


@pytest.mark.slow
def test_learn_writes_both_runs_their_curve_and_table(tmp_path):
    out = tmp_path / "learn"
    done = subprocess.run(
        [sys.executable, "-m", "catchthrow", "learn", "--scenario_text", CHEAP, "--balls", "2", "--workers", "1",
         "--out", str(out)], capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    for name in ("corrected", "uncorrected"):
        records = RunDir(out / name).trial_records()
        assert sorted(r.seed for r in records) == [300, 301]
        assert {r.extras["learning"]["correct"] for r in records} == {name == "corrected"}
    assert (out / "learning.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (out / "learning.md").read_text()
    assert "| with correction | 2 |" in text and "| without | 2 |" in text


def test_learning_settings_are_checked():
    with pytest.raises(ValueError, match="balls"):
        LearningSettings(balls=0)
    assert dc.asdict(LearningSettings())["sensor"]["latency_s"] == 0.1


def test_sorting_throws_to_two_bins_apart_across_the_target_line_in_turn():
    from catchthrow.runner.learning import ball_target_m

    scenario = load_scenario()
    settings = LearningSettings(sort_apart_m=0.5)
    target, base = scenario.target_position_m(), scenario.base_position_m()
    a, b, c = (ball_target_m(scenario, settings, k) for k in range(3))
    assert np.linalg.norm(a - b) == pytest.approx(0.5) and np.array_equal(a, c)
    assert (a + b) / 2 == pytest.approx(target)
    assert np.dot((a - b)[:2], (target - base)[:2]) == pytest.approx(0.0, abs=1e-12)  # across the line
    assert np.array_equal(ball_target_m(scenario, LearningSettings(), 1), target)
