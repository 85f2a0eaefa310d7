"""Every random number's stream, from the scenario seed and the trial seed.

One `numpy.random.SeedSequence([scenario_seed, trial_seed])` per trial, and
each random consumer its own child of it (`SeedSequence.spawn`'s children:
spawn key (consumer index, *index)), so that no two consumers ever draw the
same numbers (two consumers seeded alike, say [300, trial seed, 0] both,
would draw identical streams). An
`index` gives a consumer one stream per call, frame or step, reproducible
without carrying generator state.

Consumers (the order is part of the record format: appending is safe,
reordering changes every record):
- `launcher`: the launch drawn from the scenario's ranges (config.launcher);
- `grasp_selector`: the random candidate intercepts, per planning call
  (seeded by `catch.selector_seed` instead of the scenario seed);
- `camera_noise`: the depth noise, per frame;
- `tactile_noise`: the finger pads' noise, per step;
- `design_selector`: the grasp selector's draws for the offline design's launches;
- `release_starts`: the release optimisers' random starts (feasibility, design);
- `t_c_state_noise`: the noise on the joint state the throw is planned from
  (`throw.state_noise_*`), once per trial;
- `mocap_noise`: the motion-capture noise, per frame (perception/mocap.py);
- `throw_oracle`: the throw oracle's perturbed starts (coverage/throw_oracle.py);
- `landing_sensor`: the landing sensor's noise, once per thrown ball (perception/landing_sensor.py).
"""

from __future__ import annotations

import numpy as np

CONSUMERS = (
    "launcher", "grasp_selector", "camera_noise", "tactile_noise", "design_selector", "release_starts", "t_c_state_noise",
    "mocap_noise", "throw_oracle", "landing_sensor",
)


def seed_sequence(consumer: str, scenario_seed: int, trial_seed: int, *index: int) -> np.random.SeedSequence:
    """The consumer's own child of SeedSequence([scenario_seed, trial_seed]) (and its index-th grandchild ...)."""
    if consumer not in CONSUMERS:
        raise ValueError(f"unknown random consumer {consumer!r} (known: {', '.join(CONSUMERS)})")
    key = (CONSUMERS.index(consumer), *(int(i) for i in index))
    return np.random.SeedSequence([int(scenario_seed), int(trial_seed)], spawn_key=key)


def rng(consumer: str, scenario_seed: int, trial_seed: int, *index: int) -> np.random.Generator:
    """A generator on the consumer's own stream."""
    return np.random.default_rng(seed_sequence(consumer, scenario_seed, trial_seed, *index))
