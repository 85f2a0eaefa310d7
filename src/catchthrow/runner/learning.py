"""A sequence of throws that learns from where its balls land (issue 36, §7's learned residual).

Ball k (seed base_seed + k) is launched at k · interval_s on the stream's
clock. Its throw is aimed where the landing correction says, from the
landing reports that have arrived by that launch (ball k's own lands about
1.6 s after its launch, so at 1.2 s apart ball k learns from ball k − 2 and
before); it is judged against the scenario's own target. The landing sensor
(perception/landing_sensor.py) reports each thrown ball's simulated landing
with its stated noise and latency, and nothing else reaches the correction.

Each ball is an ordinary trial (sim/trial.py) from the ready posture; what
carries from one to the next is only the correction. The same seeds run
without it (`correct: false`) are the curve to compare with. One run
directory each: scenario.yaml, learning.yaml (these settings, resolved),
trials.jsonl (one record per ball, with a `learning` entry: the aim, the
estimate it came from, the report), traces.
"""

from __future__ import annotations

import dataclasses as dc
import json

import numpy as np

from catchthrow.config import Scenario
from catchthrow.config.targets import aimed_at, bin_target_m
from catchthrow.files import atomic_write
from catchthrow.perception.landing_sensor import LandingSensor
from catchthrow.planning.landing_correction import LandingCorrection, Observation
from catchthrow.runner.jsonl import record_line
from catchthrow.runner.rundir import RunDir, RunDirError

LEARNING_FILE = "learning.json"
# The allowed ranges (the settings' own check and `catchthrow learn`'s flags): (low, high, unit).
SETTING_RANGES = {"balls": (1, 10_000, ""), "interval_s": (0.1, 60.0, " s"), "sort_apart_m": (0.0, 2.0, " m")}


@dc.dataclass(frozen=True)
class LearningSettings:
    """One learning run.

    Args:
        balls: how many balls, one after another.
        base_seed: the first ball's trial seed (ball k: base_seed + k).
        interval_s: the stream's launch interval: when each report arrives
            relative to the next launches.
        correct: aim by the correction (False: at the target, every ball).
        sensor: the landing sensor.
        gain_floor, gate_m: the correction's (planning/landing_correction.py).
        sort_apart_m: two bins this far apart, across the line from the
            base to the scenario's target and centred on it, the balls
            thrown to them in turn (each judged at its own bin); 0: every
            ball to the scenario's target.
    """

    balls: int = 50
    base_seed: int = 300
    interval_s: float = 1.2
    correct: bool = True
    sensor: LandingSensor = LandingSensor()
    gain_floor: float = 0.1
    gate_m: float = 0.1
    sort_apart_m: float = 0.0

    def __post_init__(self):
        for name, (lo, hi, unit) in SETTING_RANGES.items():
            value = getattr(self, name)
            if not lo <= value <= hi:
                raise ValueError(f"{name} {value!r}: allowed {lo:g} to {hi:g}{unit}")

    def to_dict(self) -> dict:
        return dc.asdict(self)


def ball_target_m(scenario: Scenario, settings: LearningSettings, ball: int) -> np.ndarray:
    """Where ball `ball` is thrown to: the scenario's target, or its bin when sorting."""
    return bin_target_m(scenario.base_position_m(), scenario.target_position_m(), settings.sort_apart_m, ball)


def run_learning(scenario: Scenario, settings: LearningSettings, out_dir, *, progress=None) -> RunDir:
    """The run, ball by ball, into `out_dir` (a new run directory)."""
    from catchthrow.planning.design import load_design
    from catchthrow.planning.throw_planner import ScenarioThrowPlanner
    from catchthrow.sim.trial import run_trial

    run = RunDir(out_dir)
    if run.has_records():
        raise RunDirError(f"{run.trials_path} exists: a learning run starts from its first ball (use another --out)")
    run.create()
    run.prepare_scenario(scenario)
    atomic_write(run.file(LEARNING_FILE), json.dumps(settings.to_dict(), indent=1) + "\n")
    design = load_design(scenario)
    correction = LandingCorrection(base_m=tuple(scenario.base_position_m()), gain_floor=settings.gain_floor,
                                   gate_m=settings.gate_m)
    appender = run.appender()
    try:
        for k in range(settings.balls):
            seed = settings.base_seed + k
            t_launch_s = k * settings.interval_s
            target = ball_target_m(scenario, settings, k)
            aim = correction.aim_for(target, t_launch_s) if settings.correct else target
            estimate = correction.estimate_m.copy()
            planner = ScenarioThrowPlanner(aimed_at(scenario, aim), design)
            judged = aimed_at(scenario, target) if settings.sort_apart_m else scenario
            result = run_trial(judged, seed, throw_planner=planner)
            record = result.trial
            report = None
            if record.release is not None and record.landing is not None:
                m = settings.sensor.measure(record.landing.point_m, record.landing.t_s,
                                            scenario_seed=scenario.random_seed, trial_seed=seed)
                report = {"point_xy_m": list(m.point_xy_m), "t_reported_s": m.t_reported_s}
                correction.observe(Observation(t_launch_s + m.t_reported_s, tuple(aim), m.point_xy_m))
            learning = {
                "ball": k, "t_launch_s": t_launch_s, "aim_m": [float(v) for v in aim],
                "estimate_along_across_m": [float(v) for v in estimate], "learned_from": correction.learned,
                "gated": correction.gated, "landing_report": report, "correct": settings.correct,
            }
            record = dc.replace(record, extras={**record.extras, "learning": learning},
                                trace_path=run.save_trace(seed, result.trace))
            appender.append(record_line(record.to_json_dict()))
            if progress is not None:
                progress(k, record)
    finally:
        appender.close()
    return run
