"""Where the human keeps things on the workspace table (``/base`` frame, metres): a light module,
shared by the physics (``world.py``) and the builder process (which must not load pybullet).
"""

from __future__ import annotations

import math

#: Where the builder keeps each object in its workspace (x, y, yaw), on the workspace table. The
#: boxes' spots are where the right arm puts them down (0.63, -0.30 | -0.10) so that the cleanup
#: pose (0.65, -0.25) sees every tool; the legs lie around the table top.
WORKSPACE_SPOTS: dict[str, tuple[float, float, float]] = {
    "table_top": (0.92, 0.22, 0.0),
    "leg_1": (0.80, 0.46, 0.0),
    "leg_2": (0.88, 0.46, 0.0),
    "leg_3": (0.96, 0.46, 0.0),
    "leg_4": (1.04, 0.46, 0.0),
    "screwdriver": (0.74, -0.42, math.pi / 2),
    "screws_box": (0.63, -0.30, 0.0),
    "brackets_box": (0.63, -0.10, 0.0),
}

#: Where an assembled leg ends up (on a corner of the table top).
ASSEMBLY_SPOTS: dict[str, tuple[float, float, float]] = {
    "leg_1": (0.80, 0.10, 0.0),
    "leg_2": (1.04, 0.10, 0.0),
    "leg_3": (0.80, 0.34, math.pi),
    "leg_4": (1.04, 0.34, math.pi),
}

__all__ = ["ASSEMBLY_SPOTS", "WORKSPACE_SPOTS"]
