"""The seeded ball launcher: one launch state per trial seed (pure)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catchthrow import seeds
from catchthrow.config.schema import Scenario


@dataclass(frozen=True)
class Launch:
    position_m: np.ndarray  # muzzle, world frame
    velocity_mps: np.ndarray
    speed_mps: float
    elevation_deg: float
    azimuth_deg: float

    def to_dict(self) -> dict:
        return {
            "position_m": self.position_m.tolist(),
            "velocity_mps": self.velocity_mps.tolist(),
            "speed_mps": self.speed_mps,
            "elevation_deg": self.elevation_deg,
            "azimuth_deg": self.azimuth_deg,
        }


def launch_rng(scenario: Scenario, seed: int) -> np.random.Generator:
    """The launcher's generator: from the scenario seed and the trial seed only."""
    return seeds.rng("launcher", scenario.random_seed, seed)


def draw_launch(scenario: Scenario, seed: int) -> Launch:
    """Launch speed and angles drawn uniformly from the scenario's ranges."""
    L = scenario.launcher
    rng = launch_rng(scenario, seed)
    speed = float(rng.uniform(*L.speed_mps_range))
    elevation = float(rng.uniform(*L.elevation_deg_range))
    azimuth = float(rng.uniform(*L.azimuth_deg_range))
    return launch_from_values(scenario, speed, elevation, azimuth)


def launch_from_values(scenario: Scenario, speed_mps: float, elevation_deg: float, azimuth_deg: float) -> Launch:
    """The launch with the given values (fired from the muzzle towards the base)."""
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    # From the muzzle towards the base (-x), turned towards +y by the azimuth.
    v = speed_mps * np.array([-np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    return Launch(
        position_m=scenario.muzzle_position_m(),
        velocity_mps=v,
        speed_mps=float(speed_mps),
        elevation_deg=float(elevation_deg),
        azimuth_deg=float(azimuth_deg),
    )


def nominal_launch(scenario: Scenario) -> Launch:
    """The launch at the middle of every range."""
    L = scenario.launcher
    return launch_from_values(
        scenario,
        float(np.mean(L.speed_mps_range)),
        float(np.mean(L.elevation_deg_range)),
        float(np.mean(L.azimuth_deg_range)),
    )
