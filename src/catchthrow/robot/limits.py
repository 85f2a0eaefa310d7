"""Rated limits of the KUKA LBR iiwa 14 R820 (KUKA data sheet, SPEC §2).

The paper's "1.7 rad/s max" is not the data sheet: these are.
"""

from __future__ import annotations

import numpy as np

POSITION_LIMIT_RAD = np.deg2rad([170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0])
VELOCITY_LIMIT_RADPS = np.deg2rad([85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0])
TORQUE_LIMIT_NM = np.array([320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0])

# Not on the data sheet; a conservative bound used by planners that need one
# (the sequential baseline's deceleration, the online release planner).
ACCELERATION_LIMIT_RADPS2 = np.deg2rad([300.0, 300.0, 350.0, 350.0, 450.0, 450.0, 450.0])

# The limits the `ruckig` throw segment is generated within (not on the data
# sheet either). Speed: 95 % of rated, the headroom the offline design keeps
# for tracking (planning.design.DESIGN_RATIO_TARGET). Acceleration: 4x the
# conservative bound above, the largest the paper's cubic throws of the
# default design already demand (3.1-4.0x measured over its catch states);
# the inverse-dynamics audit of every planned throw (the record's
# max_torque_ratio) stays below rated with them. Jerk: that acceleration
# reached in 50 ms.
THROW_SPEED_FRACTION = 0.95
THROW_ACCELERATION_LIMIT_RADPS2 = 4.0 * ACCELERATION_LIMIT_RADPS2
THROW_JERK_LIMIT_RADPS3 = THROW_ACCELERATION_LIMIT_RADPS2 / 0.05

# The dynamic fidelity checks a throw's reference against this share of
# rated joint speed: there the joints follow the reference under inverse-
# dynamics control and overshoot it a little (measured on the default
# scenario, seeds 300-349, the fixed-release throw: up to 0.8 % of rated,
# joint 6 of seed 340 at 1.0025 x rated from a reference at 0.9947), and it
# is the simulated joint that must stay within the data sheet.
DYNAMIC_THROW_SPEED_FRACTION = 0.98
