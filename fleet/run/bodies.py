"""The run's body: the tank of reference [9] or the paper's point observer.

==========  ==================================  ===================================
            ``tank`` (default)                  ``point``
==========  ==================================  ===================================
buffer      footprint radius (0.195 m) + 0.05   :data:`fleet.config.POINT_BUFFER_UNITS`
            m margin                            times the world's metres per unit
in scans    its chassis blocks teammates'       invisible to teammates
            beams (the planner masks such
            returns, :mod:`planning.teammates`)
lidar       on the body's x axis, beams start   at the point itself
            outside the hull
motion      teleport, physics                   teleport
==========  ==================================  ===================================

Generated Fig. 5 worlds are made for the body (:func:`worlds.generate.fig5_scale`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import worlds
from fleet.config import POINT_BUFFER_UNITS, Body, RunConfig
from worlds.generate import fig5_scale, scaled_world

#: Clearance beyond the tank's footprint radius kept from seen boundaries, metres (the
#: horizon planner's own default margin).
TANK_MARGIN_M = 0.05


@dataclass(frozen=True)
class BodyPlan:
    """What the run's robots are.

    Attributes
    ----------
    kind : Body
    buffer_m : float
        ``lambda``: the distance kept from every seen boundary, metres.
    footprint_radius_m : float
        Radius of the circle holding the footprint, metres (0 for the point).
    tank : sim.TankConfig
        The tank's geometry (also drawn for a tank).
    """

    kind: Body
    buffer_m: float
    footprint_radius_m: float
    tank: Any

    @property
    def visible(self) -> bool:
        """Whether a robot shows in its teammates' scans."""
        return self.kind is Body.TANK


def body_plan(config: RunConfig, world: worlds.World) -> BodyPlan:
    """The body of ``config`` in ``world`` (see the module docstring)."""
    import sim

    tank = sim.TankConfig()
    if config.body is Body.POINT:
        return BodyPlan(Body.POINT, POINT_BUFFER_UNITS * float(world.scale), 0.0, tank)
    return BodyPlan(Body.TANK, tank.footprint_radius_m + TANK_MARGIN_M, tank.footprint_radius_m, tank)


def fit_world(world: worlds.World, plan: BodyPlan) -> worlds.World:
    """A generated Fig. 5 world enlarged for the body when its gaps do not admit it; any
    other world as it is (``fleet worlds check`` says where a body does not fit)."""
    if world.name != "fig5":
        return world
    f = fig5_scale(plan.buffer_m)
    if f == 1.0:
        return world
    note = (f"{world.note} Enlarged {f:.3f} times so that every gap admits the {plan.kind.value}'s "
            f"buffer of {plan.buffer_m:.3f} m.")
    return scaled_world(world, f, note=note)


def add_bodies(scene: Any, poses: list[worlds.Pose2], plan: BodyPlan) -> list[Any]:
    """One body per pose in ``scene``: tanks, or point bodies."""
    if plan.kind is Body.POINT:
        return [scene.add_point(p) for p in poses]
    return [scene.add_tank(p, plan.tank) for p in poses]


def lidar_config(plan: BodyPlan, preset: str) -> Any:
    """The sensor preset for the body: cast from the point itself for the point observer."""
    import sim

    cfg = sim.LidarConfig.preset(preset)
    return dataclasses.replace(cfg, mount_x_m=0.0) if plan.kind is Body.POINT else cfg
