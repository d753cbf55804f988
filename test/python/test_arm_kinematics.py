# SPDX-License-Identifier: BSD-3-Clause
"""Screw-axis kinematics (alandr.arm.kinematics) and the UR3 model (alandr.arm.ur3)."""
import doctest
import math

import numpy as np
import pytest

from alandr.arm import kinematics as kin
from alandr.arm import ur3 as ur3_module
from alandr.arm.ur3 import DEFAULT_M, DEFAULT_SCREW_AXES, JointLimits, load_ur3

UR3 = load_ur3()


def _random_rotation(rng):
    w = rng.normal(size=3)
    return kin.exp_twist(np.concatenate([w / np.linalg.norm(w), np.zeros(3)]), rng.uniform(0, math.pi))[:3, :3]


def test_docstring_examples():
    """Every worked example in the docstrings (MR's own numbers) holds."""
    for module in (kin, ur3_module):
        failures, tried = doctest.testmod(module)
        assert tried > 0 and failures == 0, f'{module.__name__}: {failures} of {tried} examples failed'


def test_fk_at_zero_is_M():
    np.testing.assert_allclose(kin.fk_space(UR3.M, UR3.S_list, np.zeros(6)), UR3.M, atol=1e-15)
    np.testing.assert_allclose(UR3.fk(np.zeros(6)), UR3.M, atol=1e-15)
    np.testing.assert_allclose(UR3.M[:3, 3], [0.22554, 0.0067162, 0.65112], atol=1e-12)


def test_exp_log_round_trip_including_near_pi():
    rng = np.random.default_rng(1)
    for angle in list(rng.uniform(0, math.pi, 200)) + [0.0, 1e-7, 1e-3, math.pi - 1e-3, math.pi - 1e-6, math.pi]:
        w = rng.normal(size=3)
        w /= np.linalg.norm(w)
        V = np.concatenate([w, rng.normal(size=3)])
        T = kin.exp_twist(V, angle)
        back = kin.exp_twist(kin.log_transform(T))
        np.testing.assert_allclose(back, T, atol=1e-9, err_msg=f'angle {angle}')
        assert abs(np.linalg.norm(kin.log_rotation(T[:3, :3])) - angle) < 1e-6
    pure = kin.exp_twist([0, 0, 0, 1, 2, 3], 0.5)
    np.testing.assert_allclose(pure[:3, 3], [0.5, 1.0, 1.5])
    np.testing.assert_allclose(kin.log_transform(pure), [0, 0, 0, 0.5, 1.0, 1.5], atol=1e-15)


def test_exp_matches_matrix_series():
    from scipy.linalg import expm
    rng = np.random.default_rng(2)
    for _ in range(50):
        w = rng.normal(size=3)
        V = np.concatenate([w / np.linalg.norm(w), rng.normal(size=3)])
        theta = rng.uniform(-4, 4)
        se3 = np.zeros((4, 4))
        se3[:3, :3] = kin.vec_to_so3(V[:3])
        se3[:3, 3] = V[3:]
        np.testing.assert_allclose(kin.exp_twist(V, theta), expm(se3 * theta), atol=1e-10)


def test_space_and_body_forms_agree_and_screw_chain_matches():
    B_list = kin.body_screws(UR3.M, UR3.S_list)
    rng = np.random.default_rng(3)
    for _ in range(100):
        q = rng.uniform(-math.pi, math.pi, 6)
        T = kin.fk_space(UR3.M, UR3.S_list, q)
        np.testing.assert_allclose(kin.fk_body(UR3.M, B_list, q), T, atol=1e-12)
        T_fast, J_fast = UR3.chain.fk_jacobian(q)
        np.testing.assert_allclose(T_fast, T, atol=1e-12)
        np.testing.assert_allclose(UR3.chain.fk(q), T, atol=1e-12)
        J_s = kin.jacobian_space(UR3.S_list, q)
        np.testing.assert_allclose(J_fast, J_s, atol=1e-12)
        # MR Eq. 5.22: J_b = [Ad_{T_bs}] J_s
        np.testing.assert_allclose(kin.jacobian_body(B_list, q), kin.adjoint(kin.trans_inv(T)) @ J_s, atol=1e-12)


@pytest.mark.parametrize('frame', ['space', 'body'])
def test_jacobians_equal_finite_differences(frame):
    """Column i of J_s is [dT/dq_i T^-1], of J_b [T^-1 dT/dq_i] (central differences, random configurations)."""
    B_list = kin.body_screws(UR3.M, UR3.S_list)
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(50):
        q = rng.uniform(-math.pi, math.pi, 6)
        T_inv = kin.trans_inv(kin.fk_space(UR3.M, UR3.S_list, q))
        J = kin.jacobian_space(UR3.S_list, q) if frame == 'space' else kin.jacobian_body(B_list, q)
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            dT = (kin.fk_space(UR3.M, UR3.S_list, q + dq) - kin.fk_space(UR3.M, UR3.S_list, q - dq)) / (2 * h)
            twist = dT @ T_inv if frame == 'space' else T_inv @ dT
            column = np.array([twist[2, 1], twist[0, 2], twist[1, 0], twist[0, 3], twist[1, 3], twist[2, 3]])
            np.testing.assert_allclose(J[:, i], column, atol=1e-7, err_msg=f'{frame} column {i} at q={q}')


def test_joint5_axis_is_on_the_tool_side():
    """Wrist 2 turns the cup about a vertical axis at x = +0.11222 m, between the base axis and the cup tip."""
    w5, v5 = UR3.S_list[:3, 4], UR3.S_list[3:, 4]
    axis_point = np.cross(w5, v5)
    assert np.allclose(w5, [0, 0, 1])
    assert axis_point[0] == pytest.approx(0.11222, abs=1e-6)
    assert 0.0 < axis_point[0] < UR3.M[0, 3], 'wrist-2 axis must lie between the base axis and the tool'
    home_radius = np.hypot(*(UR3.M[:2, 3] - axis_point[:2]))
    for q5 in np.linspace(-math.pi, math.pi, 13):
        p = UR3.fk([0, 0, 0, 0, q5, 0])[:3, 3]
        assert np.hypot(*(p[:2] - axis_point[:2])) == pytest.approx(home_radius, abs=1e-9)
        assert p[2] == pytest.approx(UR3.M[2, 3], abs=1e-9)
    # the report's sign would swing the cup on a 0.34 m circle about x = -0.112: not a UR3 wrist
    assert home_radius == pytest.approx(0.1135, abs=1e-3)


def test_release_configuration_turns_the_cup_to_the_right():
    T = UR3.fk(UR3.release)
    np.testing.assert_allclose(T[:3, 0], [0, -1, 0], atol=1e-9)     # approach axis along -y: the robot's right
    np.testing.assert_allclose(UR3.fk(UR3.transit), UR3.M, atol=1e-15)


def test_model_reads_yaml_in_both_layouts(tmp_path):
    rows = np.array(DEFAULT_SCREW_AXES)
    rows[1, 4] = -0.2                       # a recognisable change
    a = tmp_path / 'a.yaml'
    a.write_text('screw_axes: %s\nM: %s\njoint_names: [a, b, c, d, e, f]\n'
                 'camera_in_tool: {xyz: [0.01, 0.02, 0.03], rpy: [0, 0, 0]}\n'
                 'joint_limits: {velocity: [1, 1, 1, 1, 1, 0.5]}\n' % (rows.tolist(), [list(r) for r in DEFAULT_M]))
    model = load_ur3(a)
    np.testing.assert_allclose(model.S_list, rows.T)
    np.testing.assert_allclose(model.M, DEFAULT_M)
    assert model.joint_names == ('a', 'b', 'c', 'd', 'e', 'f')
    np.testing.assert_allclose(model.camera_in_tool[:3, 3], [0.01, 0.02, 0.03])
    assert model.limits.velocity[5] == 0.5 and model.limits.lower == JointLimits().lower
    b = tmp_path / 'b.yaml'
    b.write_text('S: %s\nM: %s\n' % (rows.T.tolist(), [list(r) for r in DEFAULT_M]))
    np.testing.assert_allclose(load_ur3(b).S_list, rows.T)


def test_model_equals_config_file_when_present():
    """config/ur3.yaml (written from the URDF) is the source of S and M; without it the built-in numbers apply."""
    model = load_ur3()
    if ur3_module.DEFAULT_FILE.exists():
        import yaml
        data = yaml.safe_load(ur3_module.DEFAULT_FILE.read_text())
        S = np.array(data['screw_axes']).T if 'screw_axes' in data else np.array(data['S'])
        np.testing.assert_allclose(model.S_list, S)
        assert model.source == str(ur3_module.DEFAULT_FILE)
    else:
        np.testing.assert_allclose(model.S_list, np.array(DEFAULT_SCREW_AXES).T)
        assert model.source == 'built-in defaults'
    # whatever the source, the geometry is a UR3 with the corrected wrist-2 sign
    assert np.cross(model.S_list[:3, 4], model.S_list[3:, 4])[0] > 0
    np.testing.assert_allclose(model.fk(np.zeros(6)), model.M)


@pytest.mark.parametrize('text, key', [
    ('M: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n', 'screw_axes'),
    ('screw_axes: [[0, 0, 1, 0, 0, 0]]\nM: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n', 'screw_axes'),
    ('screw_axes: %s\n' % [list(r) for r in DEFAULT_SCREW_AXES], 'M'),
    ('screw_axes: %s\nM: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n'
     % [list(r) for r in DEFAULT_SCREW_AXES], 'M'),
    ('- just a list\n', 'mapping'),
])
def test_malformed_model_file_names_the_key(tmp_path, text, key):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text)
    with pytest.raises(ValueError, match=key):
        load_ur3(bad)


def test_joint_limits_validate_and_wrap():
    limits = JointLimits()
    assert limits.wraps.tolist() == [True, False, False, True, True, True]
    assert limits.within(np.zeros(6)) and not limits.within([0, 2.5, 0, 0, 0, 0])
    with pytest.raises(ValueError, match='lower'):
        JointLimits(lower=(1.0,) * 6, upper=(0.0,) * 6)
    with pytest.raises(ValueError, match='velocity'):
        JointLimits(velocity=(1.0,) * 5)


def _urdf_origin(root, joint_name):
    joint = root.find(f"joint[@name='{joint_name}']")
    assert joint is not None, f'urdf/alandr.urdf has no joint {joint_name}'
    origin = joint.find('origin')
    xyz = [float(v) for v in origin.get('xyz', '0 0 0').split()]
    r, p, y = (float(v) for v in origin.get('rpy', '0 0 0').split())
    T = np.eye(4)
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    T[:3, :3] = Rz @ Ry @ Rx
    T[:3, 3] = xyz
    return T


def test_camera_mount_equals_the_urdf():
    """camera_in_tool = (wrist_3 -> suction_cup)^-1 (wrist_3 -> camera_optical_frame) of urdf/alandr.urdf."""
    import pathlib
    import xml.etree.ElementTree as ET
    root = ET.parse(pathlib.Path(__file__).resolve().parents[2] / 'urdf' / 'alandr.urdf').getroot()
    T_w3_tool = _urdf_origin(root, 'wrist_3_tool0_joint') @ _urdf_origin(root, 'suction_cup_joint')
    T_w3_cam = _urdf_origin(root, 'camera_joint') @ _urdf_origin(root, 'camera_optical_joint')
    np.testing.assert_allclose(UR3.camera_in_tool, kin.trans_inv(T_w3_tool) @ T_w3_cam, atol=1e-9)
