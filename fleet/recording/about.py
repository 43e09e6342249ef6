"""The page that explains a recording, logged once as a static ``TextDocument``."""

from __future__ import annotations

from collections.abc import Sequence

from fleet.recording import colors


def about_markdown(world_name: str, robot_ids: Sequence[int]) -> str:
    """Markdown of the ``about`` page: timelines, step numbering, frames, colours."""
    robots = "\n".join(
        f"- robot {r}: colour `#{''.join(f'{int(c):02x}' for c in colors.robot_color(r))}`"
        for r in robot_ids
    ) or "- (no robots)"
    return f"""# Run of world `{world_name}`

## Timelines

- **`step`** (opens first): the fleet's vantage steps, counted over all robots in the
  order the planner received them, from 1. With two robots that took 5 vantage steps
  each, `step` runs from 1 to 10. Each robot's own step index is in the decision log
  (`robot 0, its step 3`) and in the plot `metrics/steps/<robot>`.
- **`sim_time`**: simulated seconds of the physics clock; poses, scans and the link
  statistics between vantage steps are on it.

## Frames

World frame ENU: x east (to the right in the top-down map), y north (up), z up, metres;
yaw counter-clockwise from +x. The `rho(theta)` plots put the bin angle theta (radians,
world frame, -pi to pi) to the right and the range rho (metres) up.

## Robots

One colour and one index per robot, the same in every view, in the matplotlib figures,
in `fleet worlds show` and in the command line's text:

{robots}

## Reading the views

- Horizons: grey when explored, magenta while open; hover or select one to see its
  curvature (`curvature_per_m`) and flag. Only the chosen edge of each decision is
  labelled (the arrow, with the decision's kind and curvature).
- Map: free cells light, occupied dark, unknown transparent.
"""
