"""A tracked differential-drive robot body in a pybullet scene.

Its state is a :class:`sim.body_state.TankState` (the table of fields and units is there).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from shapely.geometry import Polygon

from sim._quiet_import import import_pybullet
from sim.body_state import TankState, wrap
from sim.meshes import box_footprint
from sim.raybatch import GROUP_SOLID, GROUP_WHEELS, MASK_ALL, MASK_UNSEEN
from sim.tank_config import TankConfig
from worlds import Pose2

if TYPE_CHECKING:
    from sim.scene import Scene

p = import_pybullet()

__all__ = ["Tank", "TankState", "wrap", "yaw_of", "yaw_quaternion"]

WHEEL_MASS_FRACTION = 0.04
#: The casters float this far (m) above flat ground when the chassis is level, so the
#: weight rests on the driven wheels (traction) and a caster only catches the pitch.
CASTER_GAP_M = 0.002
#: Position gain of the brake that holds the wheels when both tracks are commanded 0.
BRAKE_GAIN = 0.5
#: Time (s) between a zero track command and the brake engaging (the wheels stop first).
BRAKE_DELAY_S = 0.1
#: Contact points farther apart than this (m) are left out of the solver. Bullet keeps up to
#: four points per contact manifold within its breaking distance (2 cm) and, by default,
#: solves them all: on a rolling sphere wheel the points it rolled off lift away but stay in
#: the manifold, so each wheel carried about four constraints where one touches. Zero keeps
#: only touching (or penetrating) points: a physics step with 8 driving tanks then costs
#: 0.57 x as much, and the tanks drive and turn to the same tolerances.
CONTACT_PROCESSING_THRESHOLD_M = 0.0


_TWO_PI = 2.0 * math.pi


def yaw_of(quaternion: tuple[float, float, float, float]) -> float:
    """Yaw (rad, CCW from +x) of a pybullet ``(x, y, z, w)`` quaternion."""
    qx, qy, qz, qw = quaternion
    return wrap(math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)))


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """pybullet ``(x, y, z, w)`` quaternion of a rotation by ``yaw`` about +z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


class Tank:
    """A tank body; create it with :meth:`sim.scene.Scene.add_tank`.

    The base link is the chassis box plus two spherical casters (front and rear, low
    friction); links ``0 .. k-1`` are the left track's driven wheels and ``k .. 2k-1`` the
    right track's, spheres on revolute joints about body +y (positive wheel speed drives
    forward). Tracks are velocity-controlled with the motor force limit of the config.

    Its chassis box blocks other robots' beams between its ground clearance and its top
    (:meth:`blocks_at`), and other tanks keep clear of its footprint (``collides``).
    """

    collides = True

    def __init__(self, scene: Scene, index: int, pose: Pose2, config: TankConfig) -> None:
        self._scene = scene
        self.index = index
        self._config = config
        # Read by every track command: once here (the config is fixed, :attr:`config`).
        self._vmax = config.max_track_speed_mps
        self._wheel_r = config.wheel_radius_m
        self._client = scene.client_id
        self.body_id = self._build(pose)
        k = config.wheels_per_side
        self._joints = list(range(2 * k))
        self._left = k
        self._torque = config.motor_force_n * config.wheel_radius_m / k
        self._forces = [self._torque] * (2 * k)
        self._command = (0.0, 0.0)
        self._commanded = False
        self.set_track_speeds(0.0, 0.0)

    @property
    def scene(self) -> Scene:
        """The scene this tank lives in."""
        return self._scene

    @property
    def config(self) -> TankConfig:
        """The body's dimensions and limits (fixed: the pybullet body is built from them)."""
        return self._config

    @property
    def half_extents(self) -> tuple[float, float]:
        """Half length and half width of the chassis footprint, metres."""
        return self._config.length_m / 2, self._config.width_m / 2

    @property
    def footprint_radius_m(self) -> float:
        """Radius of the circle about the body centre that holds the footprint, metres."""
        return self._config.footprint_radius_m

    def blocks_at(self, height_m: float) -> bool:
        """Whether the chassis spans the height ``height_m`` (metres) when at rest."""
        c = self._config
        return c.ground_clearance_m <= height_m <= c.ground_clearance_m + c.height_m

    # -- construction ---------------------------------------------------------------------
    def _build(self, pose: Pose2) -> int:
        c = self.config
        client = self._client
        half = [c.length_m / 2, c.width_m / 2, c.height_m / 2]
        if c.wheels_per_side == 1:
            rc = c.caster_radius_m
            zc = rc + CASTER_GAP_M - c.body_z_m
            xc = c.length_m / 2 - rc - 0.01
            base_shape = p.createCollisionShapeArray(
                shapeTypes=[p.GEOM_BOX, p.GEOM_SPHERE, p.GEOM_SPHERE],
                halfExtents=[half, [0, 0, 0], [0, 0, 0]],
                radii=[0.0, rc, rc],
                collisionFramePositions=[[0, 0, 0], [xc, 0, zc], [-xc, 0, zc]],
                physicsClientId=client,
            )
        else:
            base_shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        wheel_shape = p.createCollisionShape(p.GEOM_SPHERE, radius=c.wheel_radius_m, physicsClientId=client)
        k = c.wheels_per_side
        xs = [0.0] if k == 1 else list(np.linspace(c.wheelbase_m / 2, -c.wheelbase_m / 2, k))
        zw = c.wheel_radius_m - c.body_z_m
        positions = [[x, side * c.track_width_m / 2, zw] for side in (1, -1) for x in xs]
        n = len(positions)
        wheel_mass = WHEEL_MASS_FRACTION * c.mass_kg
        body = p.createMultiBody(
            baseMass=c.mass_kg - n * wheel_mass,
            baseCollisionShapeIndex=base_shape,
            basePosition=[pose.x, pose.y, c.body_z_m],
            baseOrientation=yaw_quaternion(pose.yaw),
            linkMasses=[wheel_mass] * n,
            linkCollisionShapeIndices=[wheel_shape] * n,
            linkVisualShapeIndices=[-1] * n,
            linkPositions=positions,
            linkOrientations=[[0, 0, 0, 1]] * n,
            linkInertialFramePositions=[[0, 0, 0]] * n,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=[0] * n,
            linkJointTypes=[p.JOINT_REVOLUTE] * n,
            linkJointAxis=[[0, 1, 0]] * n,
            physicsClientId=client,
        )
        if body < 0:
            raise RuntimeError("pybullet refused to create the tank body")
        p.setCollisionFilterGroupMask(body, -1, GROUP_SOLID, MASK_ALL, physicsClientId=client)
        for link in range(n):
            p.setCollisionFilterGroupMask(body, link, GROUP_WHEELS, MASK_UNSEEN, physicsClientId=client)
        # pybullet applies a changeDynamics call that carries damping to the base, whatever
        # link it names: damping goes in its own call, friction per link.
        p.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=client)
        # Friction anchors stop the slow creep of resting contacts under the iterative solver.
        p.changeDynamics(body, -1, lateralFriction=c.caster_friction, rollingFriction=0.0,
                         spinningFriction=0.0, frictionAnchor=1,
                         contactProcessingThreshold=CONTACT_PROCESSING_THRESHOLD_M, physicsClientId=client)
        for link in range(n):
            p.changeDynamics(body, link, lateralFriction=c.wheel_friction, rollingFriction=0.0,
                             spinningFriction=0.0, frictionAnchor=1,
                             contactProcessingThreshold=CONTACT_PROCESSING_THRESHOLD_M, physicsClientId=client)
        return body

    # -- commands ---------------------------------------------------------------------------
    def set_track_speeds(self, left_mps: float, right_mps: float) -> None:
        """Command the track surface speeds, m/s (clipped to ``max_track_speed_mps``).

        A zero command on both tracks stops the wheels and, :data:`BRAKE_DELAY_S` later,
        engages a brake (position hold at the wheel angles of that moment, same force
        limit): a velocity motor at zero lets a resting body creep by a few millimetres per
        second under pybullet's iterative solver. A command equal to the last one costs no
        pybullet call.
        """
        if not (math.isfinite(left_mps) and math.isfinite(right_mps)):
            raise ValueError(f"tank {self.index}: track speeds must be finite, got {left_mps!r}, {right_mps!r}")
        vmax = self._vmax
        # The clip as comparisons, not min(max()): the same values, a third of the time
        # (this runs at every control instant of every tank).
        left = -vmax if left_mps < -vmax else vmax if left_mps > vmax else left_mps
        right = -vmax if right_mps < -vmax else vmax if right_mps > vmax else right_mps
        if self._commanded and left == self._command[0] and right == self._command[1]:
            return
        self._command = (left, right)
        self._commanded = True
        if left == 0.0 and right == 0.0:
            self._scene._schedule_brake(self)
        else:
            self._scene._cancel_brake(self)
        r = self._wheel_r
        k = self._left
        p.setJointMotorControlArray(
            self.body_id, self._joints, p.VELOCITY_CONTROL,
            targetVelocities=[left / r] * k + [right / r] * k,
            forces=self._forces, physicsClientId=self._client,
        )

    def engage_brake(self) -> None:
        """Hold the wheels at their current angles (called by the scene after a stop)."""
        client = self._client
        angles = [js[0] for js in p.getJointStates(self.body_id, self._joints, physicsClientId=client)]
        p.setJointMotorControlArray(
            self.body_id, self._joints, p.POSITION_CONTROL, targetPositions=angles,
            forces=self._forces, positionGains=[BRAKE_GAIN] * len(angles), physicsClientId=client,
        )

    @property
    def command(self) -> tuple[float, float]:
        """The last (clipped) left and right track speed command, m/s."""
        return self._command

    # -- state ------------------------------------------------------------------------------
    def pose_tuple(self) -> tuple[float, float, float]:
        """``(x, y, yaw)`` of the body centre: one pybullet call, no validation."""
        pos, (qx, qy, qz, qw) = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._client)
        # yaw_of and wrap written out (the same operations, so the same bits): read at
        # every control instant of every tank, where two calls cost a fifth of the read.
        w = (math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)) + math.pi) % _TWO_PI - math.pi
        return pos[0], pos[1], (w - _TWO_PI if w >= math.pi else w)

    def state(self) -> TankState:
        """The current :class:`TankState`."""
        pos, orn = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._client)
        lin, ang = p.getBaseVelocity(self.body_id, physicsClientId=self._client)
        yaw = yaw_of(orn)
        v = lin[0] * math.cos(yaw) + lin[1] * math.sin(yaw)
        return TankState(pos[0], pos[1], yaw, v, ang[2], self._scene.time_s)

    def footprint(self, pose: Pose2 | None = None) -> Polygon:
        """The footprint rectangle (metres, world frame) at ``pose`` or where the body is."""
        x, y, yaw = (pose.x, pose.y, pose.yaw) if pose is not None else self.pose_tuple()
        return box_footprint(x, y, yaw, self.config.length_m, self.config.width_m)

    def base_z_tilt(self) -> tuple[float, float]:
        """Chassis centre height (m) and tilt of the body z axis from vertical (rad)."""
        pos, orn = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._client)
        qx, qy = orn[0], orn[1]
        zz = 1.0 - 2.0 * (qx * qx + qy * qy)  # z component of the body z axis
        return pos[2], math.acos(max(-1.0, min(1.0, zz)))

    def place(self, x: float, y: float, yaw: float) -> None:
        """Set the body at ``(x, y, yaw)``, at rest, unchecked: for a mover that has checked
        the way itself (:class:`sim.kinematic.KinematicFleet`, in a scene without dynamics)."""
        p.resetBasePositionAndOrientation(self.body_id, [x, y, self._config.body_z_m], yaw_quaternion(yaw),
                                          physicsClientId=self._client)

    # -- teleport ---------------------------------------------------------------------------
    def teleport(self, pose: Pose2) -> None:
        """Set the body at ``pose`` (at rest, tracks stopped) after checking it is free.

        Raises
        ------
        sim.TeleportError
            When the footprint at ``pose`` leaves the domain or overlaps an obstacle or
            another robot; the message names the pose and what is in the way.
        """
        self._scene.check_free(pose, self.config, ignore=self.index)
        c = self.config
        p.resetBasePositionAndOrientation(
            self.body_id, [pose.x, pose.y, c.body_z_m], yaw_quaternion(pose.yaw),
            physicsClientId=self._client,
        )
        p.resetBaseVelocity(self.body_id, [0, 0, 0], [0, 0, 0], physicsClientId=self._client)
        for j in self._joints:
            p.resetJointState(self.body_id, j, 0.0, 0.0, physicsClientId=self._client)
        self._commanded = False
        self.set_track_speeds(0.0, 0.0)
