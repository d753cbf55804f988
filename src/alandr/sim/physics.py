# SPDX-License-Identifier: BSD-3-Clause
"""ODE rigid-body world (python3-pyode) with the Pioneer P3-DX, the room's static geometry and the block.

Robot (geometry from config/robot.yaml): a chassis box body; two wheel bodies on hinge joints about the body y axis
driven by velocity motors (ParamVel) with a torque limit (ParamFMax); a caster ball fixed under the chassis with
near-zero friction (it also bumps into low things, such as the block, that pass under the 0.07 m chassis).
Each wheel has two geoms: a sphere of the wheel radius that touches only the floor (a stable rolling contact; its
radius is the rolling radius) and a cylinder of the wheel's width that touches walls, obstacles and the block.
Walls, obstacles and the table are static geoms (no body) in a quadtree space; the block is a dynamic box.

Which geoms may touch is decided by ODE category/collide bits, so the Python collision callback only runs for real
pairs. Contacts between the robot (chassis, wheel cylinders, caster) and anything but the floor are counted:
``collision_count`` (contact points summed over steps) and ``collision_steps`` (steps with at least one), and the
names of the last touched objects are kept for logs.

Frames: base_link lies on the floor under the axle midpoint (x forward, y left). A positive wheel joint rate drives
that wheel forward.

Example:
    >>> from alandr.robot import load_robot
    >>> from alandr.sim.world import load_world
    >>> p = Physics(load_world('worlds/scene1.yaml'), load_robot())
    >>> p.set_robot_pose(-2.7, -2.0, 0.0)
    >>> p.set_wheel_speeds(2.0, 2.0)
    >>> for _ in range(200):
    ...     p.step()
    >>> round(p.base_pose()[0] + 2.7, 1)  # about 0.37 m in 2 s at 0.195 m/s, minus the spin-up
    0.4
"""
import dataclasses
import math
from typing import Optional

import numpy as np
import ode

FLOOR, STATIC, CHASSIS, WHEEL, TIRE, BLOCK, CASTER = 1, 2, 4, 8, 16, 32, 64
_COLLIDES = {FLOOR: TIRE | CASTER | BLOCK,
             STATIC: CHASSIS | WHEEL | CASTER | BLOCK,
             CHASSIS: STATIC | BLOCK,
             WHEEL: STATIC | BLOCK,
             TIRE: FLOOR,
             CASTER: FLOOR | STATIC | BLOCK,
             BLOCK: FLOOR | STATIC | CHASSIS | WHEEL | CASTER}
_ROBOT = CHASSIS | WHEEL | CASTER


def _fmax_param():
    """The joint parameter index of the motor force limit.

    Debian's python3-pyode exports the parameter numbers of ODE < 0.16 (ParamFMax = 3), but libode 0.16 inserted
    dParamLoVel and dParamHiVel before dParamFMax (now 5): ode.ParamFMax then silently sets dParamLoVel and the motor
    has no torque. Probe which index holds the value.
    """
    world = ode.World()
    joint = ode.HingeJoint(world)
    joint.attach(ode.Body(world), ode.Body(world))
    joint.setParam(ode.ParamFMax, 1.5)
    return ode.ParamFMax if joint.getParam(ode.ParamFMax) == 1.5 else ode.ParamFMax + 2


PARAM_FMAX = _fmax_param()


@dataclasses.dataclass
class PhysicsParams:
    """ODE settings. None for a robot number means: take it from config/robot.yaml."""
    step: float = 0.01                       # s, physics time step
    wheel_radius: Optional[float] = None     # m
    wheel_track: Optional[float] = None      # m
    max_wheel_speed: Optional[float] = None  # rad/s
    max_wheel_torque: float = 3.0            # N m, motor torque limit (ParamFMax)
    wheel_mass: float = 0.5                  # kg
    wheel_friction: float = 1.0              # Coulomb mu, tyre on floor
    caster_friction: float = 0.01
    obstacle_friction: float = 0.4
    block_friction: float = 0.6
    contact_erp: float = 0.5
    contact_cfm: float = 1e-5
    iterations: int = 0                      # quickStep iterations; 0 = exact dWorldStep (accurate, fast here)
    block_sleep_speed: float = 1e-3          # m/s and rad/s: the block at rest below this ...
    block_sleep_steps: int = 20              # ... for this many steps stops being simulated (no contacts) ...
    block_wake_distance: float = 1.0         # m: ... until the robot comes this close or set_block_pose() moves it
    gravity: float = 9.81                    # m/s^2


def _rot_z(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _flat(R):
    return tuple(float(v) for v in np.asarray(R).reshape(9))


def _yaw_of(R):
    """Heading of a rotation matrix given as ODE's row-major 9-tuple."""
    return math.atan2(R[3], R[0])


class Physics:
    """The ODE world. Call set_wheel_speeds() then step(); read base_pose(), wheel_angles(), block_pose()."""

    def __init__(self, world, robot, params=None):
        self.params = params or PhysicsParams()
        p = self.params
        for name in ('step', 'wheel_radius', 'wheel_track', 'max_wheel_speed', 'max_wheel_torque', 'wheel_mass'):
            value = getattr(p, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ValueError(f'physics parameter {name} must be a positive number, got {value!r}')
        self.world_spec = world
        self.robot = robot
        self.wheel_radius = float(p.wheel_radius or robot.wheel_radius)
        self.wheel_track = float(p.wheel_track or robot.wheel_track)
        self.max_wheel_speed = float(p.max_wheel_speed or robot.max_wheel_speed)
        self.time = 0.0
        self.steps = 0
        self.collision_count = 0
        self.collision_steps = 0
        self.last_collision = ()
        self._world = ode.World()
        self._world.setGravity((0.0, 0.0, -p.gravity))
        self._world.setERP(0.2)
        self._world.setCFM(1e-6)
        if p.iterations > 0:
            self._world.setQuickStepNumIterations(p.iterations)
        self._world.setContactSurfaceLayer(0.001)
        self._space = self._static_space(world)
        self._contacts = ode.JointGroup()
        self._info = {}   # geom -> (category, name, friction)
        self._contact_mode = ode.ContactSoftERP | ode.ContactSoftCFM | ode.ContactApprox1
        self._floor = self._geom(ode.GeomPlane(None, (0.0, 0.0, 1.0), 0.0), FLOOR, 'floor')
        self._static = []
        for box in world.static_boxes():
            g = self._geom(ode.GeomBox(self._space, lengths=tuple(box.size)), STATIC, box.name or 'obstacle')
            g.setPosition((box.x, box.y, box.z + box.size[2] / 2.0))
            g.setRotation(_flat(_rot_z(box.yaw)))
            self._static.append(g)
        for cyl in world.static_cylinders():
            g = self._geom(ode.GeomCylinder(self._space, cyl.radius, cyl.height), STATIC, cyl.name or 'cylinder')
            g.setPosition((cyl.x, cyl.y, cyl.z + cyl.height / 2.0))
            self._static.append(g)
        self._build_robot()
        self._build_block()
        self._wheel_cmd = (0.0, 0.0)
        self._hinge_raw = [0.0, 0.0]
        self._wheel_angle = np.zeros(2)   # cumulative (unwrapped) wheel joint angles, rad
        self._wheel_rate = np.zeros(2)
        self._collisions_this_step = 0

    # ----------------------------------------------------------------------------------------------- construction
    QUAD_LEAF = 1.0   # m, about the side of the quadtree's smallest blocks

    @classmethod
    def _static_space(cls, world):
        """The space of the static geometry, which the moving geoms are tested against with collide2: a quadtree over
        the room, whose collide2 descends only into the blocks the geom's box meets (a hash space's collide2 tests
        every geom in the space, so a step's cost would grow with the number of obstacles in the world)."""
        x0, y0, x1, y1 = world.bounds
        half = ((x1 - x0) / 2.0 + world.wall.thickness, (y1 - y0) / 2.0 + world.wall.thickness)
        depth = max(1, min(8, math.ceil(math.log2(2.0 * max(half) / cls.QUAD_LEAF))))
        return ode.QuadTreeSpace(((x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.0), (half[0], half[1], 10.0), depth)

    def _geom(self, geom, category, name):
        """Register a geom: its category bits, what it may touch, and its friction (a pair uses the smaller)."""
        p = self.params
        geom.setCategoryBits(category)
        geom.setCollideBits(_COLLIDES[category])
        mu = {FLOOR: math.inf, STATIC: p.obstacle_friction, CHASSIS: p.obstacle_friction,
              WHEEL: p.obstacle_friction, TIRE: p.wheel_friction, CASTER: p.caster_friction,
              BLOCK: p.block_friction}[category]
        self._info[geom] = (category, name, mu)
        return geom

    def _build_robot(self):
        r, p = self.robot, self.params
        w = self._world
        self._chassis = ode.Body(w)
        m = ode.Mass()
        m.setBoxTotal(r.base_mass, *r.chassis_size)
        self._chassis.setMass(m)
        g = self._geom(ode.GeomBox(None, lengths=tuple(r.chassis_size)), CHASSIS, 'chassis')
        g.setBody(self._chassis)
        self._robot_geoms = [g]
        self._floor_geoms = []
        caster = self._geom(ode.GeomSphere(None, r.caster_radius), CASTER, 'caster')
        caster.setBody(self._chassis)
        (cx, cy), centre = r.caster_position, r.chassis_center
        caster.setOffsetPosition((cx - centre[0], cy - centre[1], r.caster_radius - centre[2]))
        self._robot_geoms.append(caster)
        self._floor_geoms.append(caster)
        # Body offsets in base_link at yaw 0: chassis centre, wheel centres.
        self._offsets = [np.array(r.chassis_center, float)]
        self._wheels, self._hinges = [], []
        for side, y in (('left', self.wheel_track / 2.0), ('right', -self.wheel_track / 2.0)):
            body = ode.Body(w)
            mw = ode.Mass()
            mw.setCylinderTotal(p.wheel_mass, 2, self.wheel_radius, r.wheel_width)
            body.setMass(mw)
            tyre = self._geom(ode.GeomSphere(None, self.wheel_radius), TIRE, f'{side}_tyre')
            tyre.setBody(body)
            rim = self._geom(ode.GeomCylinder(None, self.wheel_radius, r.wheel_width), WHEEL, f'{side}_wheel')
            rim.setBody(body)
            rim.setOffsetRotation(_flat([[1, 0, 0], [0, 0, -1], [0, 1, 0]]))   # cylinder axis (local z) along y
            self._robot_geoms.append(rim)
            self._floor_geoms.append(tyre)
            self._wheels.append(body)
            self._offsets.append(np.array([0.0, y, self.wheel_radius]))
        self._bodies = [self._chassis] + self._wheels
        self._place_robot(0.0, 0.0, 0.0)
        for body, offset in zip(self._wheels, self._offsets[1:]):
            hinge = ode.HingeJoint(w)
            hinge.attach(body, self._chassis)   # ODE hinge rates are body1 relative to body2
            hinge.setAnchor(tuple(offset))
            hinge.setAxis((0.0, 1.0, 0.0))
            hinge.setParam(PARAM_FMAX, p.max_wheel_torque)
            hinge.setParam(ode.ParamVel, 0.0)
            self._hinges.append(hinge)

    def _build_block(self):
        spec = self.world_spec.block
        self._block = ode.Body(self._world)
        m = ode.Mass()
        m.setBoxTotal(spec.mass, spec.size, spec.size, spec.size)
        self._block.setMass(m)
        g = self._geom(ode.GeomBox(None, lengths=(spec.size,) * 3), BLOCK, 'block')
        g.setBody(self._block)
        self._block_geom = g
        self._block_asleep = False
        self._block_held = False
        self._block_still = 0
        self.set_block_pose(self.world_spec.block_region.x[0], self.world_spec.block_region.y[0], 0.0)

    def _place_robot(self, x, y, yaw):
        R = _rot_z(yaw)
        for body, offset in zip(self._bodies, self._offsets):
            body.setPosition(tuple(np.array([x, y, 0.0]) + R @ offset))
            body.setRotation(_flat(R))
            body.setLinearVel((0.0, 0.0, 0.0))
            body.setAngularVel((0.0, 0.0, 0.0))

    # ------------------------------------------------------------------------------------------------ commands
    def set_robot_pose(self, x, y, yaw):
        """Teleport base_link to (x, y, yaw) in world, at rest. Wheel angles stay continuous (no odometry jump)."""
        self._place_robot(x, y, yaw)
        self._hinge_raw = [h.getAngle() for h in self._hinges]
        self._wheel_rate[:] = 0.0

    def reset_collisions(self):
        """Zero the collision counters (a new trial)."""
        self.collision_count = 0
        self.collision_steps = 0
        self.last_collision = ()

    def set_block_pose(self, x, y, yaw, z=None):
        """Put the block at rest at (x, y) with heading yaw; z = height of its centre (default: on the floor)."""
        h = self.world_spec.block.size / 2.0
        if self._block_held:
            self.release_block()
        self._block.setPosition((x, y, h if z is None else z))
        self._block.setRotation(_flat(_rot_z(yaw)))
        self._block.setLinearVel((0.0, 0.0, 0.0))
        self._block.setAngularVel((0.0, 0.0, 0.0))
        self._wake_block()

    def hold_block(self, position, R):
        """Move the block kinematically to (position, R) and keep it out of the dynamics (held by the suction cup)."""
        if not self._block_held:
            self._block_held = True
            self._block_geom.disable()
            self._block.disable()
        self._block.setPosition(tuple(float(v) for v in position))
        self._block.setRotation(_flat(R))
        self._block_still = 0

    def release_block(self, linear_velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0)):
        """Give the held block back to ODE with this velocity (world frame); it falls and settles."""
        if not self._block_held:
            return
        self._block_held = False
        self._block_asleep = True     # so that _wake_block enables geom and body
        self._wake_block()
        self._block.setLinearVel(tuple(float(v) for v in linear_velocity))
        self._block.setAngularVel(tuple(float(v) for v in angular_velocity))

    @property
    def block_held(self):
        return self._block_held

    @property
    def block_asleep(self):
        """True while the resting block is taken out of the simulation (a pure speed-up; see _update_block_sleep)."""
        return self._block_asleep

    def _wake_block(self):
        self._block_still = 0
        if self._block_asleep:
            self._block_asleep = False
            self._block_geom.enable()
            self._block.enable()

    def _update_block_sleep(self):
        """Put the block to sleep after block_sleep_steps at rest far from the robot; wake it when the robot nears.

        A block resting on the floor or the table costs four contact joints per step for nothing. Disabled geoms are
        skipped by ODE's collision test and disabled bodies are not integrated, so sleeping removes that cost.
        """
        p = self.params
        if self._block_held:
            return
        bx, by, _ = self._block.getPosition()
        cx, cy, _ = self._chassis.getPosition()
        near = (bx - cx) ** 2 + (by - cy) ** 2 < p.block_wake_distance ** 2
        if self._block_asleep:
            if near:
                self._wake_block()
            return
        v, w = self._block.getLinearVel(), self._block.getAngularVel()
        still = max(abs(c) for c in v + w) < p.block_sleep_speed
        self._block_still = self._block_still + 1 if still else 0
        if self._block_still >= p.block_sleep_steps and not near:
            self._block_asleep = True
            self._block.setLinearVel((0.0, 0.0, 0.0))
            self._block.setAngularVel((0.0, 0.0, 0.0))
            self._block_geom.disable()
            self._block.disable()

    def set_wheel_speeds(self, left, right):
        """Target wheel joint rates (rad/s), each clamped to +-max_wheel_speed."""
        lim = self.max_wheel_speed
        self._wheel_cmd = (max(-lim, min(lim, float(left))), max(-lim, min(lim, float(right))))
        for hinge, w in zip(self._hinges, self._wheel_cmd):
            hinge.setParam(ode.ParamVel, w)

    def wheel_speeds_for(self, v, omega):
        """Wheel rates (rad/s) for a body twist (v m/s, omega rad/s), scaled down together to max_wheel_speed."""
        r, half = self.wheel_radius, self.wheel_track / 2.0
        left, right = (v - omega * half) / r, (v + omega * half) / r
        peak = max(abs(left), abs(right))
        if peak > self.max_wheel_speed:
            left, right = left * self.max_wheel_speed / peak, right * self.max_wheel_speed / peak
        return left, right

    # ---------------------------------------------------------------------------------------------------- step
    def _near(self, _, g1, g2):
        contacts = ode.collide(g1, g2)
        if not contacts:
            return
        c1, n1, mu1 = self._info[g1]
        c2, n2, mu2 = self._info[g2]
        mu = min(mu1, mu2)
        if (c1 & _ROBOT and c2 & (STATIC | BLOCK)) or (c2 & _ROBOT and c1 & (STATIC | BLOCK)):
            self._collisions_this_step += len(contacts)
            self.last_collision = (n1, n2)
        b1, b2 = g1.getBody(), g2.getBody()
        erp, cfm, mode = self.params.contact_erp, self.params.contact_cfm, self._contact_mode
        for c in contacts:
            c.setMode(mode)
            c.setMu(mu)
            c.setSoftERP(erp)
            c.setSoftCFM(cfm)
            ode.ContactJoint(self._world, self._contacts, c).attach(b1, b2)

    def _collide(self):
        """Contacts of this step. Instead of one space holding everything (whose traversal and Python callbacks
        dominate a step), the moving geoms are tested directly: tyres and caster against the floor, every robot
        geom against the space of static geometry (collide2 only calls back on overlapping boxes), and the block,
        while awake, against the floor, the statics and the robot. The category bits of _COLLIDES still hold."""
        floor, near = self._floor, self._near
        for g in self._floor_geoms:
            near(None, g, floor)
        for g in self._robot_geoms:
            ode.collide2(g, self._space, None, near)
        if not (self._block_asleep or self._block_held):
            block = self._block_geom
            near(None, block, floor)
            ode.collide2(block, self._space, None, near)
            for g in self._robot_geoms:
                ode.collide2(block, g, None, near)

    def step(self):
        """Advance one physics step of params.step seconds."""
        dt = self.params.step
        self._collisions_this_step = 0
        self._update_block_sleep()
        self._collide()
        if self.params.iterations > 0:
            self._world.quickStep(dt)
        else:
            self._world.step(dt)
        self._contacts.empty()
        if self._collisions_this_step:
            self.collision_count += self._collisions_this_step
            self.collision_steps += 1
        for i, hinge in enumerate(self._hinges):
            raw = hinge.getAngle()
            delta = math.remainder(raw - self._hinge_raw[i], 2.0 * math.pi)
            self._hinge_raw[i] = raw
            self._wheel_angle[i] += delta
            self._wheel_rate[i] = delta / dt
        self.time = (self.steps + 1) * dt
        self.steps += 1

    # --------------------------------------------------------------------------------------------------- state
    def base_pose(self):
        """(x, y, yaw) of base_link in world (the chassis pose minus its offset, projected on the floor)."""
        R = self._chassis.getRotation()
        pos = np.array(self._chassis.getPosition())
        Rm = np.array(R).reshape(3, 3)
        base = pos - Rm @ self._offsets[0]
        return float(base[0]), float(base[1]), _yaw_of(R)

    def base_twist(self):
        """(vx, vy, wz) of base_link: linear velocity in world, and the same in base_link, plus yaw rate.

        Returns (v_world (2,), v_body (2,), wz).
        """
        R = np.array(self._chassis.getRotation()).reshape(3, 3)
        base_point = tuple(np.array(self._chassis.getPosition()) - R @ self._offsets[0])
        v = np.array(self._chassis.getPointVel(base_point))
        wz = self._chassis.getAngularVel()[2]
        yaw = math.atan2(R[1, 0], R[0, 0])
        c, s = math.cos(yaw), math.sin(yaw)
        v_body = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1]])
        return v[:2].copy(), v_body, float(wz)

    def wheel_angles(self):
        """Cumulative wheel joint angles (left, right), rad, continuous across teleports."""
        return self._wheel_angle.copy()

    def wheel_rates(self):
        """Wheel joint rates (left, right) over the last step, rad/s."""
        return self._wheel_rate.copy()

    def block_pose(self):
        """Block centre position (3,) and rotation matrix (3, 3) in world."""
        return np.array(self._block.getPosition()), np.array(self._block.getRotation()).reshape(3, 3)

    def chassis_rotation(self):
        return np.array(self._chassis.getRotation()).reshape(3, 3)
