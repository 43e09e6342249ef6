"""The run loop over the real command path: sim bodies <- vehicles <- link <- station.

Each physics tick (240 Hz by default) the scene steps, due LIDARs scan in one batch and every
body ticks its controller; at :data:`COMMS_RATE_HZ` the vehicles, the link and the station
update. The planner sits behind the station and learns of the world only through MAVLink
telemetry; it is wrapped in :class:`~fleet.run.observed.ObservedPlanner` so the run can
record and measure what it does.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from fleet.config import LinkFaults, RunConfig
from fleet.run.ends import from_planner
from fleet.run.state import RunState

log = logging.getLogger(__name__)

COMMS_RATE_HZ = 60.0  # vehicles, link and station update rate, Hz of sim time
POSE_LOG_PERIOD_S = 0.1  # robots' poses go to the recording at 10 Hz of sim time
LINK_LOG_PERIOD_S = 0.2  # link quality goes to the recording 5 times a sim second (a teleport run lasts a few)
IDLE_TIMEOUT_S = 10.0  # whole fleet ready, planner not done, nothing asked: a stall


def link_config(faults: LinkFaults) -> Any:
    """The :class:`fleet.link.LinkConfig` of the run's fault flags (same both ways)."""
    from fleet.link import LinkConfig

    return LinkConfig.symmetric(loss=faults.loss, latency_s=faults.latency_s,
                                jitter_s=faults.jitter_s, corrupt=faults.corrupt,
                                baud=faults.bandwidth_bps)


class FleetLoop:
    """Drive one run through vehicles, a link and a station until it ends.

    Parameters
    ----------
    config : RunConfig
    scene : sim.Scene
    tanks, lidars, bodies : one per robot
        ``bodies`` are :class:`fleet.sim_body.SimBody` adapters the vehicles drive.
    vehicles : list of fleet.vehicle.Vehicle
    link : fleet.link.SimLink
    station : fleet.station.Station
    planner : ObservedPlanner
        The planner the station was given.
    state : RunState
    recorder : Recorder or NullRecorder
    lidar_rng : numpy.random.Generator
    progress : fleet.progress.Progress or None
    footprint : sim.TankConfig
        Passed to the recorder for the robots' boxes.
    """

    def __init__(self, config: RunConfig, scene: Any, tanks: list[Any], lidars: list[Any],
                 bodies: list[Any], vehicles: list[Any], link: Any, station: Any,
                 planner: Any, state: RunState, recorder: Any, lidar_rng: np.random.Generator,
                 progress: Any = None, footprint: Any = None) -> None:
        self.config = config
        self.scene = scene
        self.tanks = tanks
        self.lidars = lidars
        self.bodies = bodies
        self.vehicles = vehicles
        self.link = link
        self.station = station
        self.planner = planner
        self.state = state
        self.recorder = recorder
        self.rng = lidar_rng
        self.progress = progress
        self.footprint = footprint
        self.comms_every = max(1, round(1.0 / (COMMS_RATE_HZ * scene.dt_s)))
        self._next_pose_log = 0.0
        self._idle_since: float | None = None
        self._events_seen = 0
        self._next_link_log = LINK_LOG_PERIOD_S

    def _tick_bodies(self, t: float) -> None:
        """The bodies' part of a tick at sim time ``t``: due scans, every body's tick, the
        robots' records (a motion with its own way, kinematic, overrides this)."""
        n = len(self.tanks)
        due = [i for i in range(n) if self.lidars[i].due(t)]
        scans: dict[int, Any] = {}
        if due:
            scans = dict(zip(due, self.scene.scan([self.lidars[i] for i in due], self.rng)))
        for i, body in enumerate(self.bodies):
            body.tick(scans.get(i))
        self._track_bodies(t)

    def _track_bodies(self, t: float) -> None:
        log_now = t + 1e-12 >= self._next_pose_log
        if log_now:
            self._next_pose_log = t + POSE_LOG_PERIOD_S
        for i, tank in enumerate(self.tanks):
            s = tank.state()
            self.state.robots[i].move_to(float(s.x), float(s.y), float(s.yaw))
            if log_now:
                self.recorder.log_robot(i, t, s, self.footprint)

    def _forward_events(self) -> None:
        self._events_seen = forward_station_events(self.station, self._events_seen,
                                                   self.state, self.recorder)

    def _log_link(self, t: float) -> None:
        """Per robot: the downlink's lost-or-dropped fraction and mean latency so far."""
        for sysid, channels in self.link.stats().items():
            down = channels.get("downlink")
            if down is None or not down.sent:
                continue
            loss = (down.lost + down.dropped) / down.sent
            self.recorder.log_link(int(sysid) - 1, t, loss=loss, latency_s=down.mean_latency_s)

    def _next_event(self, tick: int, cap_tick: int) -> int:
        """The next tick at which something happens while no body moves (teleport motion,
        or a kinematic fleet at rest): a comms tick or a LIDAR scan falling due (bodies
        move only when their vehicle is told to, at a comms tick, and a tick between holds
        nothing else to do), at most ``cap_tick``.

        Stepping straight to it gives the run of a loop that visits every tick, at the
        cost of the ticks that do something: the physics (pybullet's settling of a placed
        chassis) still runs every tick inside ``scene.step``; only the poses the run
        records in between are not read.
        """
        every = self.comms_every
        nxt = tick + every - tick % every
        dt = self.scene.dt_s
        for lidar in self.lidars:
            due = lidar.due_s
            k = tick + 1 if not math.isfinite(due) else max(tick + 1, math.ceil(due / dt - 1e-9))
            if due <= (k - 1) * dt:  # ceil's round-off: due at the tick before
                k = max(tick + 1, k - 1)
            nxt = min(nxt, k)
        return max(tick + 1, min(nxt, cap_tick))

    def _idle(self) -> bool:
        """Whether the ticks before :meth:`_next_event` have nothing to do: always in
        teleport motion; physics steps every tick (a kinematic fleet overrides: idle while
        no body moves)."""
        return self.config.motion.value == "teleport"

    def _phases(self) -> list[str]:
        return [t.phase.value for t in self.station.robots.values()]

    def run(self) -> str:
        """Step until the station is done or a cap is hit; return how the run ended."""
        cfg = self.config
        scene = self.scene
        n = len(self.tanks)
        tick = 0
        cap_tick = math.ceil(cfg.max_sim_time_s / scene.dt_s - 1e-9)
        while True:
            if scene.time_s >= cfg.max_sim_time_s:
                return "time_cap"
            step = self._next_event(tick, cap_tick) - tick if self._idle() else 1
            scene.step(step)
            tick += step
            t = scene.time_s
            self.state.sim_time_s = t
            self.state.ticks += step
            self._tick_bodies(t)
            if tick % self.comms_every:
                continue
            for v in self.vehicles:
                v.update(t)
            self.link.advance(t)
            self.station.update(t)
            self.link.advance(t)
            self._forward_events()
            if t + 1e-9 >= self._next_link_log:
                self._next_link_log = t + LINK_LOG_PERIOD_S
                self._log_link(t)
            if self.progress is not None:
                self.progress.update(t, self.state.max_robot_steps, cfg.max_steps)
            if self.station.done:
                if len(self.station.lost_robots()) >= n:
                    return "no_robots"
                return from_planner(getattr(self.planner, "done_reason", None))
            phases = self._phases()
            settled = "ready" in phases and all(p in ("ready", "lost") for p in phases)
            if self.state.max_robot_steps >= cfg.max_steps:
                self.planner.hold = True
                if settled:
                    return "step_cap"
                continue
            if settled and len(phases) == n:
                if self._idle_since is None:
                    self._idle_since = t
                elif t - self._idle_since >= IDLE_TIMEOUT_S:
                    raise RuntimeError("planner left the whole fleet idle but is not done")
            else:
                self._idle_since = None


#: Station events worth a line in the summary and the recording's event log.
FORWARDED_EVENTS = ("lost", "failsafe", "command_failed", "command_rejected", "target_refused",
                    "stalled", "vehicle_text", "discovered", "rejoined", "done")


def forward_station_events(station: Any, seen: int, state: RunState, recorder: Any) -> int:
    """Copy the station's new notable events into the run's event list; return the count."""
    events = station.events
    for ev in events[seen:]:
        if ev.kind.value in FORWARDED_EVENTS:
            who = "" if ev.robot is None else f"robot {ev.robot}: "
            state.event(f"{who}{ev.kind.value}: {ev.text}", ev.level, recorder)
    return len(events)


def link_statistics(link: Any, station: Any) -> dict[str, Any]:
    """JSON-ready link and station counters for the summary."""
    out: dict[str, Any] = {}
    try:
        out["channels"] = link.stats_dict()
    except AttributeError:
        pass
    if station is not None:
        out["station"] = {k: (v if not isinstance(v, float) or math.isfinite(v) else None)
                          for k, v in station.stats().items()}
    return out
