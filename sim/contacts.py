"""Contacts of the robots' chassis with obstacles, the domain walls and each other.

A :class:`ContactMonitor` reads pybullet's contact points of every tank's base link (the
chassis box and its casters; the wheels lie inside the chassis footprint, so nothing
reaches them first) after the physics steps (``Scene.contacts``; :meth:`ContactMonitor.step`
is called by :meth:`sim.scene.Scene.step`). A *contact* is one spell of touching between a
robot and one other body: it starts at the first sample with a contact point between the
two, and ends at the last such sample once ``gap_s`` (0.1 s) has passed without one: a
tank pushing against a pillar touches, bounces off by a fraction of a millimetre and
touches again, step after step, and that is one collision, not dozens. The ground, which
the casters always touch, is no contact.

Sampling: every ``every`` physics steps (4 by default: 60 Hz at 240 Hz physics), not every
step: a query costs about 8 % of a physics step of 8 tanks (measured on the benchmark scene
of ``bench/sim_loop.py``, 8 x 240 queries against 240 steps, best of 7), a sample every
fourth step 2 %. The price: a touch shorter than one sampling period (17 ms) can be missed,
and times are those of the samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sim._quiet_import import import_pybullet

p = import_pybullet()  # pybullet, its import-time banner dropped

#: pybullet's link index of a body's base.
BASE_LINK = -1


@dataclass(frozen=True)
class Contact:
    """One spell of touching. ``robot``: tank index; ``kind``: ``"obstacle"``, ``"wall"`` or
    ``"robot"``; ``other``: the obstacle's name, ``"domain wall"`` or ``"robot <k>"``;
    ``start_s``, ``end_s``: sim time of its first and last touching samples, seconds
    (``end_s`` None while it lasts)."""

    robot: int
    kind: str
    other: str
    start_s: float
    end_s: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"robot": self.robot, "kind": self.kind, "with": self.other,
                "start_s": round(self.start_s, 6),
                "end_s": None if self.end_s is None else round(self.end_s, 6)}


class ContactMonitor:
    """Watches the tanks of one scene for contacts (see the module docstring).

    Parameters
    ----------
    client_id : int
        The scene's pybullet client.
    tank_bodies : sequence of int
        pybullet body ids of the tanks, in robot order.
    obstacle_bodies : sequence of int
        Body ids of the world's obstacles, in the world's order, with ``obstacle_names``.
    wall_body, ground_body : int
        Body ids of the domain walls and of the ground.
    every : int
        Physics steps between samples (>= 1).
    gap_s : float
        Time without a contact point that ends a spell, seconds (>= 0).
    """

    def __init__(self, client_id: int, tank_bodies: Sequence[int], obstacle_bodies: Sequence[int],
                 obstacle_names: Sequence[str], wall_body: int, ground_body: int, *,
                 every: int = 4, gap_s: float = 0.1) -> None:
        if every < 1:
            raise ValueError(f"ContactMonitor: every must be >= 1, got {every}")
        if not gap_s >= 0:
            raise ValueError(f"ContactMonitor: gap_s must be >= 0, got {gap_s!r}")
        if len(obstacle_bodies) != len(obstacle_names):
            raise ValueError("ContactMonitor: one name per obstacle body")
        self._client = client_id
        self._tanks = list(tank_bodies)
        self._robot_of = {b: i for i, b in enumerate(self._tanks)}
        self._what = {b: ("obstacle", repr(str(n))) for b, n in zip(obstacle_bodies, obstacle_names)}
        self._what[wall_body] = ("wall", "domain wall")
        self._ground = ground_body
        self.every = int(every)
        self.gap_s = float(gap_s)
        self._open: dict[tuple[int, int], Contact] = {}
        self._seen: dict[tuple[int, int], float] = {}  # open spell -> its last touching sample
        self.closed: list[Contact] = []
        self.samples = 0

    @classmethod
    def for_scene(cls, scene: Any, *, every: int = 4, gap_s: float = 0.1) -> ContactMonitor:
        """A monitor of every tank of ``scene`` (a :class:`sim.scene.Scene`)."""
        st = scene.statics
        return cls(scene.client_id, [t.body_id for t in scene.tanks], st.obstacles,
                   [o.name for o in scene.world.obstacles], st.walls, st.ground, every=every,
                   gap_s=gap_s)

    def step(self, tick: int, t_s: float) -> None:
        """Called after physics step ``tick`` (sim time ``t_s``): sample every ``every``."""
        if tick % self.every == 0:
            self.sample(t_s)

    def sample(self, t_s: float) -> None:
        """Read the contacts now; open and close spells."""
        self.samples += 1
        now: set[tuple[int, int]] = set()
        for i, body in enumerate(self._tanks):
            for point in p.getContactPoints(bodyA=body, linkIndexA=BASE_LINK, physicsClientId=self._client):
                other = point[2]
                if other == self._ground or other == body:
                    continue
                j = self._robot_of.get(other)
                if j is not None:  # one spell per pair of robots, kept under the lower index
                    now.add((min(i, j), -1 - max(i, j)))
                elif other in self._what:
                    now.add((i, other))
        for key in now:
            if key not in self._open:
                robot, other = key
                if other < 0:
                    kind, name = "robot", f"robot {-1 - other}"
                else:
                    kind, name = self._what[other]
                self._open[key] = Contact(robot, kind, name, t_s)
            self._seen[key] = t_s
        for key in [k for k in self._open if k not in now and t_s - self._seen[k] >= self.gap_s]:
            c = self._open.pop(key)
            self.closed.append(Contact(c.robot, c.kind, c.other, c.start_s, self._seen.pop(key)))

    def contacts(self) -> list[Contact]:
        """Every spell so far, ended or not, in order of start (then robot)."""
        return sorted([*self.closed, *self._open.values()], key=lambda c: (c.start_s, c.robot, c.other))

    def as_dict(self) -> dict[str, Any]:
        """The ``collisions`` block of a run's summary: counts by kind and every spell."""
        spells = self.contacts()
        return {
            "robot_obstacle": sum(c.kind == "obstacle" for c in spells),
            "robot_wall": sum(c.kind == "wall" for c in spells),
            "robot_robot": sum(c.kind == "robot" for c in spells),
            "sample_period_steps": self.every,
            "contacts": [c.as_dict() for c in spells],
        }
