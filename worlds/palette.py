"""One colour per robot index, the same in every output (recordings, figures, CLI drawings).

Robots are numbered from 0, as the planner and the recording number them; robot ``k``
(MAVLink system id ``k + 1``) always has ``ROBOT_HEX[k % len(ROBOT_HEX)]``.
"""

from __future__ import annotations

#: matplotlib's tab10 cycle, in its order: blue, orange, green, red, purple, brown, pink,
#: cyan.
ROBOT_HEX = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
             "#17becf")


def robot_hex(robot: int) -> str:
    """``"#rrggbb"`` of robot ``robot`` (0-based)."""
    return ROBOT_HEX[int(robot) % len(ROBOT_HEX)]


def robot_rgb(robot: int) -> tuple[int, int, int]:
    """``(r, g, b)`` 0-255 of robot ``robot``."""
    h = robot_hex(robot)
    return int(h[1:3], 16), int(h[3:5], 16), int(h[5:7], 16)
