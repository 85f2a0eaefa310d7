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
