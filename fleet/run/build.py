"""The parts of a run's simulated fleet: its scene, the vehicles on board each body, the
contact watch of a physics run (shared by ``fleet run`` and ``fleet vehicles``)."""

from __future__ import annotations

from typing import Any

import worlds
from fleet.config import Motion, RunConfig, SceneKind


def make_scene(config: RunConfig, world: worlds.World) -> Any:
    """The run's simulator: a pybullet ``sim.Scene`` (``scene = bullet``) or a
    ``sim.PlanarScene`` on the exact 2-D caster, which never loads pybullet (``planar``,
    teleport or kinematic motion: :class:`~fleet.config.RunConfig` refuses it with
    physics). Kinematic motion has no use for pybullet's dynamics: they are off."""
    import sim

    if config.resolved_scene is SceneKind.PLANAR:
        return sim.PlanarScene(world)
    return sim.Scene(world, gui=config.gui, dynamics=config.motion is not Motion.KINEMATIC)


def vehicle_scan_rate_hz(config: RunConfig, lidars: list[Any]) -> float:
    """Scans per second a vehicle sends (its ``LDR_RATE_HZ``).

    Teleporting robots over an unlimited link send every scan their LIDAR takes, so that a
    vantage step costs one LIDAR period of sim time instead of the 2 Hz default of a real
    radio; physics runs and links with a bandwidth keep the vehicle's default.
    """
    from fleet.vehicle import VehicleConfig

    default = VehicleConfig().scan_rate_hz
    if config.motion.value != "teleport" or config.link.bandwidth_bps is not None:
        return default
    return max(default, min(float(lidar.config.rate_hz) for lidar in lidars))


def build_vehicles(config: RunConfig, world: worlds.World, tanks: list[Any], lidars: list[Any],
                   ends: list[Any], signing: Any, fleet: Any = None) -> tuple[list[Any], list[Any]]:
    """The on-board side of every tank: a body adapter and a vehicle on its link end
    (system ids 1..N); the same for ``fleet run`` and ``fleet vehicles``. Kinematic motion
    needs the ``sim.KinematicFleet`` of ``tanks`` that the caller's loop advances."""
    import sim
    from fleet.sim_body import SimBody
    from fleet.vehicle import Vehicle, VehicleConfig

    motion = sim.Motion(config.motion.value)
    if (motion is sim.Motion.KINEMATIC) != (fleet is not None):
        raise ValueError(f"motion {motion.value}: kinematic motion runs in fleet run's own loop only")
    # A teleporting body has no use for a controller (a point body could not have one).
    bodies = [SimBody(t, lidar, sim.WaypointController(t) if motion is sim.Motion.PHYSICS else None,
                      motion=motion, drive=None if fleet is None else fleet.drive(i))
              for i, (t, lidar) in enumerate(zip(tanks, lidars))]
    lat, lon, alt = config.origin or world.geodetic_origin
    vcfg = VehicleConfig(arena=tuple(float(v) for v in world.domain),
                         scan_rate_hz=vehicle_scan_rate_hz(config, lidars), signing=signing,
                         origin_lat_deg=lat, origin_lon_deg=lon, origin_alt_m=alt)
    vehicles = [Vehicle(i + 1, body, end, vcfg)
                for i, (body, end) in enumerate(zip(bodies, ends))]
    return bodies, vehicles


def watch_contacts(scene: Any, config: RunConfig) -> None:
    """Count the robots' contacts (:mod:`sim.contacts`) when they drive (physics motion);
    teleported robots are set at poses checked free, so there is nothing to count."""
    if config.motion.value == "physics":
        from sim.contacts import ContactMonitor

        scene.contacts = ContactMonitor.for_scene(scene)


def collisions(scene: Any) -> dict[str, Any]:
    """The ``collisions`` block of a summary: the contact counts and spells of a physics
    run (:meth:`sim.contacts.ContactMonitor.as_dict`), or ``measured: false``."""
    monitor = getattr(scene, "contacts", None)
    if monitor is None:
        return {"measured": False, "why": "teleport motion: robots are placed, not driven"}
    return {"measured": True, **monitor.as_dict()}
