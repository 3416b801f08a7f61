"""Units and names shared by every layer (SI inside, degrees only at the edges)."""

from __future__ import annotations

import math

DEG = math.pi / 180.0          # rad per degree
TRAVEL = 15 * DEG              # rad, the operating travel +-15 deg of each axis (paper Table 1)
AXES = ("pitch", "roll")       # gimbal axes, in this order everywhere (MJCF joint names)
ACTUATORS = ("pitch_a", "pitch_b", "roll_a", "roll_b")   # two in parallel per axis (MJCF motors)
