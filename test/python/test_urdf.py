# SPDX-License-Identifier: BSD-3-Clause
"""urdf/alandr.urdf: every link and joint exists, base numbers equal config/robot.yaml, and the UR3 chain composed
from the URDF equals product-of-exponentials forward kinematics with config/ur3.yaml's screws (within 1e-9)."""
import math
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml

from alandr.robot import load_robot

TOP = pathlib.Path(__file__).resolve().parents[2]
URDF = ET.parse(TOP / 'urdf' / 'alandr.urdf').getroot()
UR3 = yaml.safe_load((TOP / 'config' / 'ur3.yaml').read_text())
ROBOT = load_robot()
LINKS = ['base_link', 'chassis', 'left_wheel', 'right_wheel', 'caster', 'laser', 'ur3_base_link', 'shoulder_link',
         'upper_arm_link', 'forearm_link', 'wrist_1_link', 'wrist_2_link', 'wrist_3_link', 'tool0', 'suction_cup',
         'camera_link', 'camera_optical_frame']
ARM_JOINTS = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint', 'wrist_2_joint',
              'wrist_3_joint']


def floats(text, default='0 0 0'):
    return np.array([float(v) for v in (text if text is not None else default).split()])


def joints():
    out = {}
    for j in URDF.findall('joint'):
        origin = j.find('origin')
        axis = j.find('axis')
        out[j.get('name')] = {
            'type': j.get('type'), 'parent': j.find('parent').get('link'), 'child': j.find('child').get('link'),
            'xyz': floats(origin.get('xyz') if origin is not None else None),
            'rpy': floats(origin.get('rpy') if origin is not None else None),
            'axis': floats(axis.get('xyz') if axis is not None else None, '1 0 0')}
    return out


JOINTS = joints()


def rpy_matrix(r, p, y):
    """URDF fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def axis_angle(axis, theta):
    """Rodrigues' formula (Modern Robotics eq. 3.51)."""
    K = skew(np.asarray(axis, float) / np.linalg.norm(axis))
    return np.eye(3) + math.sin(theta) * K + (1 - math.cos(theta)) * K @ K


def transform(R=np.eye(3), p=np.zeros(3)):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def twist_exp(S, theta):
    """e^([S] theta) for a screw S = (w, v) with |w| = 1 (Modern Robotics eq. 3.88), closed form."""
    w, v = np.asarray(S[:3], float), np.asarray(S[3:], float)
    W = skew(w)
    R = np.eye(3) + math.sin(theta) * W + (1 - math.cos(theta)) * W @ W
    p = (np.eye(3) * theta + (1 - math.cos(theta)) * W + (theta - math.sin(theta)) * W @ W) @ v
    return transform(R, p)


def poe(theta):
    """T(ur3_base_link -> suction_cup) = e^[S1]t1 ... e^[S6]t6 M (Modern Robotics eq. 4.14, FKinSpace)."""
    T = np.eye(4)
    for S, t in zip(UR3['screw_axes'], theta):
        T = T @ twist_exp(S, t)
    return T @ np.array(UR3['M'], float)


def chain(base, tip, positions):
    """T(base -> tip) composed from the URDF joints, revolute joints at positions[name]."""
    by_child = {j['child']: (name, j) for name, j in JOINTS.items()}
    path = []
    link = tip
    while link != base:
        name, j = by_child[link]
        path.append((name, j))
        link = j['parent']
    T = np.eye(4)
    for name, j in reversed(path):
        T = T @ transform(rpy_matrix(*j['rpy']), j['xyz'])
        if j['type'] in ('revolute', 'continuous'):
            T = T @ transform(axis_angle(j['axis'], positions.get(name, 0.0)))
    return T


def test_every_link_and_joint_exists():
    names = {link.get('name') for link in URDF.findall('link')}
    assert set(LINKS) <= names, set(LINKS) - names
    for name in ['left_wheel_joint', 'right_wheel_joint', 'laser_joint', 'ur3_base_joint'] + ARM_JOINTS:
        assert name in JOINTS, name
    assert JOINTS['left_wheel_joint']['type'] == JOINTS['right_wheel_joint']['type'] == 'continuous'
    assert all(JOINTS[n]['type'] == 'revolute' for n in ARM_JOINTS)
    for name in ('laser_joint', 'ur3_base_joint', 'suction_cup_joint', 'camera_joint', 'camera_optical_joint'):
        assert JOINTS[name]['type'] == 'fixed', name


def test_ur3_chain_equals_product_of_exponentials_at_100_random_configurations():
    rng = np.random.default_rng(2024)
    assert chain('ur3_base_link', 'suction_cup', {}) == pytest.approx(np.array(UR3['M']), abs=1e-12)
    for _ in range(100):
        theta = rng.uniform(-math.pi, math.pi, 6)
        urdf = chain('ur3_base_link', 'suction_cup', dict(zip(ARM_JOINTS, theta)))
        assert np.abs(urdf - poe(theta)).max() < 1e-9, theta


def test_arm_joints_are_screw_axes_through_their_origins():
    """At zero every UR3 link frame has identity rotation; joint i's origin q_i satisfies v_i = -w_i x q_i."""
    q = np.zeros(3)
    for name, S in zip(ARM_JOINTS, UR3['screw_axes']):
        j = JOINTS[name]
        assert np.array_equal(j['rpy'], np.zeros(3)), name
        q = q + j['xyz']
        assert j['axis'] == pytest.approx(S[:3], abs=0), name
        assert -np.cross(S[:3], q) == pytest.approx(S[3:], abs=1e-12), name
    assert UR3['screw_axes'][4][4] < 0, 'v5 uses the corrected sign: the wrist-2 axis on the tool side (x > 0)'


def test_base_geometry_equals_robot_yaml():
    r, t = ROBOT.wheel_radius, ROBOT.wheel_track
    assert JOINTS['left_wheel_joint']['xyz'] == pytest.approx([0.0, t / 2, r], abs=1e-12)
    assert JOINTS['right_wheel_joint']['xyz'] == pytest.approx([0.0, -t / 2, r], abs=1e-12)
    assert JOINTS['left_wheel_joint']['axis'] == pytest.approx([0, 1, 0])
    for side in ('left_wheel', 'right_wheel'):
        cyl = URDF.find(f"link[@name='{side}']/collision/geometry/cylinder")
        assert float(cyl.get('radius')) == pytest.approx(r, abs=1e-12)
        assert float(cyl.get('length')) == pytest.approx(ROBOT.wheel_width, abs=1e-12)
    lx, ly, lz, lyaw = ROBOT.laser_pose
    assert JOINTS['laser_joint']['parent'] == 'base_link'
    assert JOINTS['laser_joint']['xyz'] == pytest.approx([lx, ly, lz], abs=1e-12)
    assert JOINTS['laser_joint']['rpy'] == pytest.approx([0, 0, lyaw], abs=1e-12)
    ux, uy, uz, uyaw = ROBOT.ur3_base_pose
    assert JOINTS['ur3_base_joint']['parent'] == 'base_link'
    assert JOINTS['ur3_base_joint']['xyz'] == pytest.approx([ux, uy, uz], abs=1e-12)
    assert JOINTS['ur3_base_joint']['rpy'] == pytest.approx([0, 0, uyaw], abs=1e-12)
    assert JOINTS['chassis_joint']['xyz'] == pytest.approx(ROBOT.chassis_center, abs=1e-12)
    box = URDF.find("link[@name='chassis']/collision/geometry/box")
    assert floats(box.get('size')) == pytest.approx(ROBOT.chassis_size, abs=1e-12)
    cx, cy = ROBOT.caster_position
    assert JOINTS['caster_joint']['xyz'] == pytest.approx([cx, cy, ROBOT.caster_radius], abs=1e-12)


def test_camera_looks_along_the_suction_cup_approach_direction():
    theta = dict(zip(ARM_JOINTS, [0.3, -0.5, 0.8, 0.2, -1.0, 0.4]))
    cup = chain('ur3_base_link', 'suction_cup', theta)
    cam = chain('ur3_base_link', 'camera_optical_frame', theta)
    assert cam[:3, 2] == pytest.approx(cup[:3, 0], abs=1e-12)     # optical z = approach (+x of the cup)
    assert cam[:3, 1] == pytest.approx(-cup[:3, 2], abs=1e-12)    # optical y down when the cup's z is up
    assert cam[:3, 0] == pytest.approx(-cup[:3, 1], abs=1e-12)    # optical x right


def test_every_link_with_geometry_has_an_inertial():
    for link in URDF.findall('link'):
        if link.find('visual') is not None:
            mass = link.find('inertial/mass')
            assert mass is not None and float(mass.get('value')) > 0, link.get('name')


def test_camera_in_tool_of_ur3_yaml_equals_the_urdf_mount():
    cup = chain('ur3_base_link', 'suction_cup', {})
    cam = chain('ur3_base_link', 'camera_optical_frame', {})
    assert np.abs(np.linalg.inv(cup) @ cam - np.array(UR3['camera_in_tool'])).max() < 1e-9
