# SPDX-License-Identifier: BSD-3-Clause
"""The UR3 model: screw axes S and home pose M (config/ur3.yaml), joint limits, named configurations, camera mount.

Space frame = ``ur3_base_link``; the end-effector frame is the suction cup's tip (its length is included in M).
At home (all joints 0) the arm stands straight up and the cup points along +x of ur3_base_link: the tool frame's
x axis is the approach direction, so "cup pointing down" means tool x = -z of the base.

The report's S (DESIGN.md) places joint 5 (wrist 2) at x = -0.112 m; on a UR3 that axis is on the tool's side
(d4 = 0.112 m), so ``v5 = (8.5233e-5, -1.1222e-1, 0)`` here (axis through x = +0.11222 m). config/ur3.yaml, written
from the URDF, is the source of S and M; the numbers below are used only when that file does not exist.
"""
import dataclasses
import math
import pathlib
from typing import Optional, Tuple

import numpy as np
import yaml

from alandr.arm.kinematics import ScrewChain

DEFAULT_FILE = pathlib.Path(__file__).resolve().parents[3] / 'config' / 'ur3.yaml'

JOINT_NAMES = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
               'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint')

# Screw axes in ur3_base_link, one row per joint: (wx, wy, wz, vx, vy, vz); joint 5's v sign corrected (see above).
DEFAULT_SCREW_AXES = (
    (0.0, 0.0, 1.0, 8.5577e-5, -1.246e-4, 0.0),
    (-1.0, 0.0, 0.0, 0.0, -1.0887e-1, 5.4415e-5),
    (-1.0, 0.0, 0.0, 0.0, -3.5252e-1, 1.3034e-4),
    (-1.0, 0.0, 0.0, 0.0, -5.6577e-1, 8.5248e-5),
    (0.0, 0.0, 1.0, 8.5233e-5, -1.1222e-1, 0.0),
    (-1.0, 0.0, 0.0, 0.0, -6.5112e-1, 8.5187e-5),
)
DEFAULT_M = ((1.0, 0.0, 0.0, 0.22554), (0.0, 1.0, 0.0, 0.0067162), (0.0, 0.0, 1.0, 0.65112), (0.0, 0.0, 0.0, 1.0))

# Camera optical frame (z forward, x right, y down) in the tool (suction_cup) frame, as urdf/alandr.urdf mounts it:
# camera_link 0.07 m along wrist_3_link's x and 0.045 m along its z, the optical frame rpy (-pi/2, 0, -pi/2), so the
# camera looks along the cup's approach axis (optical z = tool x, image x = -tool y, image y = -tool z), 0.0433 m
# behind the cup tip and 0.045 m off its axis. config/ur3.yaml's camera_in_tool (xyz + rotation|rpy) overrides it.
DEFAULT_CAMERA_IN_TOOL = ((0.0, 0.0, 1.0, 0.07 - 0.11332), (-1.0, 0.0, 0.0, -0.006631013),
                          (0.0, -1.0, 0.0, 0.045), (0.0, 0.0, 0.0, 1.0))


@dataclasses.dataclass(frozen=True)
class JointLimits:
    """Practical UR3 limits, rad, rad/s, rad/s^2, joints 1..6 (the hardware allows +-2 pi on every joint).

    Joints 1, 4, 5, 6 get one turn (+-pi): every angle is reachable, cables never wind up, and angles wrap.
    Joint 2 (shoulder lift) stops 0.6 rad below the horizontal on either side, joint 3 (elbow) at +-2.8 rad
    (160 deg) so the forearm does not fold onto the upper arm. Velocities are half the UR3's rated
    180 deg/s (base, shoulder, elbow) and 360 deg/s (wrists); accelerations are gentle for a suction grasp.
    """

    lower: Tuple[float, ...] = (-math.pi, -(math.pi / 2 + 0.6), -2.8, -math.pi, -math.pi, -math.pi)
    upper: Tuple[float, ...] = (math.pi, math.pi / 2 + 0.6, 2.8, math.pi, math.pi, math.pi)
    velocity: Tuple[float, ...] = (math.pi / 2,) * 3 + (math.pi,) * 3
    acceleration: Tuple[float, ...] = (3.0, 3.0, 3.0, 6.0, 6.0, 6.0)

    def __post_init__(self):
        for name in ('lower', 'upper', 'velocity', 'acceleration'):
            values = getattr(self, name)
            if len(values) != 6 or not all(math.isfinite(v) for v in values):
                raise ValueError(f'joint limits: "{name}" must be 6 finite numbers, got {values!r}')
        if not all(lo < hi for lo, hi in zip(self.lower, self.upper)):
            raise ValueError(f'joint limits: lower {self.lower} must be below upper {self.upper}')
        if not all(v > 0 for v in self.velocity + self.acceleration):
            raise ValueError('joint limits: velocity and acceleration limits must be positive')

    @property
    def wraps(self):
        """Per joint: True when the range spans a full turn, so any angle can be wrapped into it."""
        return np.array([hi - lo >= 2 * math.pi - 1e-9 for lo, hi in zip(self.lower, self.upper)])

    def within(self, q, tol=1e-9):
        """True if every joint of q is inside its limits."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= np.asarray(self.lower) - tol) and np.all(q <= np.asarray(self.upper) + tol))


@dataclasses.dataclass(frozen=True)
class UR3Model:
    """The arm's kinematic model; ``chain`` evaluates FK and the space Jacobian."""

    S_list: np.ndarray                 # 6 x 6, columns = joints 1..6, rows = (w, v), in ur3_base_link
    M: np.ndarray                      # 4 x 4, tool (cup tip) pose at home in ur3_base_link
    limits: JointLimits
    camera_in_tool: np.ndarray         # 4 x 4, camera optical frame in the tool frame
    joint_names: Tuple[str, ...] = JOINT_NAMES
    source: str = 'built-in defaults'
    chain: Optional[ScrewChain] = dataclasses.field(default=None, compare=False, repr=False)

    def __post_init__(self):
        if self.chain is None:
            object.__setattr__(self, 'chain', ScrewChain(self.S_list, self.M))

    @property
    def home(self):
        """All joints zero: the report's transit configuration (arm straight up, cup pointing forward)."""
        return np.zeros(6)

    transit = home

    @property
    def release(self):
        """The report's release configuration (Eq. 7): wrist 2 at -pi/2 turns the cup to the robot's right."""
        return np.array([0.0, 0.0, 0.0, 0.0, -math.pi / 2, 0.0])

    def fk(self, q):
        """Tool pose T_base_tool (4 x 4) at joint angles q."""
        return self.chain.fk(q)

    def camera_pose(self, q):
        """Camera optical frame pose in ur3_base_link at joint angles q."""
        return self.chain.fk(q) @ self.camera_in_tool


def _matrix(value, shape, path, key):
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f'{path}: key "{key}" must be a {shape[0]} x {shape[1]} matrix of numbers: {err}') from err
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise ValueError(f'{path}: key "{key}" must be a finite {shape[0]} x {shape[1]} matrix, got {value!r}')
    return array


def _pose(value, path, key):
    """A 4 x 4 matrix, or {xyz: [3], rotation: 3 x 3} / {xyz: [3], rpy: [3]}."""
    if isinstance(value, dict):
        if 'xyz' not in value:
            raise ValueError(f'{path}: key "{key}" needs "xyz"')
        xyz = _matrix([value['xyz']], (1, 3), path, f'{key}.xyz')[0]
        if 'rotation' in value:
            R = _matrix(value['rotation'], (3, 3), path, f'{key}.rotation')
        elif 'rpy' in value:
            r, p, y = _matrix([value['rpy']], (1, 3), path, f'{key}.rpy')[0]
            Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
            Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
            Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
            R = Rz @ Ry @ Rx
        else:
            R = np.eye(3)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = xyz
    else:
        T = _matrix(value, (4, 4), path, key)
    if not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6) or not np.allclose(T[3], [0, 0, 0, 1]):
        raise ValueError(f'{path}: key "{key}" is not a rigid transform: {T.tolist()}')
    return T


def load_ur3(path=DEFAULT_FILE, limits=None):
    """The UR3 model from a YAML file (config/ur3.yaml), or the built-in numbers when ``path`` does not exist.

    Keys: ``screw_axes`` (6 rows [wx, wy, wz, vx, vy, vz], joints 1..6, in ur3_base_link) or ``S`` (the report's
    6 x 6 layout: rows w then v, columns joints); ``M`` (4 x 4) or ``home_pose``; optional ``joints`` (6 names),
    ``camera_in_tool`` (4 x 4 or {xyz, rotation|rpy}) and ``joint_limits`` ({lower, upper, velocity, acceleration}).
    Raises ValueError naming the file and key for anything malformed.

    >>> model = load_ur3('/nonexistent.yaml')
    >>> model.source, (np.round(model.fk(model.home)[:3, 3], 5) + 0.0).tolist()
    ('built-in defaults', [0.22554, 0.00672, 0.65112])
    """
    path = pathlib.Path(path)
    camera = np.array(DEFAULT_CAMERA_IN_TOOL)
    names = JOINT_NAMES
    if not path.exists():
        return UR3Model(np.array(DEFAULT_SCREW_AXES).T.copy(), np.array(DEFAULT_M), limits or JointLimits(), camera)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f'{path}: cannot read UR3 model: {err}') from err
    if not isinstance(data, dict):
        raise ValueError(f'{path}: UR3 model must be a mapping')
    if 'screw_axes' in data:
        S_list = _matrix(data['screw_axes'], (6, 6), path, 'screw_axes').T.copy()
    elif 'S' in data:
        S_list = _matrix(data['S'], (6, 6), path, 'S')
    else:
        raise ValueError(f'{path}: missing key "screw_axes"')
    M_key = 'M' if 'M' in data else 'home_pose'
    if M_key not in data:
        raise ValueError(f'{path}: missing key "M"')
    M = _pose(data[M_key], path, M_key)
    names_key = 'joint_names' if 'joint_names' in data else 'joints'
    if names_key in data:
        if not isinstance(data[names_key], list) or len(data[names_key]) != 6:
            raise ValueError(f'{path}: key "{names_key}" must list 6 joint names, got {data[names_key]!r}')
        names = tuple(str(n) for n in data[names_key])
    if 'camera_in_tool' in data:
        camera = _pose(data['camera_in_tool'], path, 'camera_in_tool')
    if limits is None:
        limits = JointLimits()
        if 'joint_limits' in data:
            given = data['joint_limits']
            if not isinstance(given, dict):
                raise ValueError(f'{path}: key "joint_limits" must be a mapping')
            try:
                limits = JointLimits(**{k: tuple(float(v) for v in given.get(k, getattr(limits, k)))
                                        for k in ('lower', 'upper', 'velocity', 'acceleration')})
            except (TypeError, ValueError) as err:
                raise ValueError(f'{path}: key "joint_limits": {err}') from err
    try:
        return UR3Model(S_list, M, limits, camera, names, source=str(path))
    except ValueError as err:
        raise ValueError(f'{path}: {err}') from err
