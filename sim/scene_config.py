"""Configuration of a simulated scene: physics clock, solver and static geometry."""

from __future__ import annotations

from dataclasses import dataclass

from sim._checks import non_negative, positive, positive_int


@dataclass(frozen=True)
class SceneConfig:
    """Physics and geometry settings of a :class:`~sim.scene.Scene`.

    Attributes
    ----------
    physics_rate_hz : float
        Fixed physics step rate, Hz (default 240); ``dt_s = 1 / physics_rate_hz``.
    solver_iterations : int
        Fixed constraint-solver iteration count (fixed for determinism).
    gravity_mps2 : float
        Gravity magnitude, m/s^2, pointing down (-z).
    obstacle_height_m : float
        Height of the extruded obstacle prisms and domain walls, metres.
    wall_thickness_m : float
        Thickness of the domain walls, metres; their inner faces lie exactly on the domain
        rectangle.
    circle_tolerance_m : float
        Largest radial deviation of the polygonal prism that stands in for a circular
        obstacle, metres (see :mod:`sim.meshes`). Ray casting a true cylinder costs several
        times more than a mesh, hence the tessellation.
    ray_threads : int
        ``numThreads`` passed to pybullet's batched ray test (1 = the calling thread).
    cone_friction : bool
        pybullet's friction-cone contact model. Off by default: the two-direction
        (pyramid) approximation steps about 15 % faster and the tanks drive and turn to the
        same tolerances.
    """

    physics_rate_hz: float = 240.0
    solver_iterations: int = 10
    gravity_mps2: float = 9.81
    obstacle_height_m: float = 0.5
    wall_thickness_m: float = 0.2
    circle_tolerance_m: float = 0.1e-3
    ray_threads: int = 1
    cone_friction: bool = False

    def __post_init__(self) -> None:
        positive("SceneConfig", "physics_rate_hz", self.physics_rate_hz)
        positive_int("SceneConfig", "solver_iterations", self.solver_iterations)
        non_negative("SceneConfig", "gravity_mps2", self.gravity_mps2)
        positive("SceneConfig", "obstacle_height_m", self.obstacle_height_m)
        positive("SceneConfig", "wall_thickness_m", self.wall_thickness_m)
        positive("SceneConfig", "circle_tolerance_m", self.circle_tolerance_m)
        positive_int("SceneConfig", "ray_threads", self.ray_threads)

    @property
    def dt_s(self) -> float:
        """Physics step, seconds."""
        return 1.0 / self.physics_rate_hz
