# SPDX-License-Identifier: BSD-3-Clause
"""Simulator step loop: determinism per seed, reset, parameters, schedules, joint states, hooks, scene1 scans."""
import math
import pathlib

import numpy as np
import pytest

from alandr.robot import load_robot
from alandr.sim.lidar import LidarParams, RayCaster
from alandr.sim.simulator import ARM_JOINTS, WHEEL_JOINTS, SimParams, Simulator, params_from
from alandr.sim.world import load_world

TOP = pathlib.Path(__file__).resolve().parents[2]
WORLD = load_world(TOP / 'worlds' / 'scene1.yaml')
ROBOT = load_robot()


def record(seed, steps=300):
    sim = Simulator(WORLD, ROBOT, SimParams(seed=seed))
    scans, poses = [], []
    for k in range(steps):
        sim.command(0.3, 0.4 * math.sin(0.01 * k))
        sim.step()
        if sim.scan_due():
            scans.append(sim.scan())
        poses.append(sim.ground_truth()[0])
    return sim.start_pose, np.array(scans), np.array(poses), sim.odometry.pose.copy()


def test_same_seed_and_commands_give_the_same_run():
    a, b, c = record(11), record(11), record(12)
    assert a[0] == b[0]
    for x, y in zip(a[1:], b[1:]):
        assert np.array_equal(x, y)
    assert a[0] != c[0]


def test_reset_reseeds_and_returns_poses_in_the_regions():
    sim = Simulator(WORLD, ROBOT, SimParams(seed=1))
    for _ in range(50):
        sim.command(0.3, 0.0)
        sim.step()
    t = sim.time
    robot, block = sim.reset(42)
    again = Simulator(WORLD, ROBOT, SimParams(seed=42))
    assert (robot, block) == (again.start_pose, again.block_start)
    assert WORLD.robot_start.x[0] <= robot[0] <= WORLD.robot_start.x[1]
    assert WORLD.block_region.y[0] <= block[1] <= WORLD.block_region.y[1]
    assert sim.time == t, 'sim time is monotonic across reset'
    assert np.allclose(sim.odometry.pose, 0.0)
    assert sim.ground_truth()[0] == pytest.approx(robot, abs=1e-9)
    assert np.allclose(sim.scan(noise=False), again.scan(noise=False))


def test_given_start_pose_is_used():
    sim = Simulator(WORLD, ROBOT, SimParams(start_x=-2.7, start_y=-2.0, start_yaw=0.5))
    assert sim.start_pose == (-2.7, -2.0, 0.5)
    assert sim.ground_truth()[0] == pytest.approx((-2.7, -2.0, 0.5), abs=1e-9)
    assert sim.start_clearance() > 0.05


BAD_STARTS = [
    # (description, start pose, text that must appear in the message) -- each was accepted before issue 16
    ('inside the sofa', (-1.3, -1.85, 0.0), 'sofa'),                    # 1602 contacts, LCP errors, seen-through
    ('overlapping the west wall', (-3.9, 0.0, 0.0), 'wall_west'),       # thrown 2.3 m and turned -90 deg in 2 s
    ('outside the room', (10.0, 0.0, 0.0), 'outside the room'),         # drove in empty space, every beam +inf
]


@pytest.mark.parametrize('description,pose,text', BAD_STARTS, ids=[b[0] for b in BAD_STARTS])
def test_given_start_pose_overlapping_or_outside_is_refused(description, pose, text):
    with pytest.raises(ValueError) as err:
        Simulator(WORLD, ROBOT, SimParams(start_x=pose[0], start_y=pose[1], start_yaw=pose[2]))
    message = str(err.value)
    assert text in message and '~start_x' in message, message
    assert f'({pose[0]:.3f}, {pose[1]:.3f}, {pose[2]:.3f})' in message, message


@pytest.mark.parametrize('description,pose,text', BAD_STARTS, ids=[b[0] for b in BAD_STARTS])
def test_teleport_or_reset_to_a_bad_pose_is_refused_and_changes_nothing(description, pose, text):
    sim = Simulator(WORLD, ROBOT, SimParams(seed=2))
    before, start = sim.ground_truth()[0], sim.start_pose
    for call in (lambda: sim.set_robot_pose(*pose), lambda: sim.reset(3, pose)):
        with pytest.raises(ValueError, match=text):
            call()
        assert sim.ground_truth()[0] == pytest.approx(before, abs=1e-12) and sim.start_pose == start


def test_schedules_fall_on_whole_steps():
    sim = Simulator(WORLD, ROBOT, SimParams(odom_rate=50.0, clock_rate=25.0))
    scans = odoms = joints = clocks = 0
    for _ in range(int(round(2.0 / sim.dt))):
        sim.step()
        scans += sim.scan_due()
        odoms += sim.odom_due()
        joints += sim.joint_state_due()
        clocks += sim.clock_due()
    assert scans == 20 and odoms == 100 and joints == 20 and clocks == 50
    assert sim.time == pytest.approx(2.0, abs=1e-12)


def test_scan_in_scene1_matches_the_ray_caster_from_the_laser_pose():
    sim = Simulator(WORLD, ROBOT, SimParams(start_x=-2.7, start_y=-2.0, start_yaw=0.5))
    ranges = sim.scan(noise=False)
    x, y, yaw = sim.laser_pose()
    assert (x, y) == pytest.approx((-2.7 + 0.2 * math.cos(0.5), -2.0 + 0.2 * math.sin(0.5)), abs=1e-6)
    expected = RayCaster.for_world(WORLD, 0.19, LidarParams()).cast(x, y, yaw)
    assert np.allclose(ranges, expected, atol=1e-6)
    noisy = sim.scan()
    finite = np.isfinite(ranges)
    assert finite.sum() > 300
    assert 0.003 < np.std(noisy[finite] - ranges[finite]) < 0.02


def test_joint_state_has_wheels_and_six_ur3_joints():
    sim = Simulator(WORLD, ROBOT, SimParams())
    names, positions, velocities = sim.joint_state()
    assert names == WHEEL_JOINTS + ARM_JOINTS and len(names) == 8
    assert np.all(positions[2:] == 0.0) and len(velocities) == 8


def test_hooks_run_around_each_step():
    sim = Simulator(WORLD, ROBOT, SimParams())
    calls = []
    sim.pre_step_hooks.append(lambda s, dt: calls.append(('pre', s.time)))
    sim.post_step_hooks.append(lambda s, dt: s.arm_positions.__setitem__(0, s.time))
    sim.step()
    assert calls == [('pre', 0.0)] and sim.arm_positions[0] == pytest.approx(sim.dt)


def test_params_from_reads_flat_names_and_refuses_bad_values():
    values = {'seed': 5, 'rate': '0', 'physics_step': 0.005, 'lidar_noise': 0.0, 'wheel_radius': 0.1}
    p = params_from(lambda name, default: values.get(name, default))
    assert p.seed == 5 and p.rate == 0.0 and p.physics.step == 0.005 and p.lidar.noise_std == 0.0
    assert p.physics.wheel_radius == 0.1 and p.start_x is None
    with pytest.raises(ValueError, match='~lidar_rate'):
        params_from(lambda name, default: 'fast' if name == 'lidar_rate' else default)
    with pytest.raises(ValueError, match='physics_step'):
        params_from(lambda name, default: -1.0 if name == 'physics_step' else default)
    with pytest.raises(ValueError, match='~joint_state_rate'):
        params_from(lambda name, default: 0.0 if name == 'joint_state_rate' else default)


def test_wheel_radius_parameter_drives_model_and_odometry():
    p = SimParams(start_x=-2.7, start_y=-2.0, start_yaw=0.0)
    p.physics.wheel_radius = 0.09
    sim = Simulator(WORLD, ROBOT, p)
    assert sim.physics.wheel_radius == 0.09 and sim.odometry.wheel_radius == 0.09
    for _ in range(200):
        sim.command(0.3, 0.0)
        sim.step()
    assert sim.odometry.pose[0] == pytest.approx(sim.ground_truth()[0][0] + 2.7, abs=0.01)


@pytest.mark.parametrize('module', ['world', 'lidar', 'physics', 'odometry', 'placement', 'simulator'])
def test_docstring_examples_hold(module, monkeypatch):
    """The worked examples in the module docstrings are tests too."""
    import doctest
    import importlib
    monkeypatch.chdir(TOP)
    result = doctest.testmod(importlib.import_module(f'alandr.sim.{module}'), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0, result


def test_bench_sim_prints_one_json_object_on_its_last_line(capsys, tmp_path):
    import json
    from alandr.tools import bench_sim
    world = tmp_path / 'copy.yaml'                       # any path, not only worlds/
    world.write_text((TOP / 'worlds' / 'scene1.yaml').read_text())
    bench_sim.main(['--world', str(world), '--sim-seconds', '10.5'])
    lines = capsys.readouterr().out.strip().splitlines()
    result = json.loads(lines[-1])
    assert result['sim_seconds'] == pytest.approx(10.5) and result['scans'] == 105
    assert result['rtf'] > 0 and result['wall_seconds'] > 0 and result['world'] == str(world)
    with pytest.raises(SystemExit) as exit_info:
        bench_sim.main(['--world', str(tmp_path / 'missing.yaml'), '--sim-seconds', '1'])
    assert exit_info.value.code == 1


def test_rotation_to_quaternion_round_trips():
    from alandr.sim.simulator import rotation_to_quaternion
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        x, y, z, w = q
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        got = rotation_to_quaternion(R)
        assert min(np.abs(got - q).max(), np.abs(got + q).max()) < 1e-12


def test_block_box_spans_the_block_height_and_heading():
    sim = Simulator(WORLD, ROBOT, SimParams(seed=2))
    _, (bx, by, byaw) = sim.start_pose, sim.block_start
    box = sim.block_box()
    assert (box.x, box.y, box.yaw) == pytest.approx((bx, by, byaw), abs=1e-6)
    assert box.z == pytest.approx(0.0, abs=1e-6) and box.top == pytest.approx(WORLD.block.size, abs=1e-6)
    sim.set_robot_pose(bx - 1.2, by, 0.0)                   # laser 1.0 m behind the block centre, facing it
    centre = int(np.argmin(np.abs(LidarParams().angles())))
    assert np.isposinf(sim.scan(noise=False)[centre]) or sim.scan(noise=False)[centre] > 1.0
    sim.physics.set_block_pose(bx, by, 0.0, z=0.19)         # held in the scan plane: now the lidar sees it
    assert sim.block_box().z < 0.19 < sim.block_box().top
    a = LidarParams().angles()[centre]
    assert sim.scan(noise=False)[centre] == pytest.approx((1.0 - WORLD.block.size / 2) / math.cos(a), abs=1e-6)
