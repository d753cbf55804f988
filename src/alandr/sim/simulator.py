# SPDX-License-Identifier: BSD-3-Clause
"""The simulator's step loop: physics + wheel odometry + lidar + placement, with one seeded Generator.

``Simulator.step()`` advances one physics step: it applies the velocity command (or stops the wheels once the last
command is older than ``cmd_timeout`` sim seconds), runs the ``pre_step_hooks``, steps ODE, integrates odometry from
the wheel joint angles and runs the ``post_step_hooks``. Hooks are callables ``hook(sim, dt)``; an arm servo model
(writing ``sim.arm_positions``) or a camera renderer (reading poses) plugs in there without touching physics.py.
Outputs fall due on whole steps (``scan_due()``, ``odom_due()``), so runs are repeatable.

All randomness (placement, lidar noise, odometry noise) comes from ``sim.rng``, a numpy Generator re-created from the
seed by ``reset(seed)``: the same seed and the same commands give the same run.

Example:
    >>> from alandr.robot import load_robot
    >>> from alandr.sim.world import load_world
    >>> sim = Simulator(load_world('worlds/scene1.yaml'), load_robot(), SimParams(seed=3))
    >>> sim.command(0.2, 0.0)
    True
    >>> for _ in range(100):
    ...     sim.step()
    >>> round(float(sim.time), 6), bool(sim.odometry.pose[0] > 0.1)
    (1.0, True)
"""
import dataclasses
import math
from typing import Optional

import numpy as np

from alandr.arm.ur3 import load_ur3
from alandr.sim.arm import ArmServos, ServoParams
from alandr.sim.camera import CameraParams, CameraRenderer, block_faces, box_top
from alandr.sim.lidar import LidarParams, RayCaster, add_range_noise
from alandr.sim.odometry import DiffDriveOdometry
from alandr.sim.physics import Physics, PhysicsParams
from alandr.sim.placement import PlacementParams, place, robot_clearance, robot_pose_problem
from alandr.sim.suction import SuctionCup, SuctionParams
from alandr.sim.world import PACKAGE, Box
WHEEL_JOINTS = ('left_wheel_joint', 'right_wheel_joint')
ARM_JOINTS = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint', 'wrist_2_joint',
              'wrist_3_joint')


@dataclasses.dataclass
class SimParams:
    """Every simulator setting with its default (the node's ~params use the flat names of FLAT_PARAMS)."""
    world: str = str(PACKAGE / 'worlds' / 'scene1.yaml')
    seed: int = 0
    rate: float = 1.0               # real-time factor to keep; 0 = as fast as possible
    duration: float = 0.0           # s of sim time after which the node exits 0; 0 = forever
    odom_rate: float = 25.0         # Hz of sim time: /odom, tf, /ground_truth, suction/state
    joint_state_rate: float = 10.0  # Hz of sim time: /joint_states (robot_state_publisher's tf of the arm)
    clock_rate: float = 25.0        # Hz of sim time: /clock (also on every step that publishes anything)
    odom_noise: float = 0.0         # relative std of each wheel angle increment (on top of real slip)
    cmd_timeout: float = 0.5        # s of sim time without /cmd_vel after which the wheels stop
    start_x: Optional[float] = None     # m, world; None = draw from robot_start with the seed
    start_y: Optional[float] = None
    start_yaw: Optional[float] = None   # rad
    rtf_log_period: float = 10.0    # s of sim time between real-time-factor log lines
    physics: PhysicsParams = dataclasses.field(default_factory=PhysicsParams)
    lidar: LidarParams = dataclasses.field(default_factory=LidarParams)
    placement: PlacementParams = dataclasses.field(default_factory=PlacementParams)
    camera: CameraParams = dataclasses.field(default_factory=CameraParams)
    servo: ServoParams = dataclasses.field(default_factory=ServoParams)
    suction: SuctionParams = dataclasses.field(default_factory=SuctionParams)


# flat ROS parameter name -> (sub-dataclass or None, field)
FLAT_PARAMS = {name: (None, name) for name in
               ('world', 'seed', 'rate', 'duration', 'odom_rate', 'joint_state_rate', 'clock_rate', 'odom_noise',
                'cmd_timeout', 'start_x', 'start_y', 'start_yaw', 'rtf_log_period')}
FLAT_PARAMS.update({
    'physics_step': ('physics', 'step'), 'wheel_radius': ('physics', 'wheel_radius'),
    'wheel_track': ('physics', 'wheel_track'), 'max_wheel_speed': ('physics', 'max_wheel_speed'),
    'max_wheel_torque': ('physics', 'max_wheel_torque'), 'wheel_friction': ('physics', 'wheel_friction'),
    'lidar_rate': ('lidar', 'rate_hz'), 'lidar_noise': ('lidar', 'noise_std'),
    'placement_margin': ('placement', 'margin'),
    'camera_rate': ('camera', 'rate_hz'), 'camera_width': ('camera', 'width'), 'camera_height': ('camera', 'height'),
    'camera_hfov': ('camera', 'horizontal_fov_rad'), 'camera_noise': ('camera', 'noise_std'),
    'arm_kp': ('servo', 'kp'), 'suction_range': ('suction', 'range_m')})


def params_from(get, base=None):
    """SimParams with each flat parameter read through ``get(name, default)`` (e.g. a rospy.get_param wrapper).

    Values are converted to the default's type; a bad value raises ValueError naming the parameter.
    """
    params = base or SimParams()
    for name, (group, field) in FLAT_PARAMS.items():
        target = getattr(params, group) if group else params
        default = getattr(target, field)
        value = get(name, default)
        if value is None or value == '':
            value = default
        elif not isinstance(default, str):
            try:
                value = int(value) if isinstance(default, int) and not isinstance(default, bool) else float(value)
            except (TypeError, ValueError):
                raise ValueError(f'parameter ~{name}: expected a number, got {value!r}') from None
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f'parameter ~{name}: expected a finite number, got {value!r}')
        setattr(target, field, value)
    if not 0 < params.physics.step <= 0.05:
        # the wheel angle unwrapping needs < pi rad per step; ODE contacts get soft well before that
        raise ValueError(f'parameter ~physics_step: expected 0 < step <= 0.05 s, got {params.physics.step}')
    if params.camera.rate_hz <= 0 or params.servo.kp <= 0:
        raise ValueError('parameters ~camera_rate and ~arm_kp must be > 0')
    if min(params.lidar.rate_hz, params.odom_rate, params.joint_state_rate, params.clock_rate) <= 0 or params.rate < 0:
        raise ValueError('parameters ~lidar_rate, ~odom_rate, ~joint_state_rate and ~clock_rate must be > 0 and '
                         '~rate >= 0')
    return params


def _every(rate_hz, dt):
    return max(1, int(round(1.0 / (rate_hz * dt))))


class Simulator:
    """The whole simulated robot in its world; ROS-free. See the module docstring."""

    def __init__(self, world, robot, params=None):
        self.params = params or SimParams()
        self.world = world
        self.robot = robot
        self.physics = Physics(world, robot, self.params.physics)
        self.dt = self.params.physics.step
        self.lidar = RayCaster.for_world(world, robot.laser_pose[2], self.params.lidar)
        self.odometry = DiffDriveOdometry(self.physics.wheel_radius, self.physics.wheel_track, self.params.odom_noise)
        self.scan_every = _every(self.params.lidar.rate_hz, self.dt)
        self.odom_every = _every(self.params.odom_rate, self.dt)
        self.joint_state_every = _every(self.params.joint_state_rate, self.dt)
        self.clock_every = _every(self.params.clock_rate, self.dt)
        self.camera_every = _every(self.params.camera.rate_hz, self.dt)
        self.ur3 = load_ur3()
        self.params.servo.limits = self.ur3.limits
        self.servos = ArmServos(self.params.servo)
        self.suction = SuctionCup(world.block.size, self.params.suction)
        self.camera = CameraRenderer(self.params.camera)
        x, y, z, yaw = robot.ur3_base_pose
        self.T_base_ur3 = np.array([[math.cos(yaw), -math.sin(yaw), 0.0, x], [math.sin(yaw), math.cos(yaw), 0.0, y],
                                    [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])
        self.arm_positions = self.servos.positions.copy()    # rad, the servos' joint angles
        self.arm_velocities = np.zeros(len(ARM_JOINTS))
        self._static_polygons = self._scene_polygons()
        self.pre_step_hooks = []
        self.post_step_hooks = []
        self.start_pose = None
        self.block_start = None
        self._cmd = (0.0, 0.0)
        self._cmd_time = -math.inf
        self.reset(self.params.seed, self._given_start())

    def _given_start(self):
        p = self.params
        if p.start_x is None and p.start_y is None and p.start_yaw is None:
            return None
        if p.start_x is None or p.start_y is None:
            raise ValueError('parameters ~start_x and ~start_y must be given together')
        pose = (float(p.start_x), float(p.start_y), float(p.start_yaw or 0.0))
        problem = robot_pose_problem(self.world, pose, self.robot.footprint)
        if problem:
            raise ValueError(f'parameters ~start_x, ~start_y, ~start_yaw: start {problem}')
        return pose

    # -------------------------------------------------------------------------------------------------- control
    @property
    def time(self):
        """Sim time (s) since construction; monotonic, also across reset()."""
        return self.physics.time

    @property
    def rng(self):
        return self._rng

    def reset(self, seed, robot_pose=None):
        """Re-seed, place the robot (at robot_pose, else drawn) and the block, zero odometry, command and collisions.

        Returns (robot_pose, block_pose) as (x, y, yaw) tuples in world. A robot_pose outside the room or overlapping
        an obstacle raises ValueError (robot_pose_problem's message) and changes nothing.
        """
        self._check_pose(robot_pose)
        self._rng = np.random.default_rng(int(seed))
        self.odometry.rng = self._rng
        robot_pose, block_pose = place(self.world, self._rng, self.robot.footprint, self.params.placement, robot_pose)
        self.physics.set_robot_pose(*robot_pose)
        self.suction.drop()
        self.physics.set_block_pose(*block_pose)
        self.physics.set_wheel_speeds(0.0, 0.0)
        self.odometry.reset()
        self.physics.reset_collisions()
        self._cmd, self._cmd_time = (0.0, 0.0), -math.inf
        self.start_pose, self.block_start = tuple(robot_pose), tuple(block_pose)
        return self.start_pose, self.block_start

    def start_clearance(self):
        """Distance (m) from the start footprint to the nearest obstacle (for a warning on a given start pose)."""
        return robot_clearance(self.world, self.start_pose, self.robot.footprint)

    def set_robot_pose(self, x, y, yaw):
        """Teleport the robot (kidnapping); odometry keeps integrating as if nothing happened.

        Raises ValueError (and leaves the robot where it was) when the pose is outside the room or the footprint would
        overlap or touch an obstacle (robot_pose_problem's message).
        """
        self._check_pose((x, y, yaw))
        self.physics.set_robot_pose(x, y, yaw)
        self.physics.set_wheel_speeds(0.0, 0.0)
        self._cmd, self._cmd_time = (0.0, 0.0), -math.inf

    def _check_pose(self, pose):
        problem = None if pose is None else robot_pose_problem(self.world, pose, self.robot.footprint)
        if problem:
            raise ValueError(problem)

    def command(self, v, omega):
        """Set the body velocity command (m/s, rad/s) at the current sim time. Non-finite input: ignored, False."""
        if not (math.isfinite(v) and math.isfinite(omega)):
            return False
        self._cmd, self._cmd_time = (float(v), float(omega)), self.time
        return True

    def step(self):
        """Advance one physics step (dt = params.physics.step)."""
        if self.time - self._cmd_time > self.params.cmd_timeout + 1e-9:
            self._cmd = (0.0, 0.0)
        self.physics.set_wheel_speeds(*self.physics.wheel_speeds_for(*self._cmd))
        self._step_arm()
        for hook in self.pre_step_hooks:
            hook(self, self.dt)
        before = self.physics.wheel_angles()
        self.physics.step()
        d = self.physics.wheel_angles() - before
        self.odometry.update(float(d[0]), float(d[1]), self.dt)
        for hook in self.post_step_hooks:
            hook(self, self.dt)

    def _step_arm(self):
        """Servos to the next step's joint angles, then the suction cup (hold the block at the new cup pose)."""
        if self.servos.step(self.time + self.dt, self.dt):
            self.arm_positions = self.servos.positions.copy()
            self.arm_velocities = self.servos.velocities.copy()
        if not (self.suction.enabled or self.suction.held):
            return
        pos, R = self.physics.block_pose()
        action, value = self.suction.update(self.time + self.dt, self.tool_pose(), pos, R)
        if action == 'hold':
            self.physics.hold_block(value[:3, 3], value[:3, :3])
        elif action == 'release':
            self.physics.release_block(*value)

    # ------------------------------------------------------------------------------------------------------ arm
    def command_arm(self, times_s, positions, joint_names=ARM_JOINTS, start_time=None):
        """Follow a joint trajectory (see alandr.sim.arm.ArmServos.command); start_time None = now."""
        self.servos.command(times_s, positions, self.time if start_time is None else start_time, tuple(joint_names))

    def set_suction(self, on):
        self.suction.enable(on)

    def T_world_base(self):
        x, y, yaw = self.physics.base_pose()
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])

    def tool_pose(self):
        """4 x 4 pose of the suction cup tip (tool frame, x = approach) in world."""
        return self.T_world_base() @ self.T_base_ur3 @ self.ur3.fk(self.arm_positions)

    def camera_pose(self):
        """4 x 4 pose of camera_optical_frame in world."""
        return self.T_world_base() @ self.T_base_ur3 @ self.ur3.camera_pose(self.arm_positions)

    def set_block_pose(self, x, y, yaw, z=None):
        """Put the block at rest (releasing it from the cup if held); z None = on the floor."""
        if not all(math.isfinite(v) for v in (x, y, yaw) + (() if z is None else (z,))):
            raise ValueError(f'block pose ({x}, {y}, {z}, {yaw}) is not finite')
        self.suction.drop()
        self.physics.set_block_pose(x, y, yaw, z)

    # --------------------------------------------------------------------------------------------------- camera
    def _scene_polygons(self):
        cp = self.params.camera
        polygons = []
        for box in self.world.static_boxes():
            colour = cp.table_bgr if box.name == 'table' else cp.obstacle_bgr
            polygons.append((box_top(box.x, box.y, box.yaw, box.size[0], box.size[1], box.top), colour))
        for cyl in self.world.static_cylinders():
            a = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
            ring = np.column_stack([cyl.x + cyl.radius * np.cos(a), cyl.y + cyl.radius * np.sin(a),
                                    np.full(16, cyl.top)])
            polygons.append((ring, cp.obstacle_bgr))
        return polygons

    def camera_due(self):
        return self.physics.steps % self.camera_every == 0

    def render_camera(self, noise=True):
        """BGR image of the wrist camera now (see alandr.sim.camera); noise from sim.rng."""
        T = self.camera_pose()
        pos, R = self.physics.block_pose()
        r, g, b = self.world.block.color
        faces = block_faces(pos, R, self.world.block.size, (b, g, r), T[:3, 3], self.params.camera.side_shade)
        saved = self.camera.params.noise_std
        if not noise:
            self.camera.params.noise_std = 0.0
        try:
            return self.camera.render(T, self._static_polygons + faces, self._rng)
        finally:
            self.camera.params.noise_std = saved

    def scan_due(self):
        return self.physics.steps % self.scan_every == 0

    def odom_due(self):
        return self.physics.steps % self.odom_every == 0

    def joint_state_due(self):
        return self.physics.steps % self.joint_state_every == 0

    def clock_due(self):
        return self.physics.steps % self.clock_every == 0

    # ---------------------------------------------------------------------------------------------------- sensors
    def laser_pose(self):
        """(x, y, yaw) of the laser frame in world."""
        x, y, yaw = self.physics.base_pose()
        lx, ly, _, lyaw = self.robot.laser_pose
        c, s = math.cos(yaw), math.sin(yaw)
        return x + c * lx - s * ly, y + s * lx + c * ly, yaw + lyaw

    def block_box(self):
        """The block as an axis-bounded Box (floor-plan square at its heading, z from its lowest to highest point)."""
        pos, R = self.physics.block_pose()
        h = self.world.block.size / 2.0
        half_z = h * float(np.abs(R[2, :]).sum())
        return Box(float(pos[0]), float(pos[1]), math.atan2(R[1, 0], R[0, 0]),
                   (self.world.block.size, self.world.block.size, 2 * half_z), z=float(pos[2]) - half_z, name='block')

    def scan(self, noise=True):
        """One scan (N,) from the current laser pose: exact ray cast plus Gaussian noise from sim.rng."""
        ranges = self.lidar.cast(*self.laser_pose(), dynamic_boxes=[self.block_box()])
        if noise:
            lp = self.params.lidar
            ranges = add_range_noise(ranges, self._rng, lp.noise_std, lp.range_min, lp.range_max)
        return ranges

    def ground_truth(self):
        """((x, y, yaw) of base_link in world, (vx, vy) in base_link, wz)."""
        _, v_body, wz = self.physics.base_twist()
        return self.physics.base_pose(), v_body, wz

    def joint_state(self):
        """(names, positions, velocities) of the wheel and UR3 joints."""
        names = WHEEL_JOINTS + ARM_JOINTS
        positions = np.concatenate([self.physics.wheel_angles(), self.arm_positions])
        velocities = np.concatenate([self.physics.wheel_rates(), self.arm_velocities])
        return names, positions, velocities

    def block_pose(self):
        """Block centre (3,) and quaternion (x, y, z, w) in world."""
        pos, R = self.physics.block_pose()
        return pos, rotation_to_quaternion(R)


def rotation_to_quaternion(R):
    """Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method)."""
    m = np.asarray(R, float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    return np.array(q)
