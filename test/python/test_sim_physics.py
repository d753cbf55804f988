# SPDX-License-Identifier: BSD-3-Clause
"""ODE diff drive: commanded twists are reached, odometry drifts a little, collisions are real and counted."""
import math
import pathlib

import numpy as np
import pytest
import yaml

from alandr.robot import load_robot
from alandr.sim.physics import PARAM_FMAX, Physics
from alandr.sim.simulator import SimParams, Simulator
from alandr.sim.world import load_world, parse_world

TOP = pathlib.Path(__file__).resolve().parents[2]
ROBOT = load_robot()


def open_world(obstacles=()):
    """scene1's schema with a 40 m x 40 m empty room (nothing to bump into) plus the given obstacles."""
    data = yaml.safe_load((TOP / 'worlds' / 'scene1.yaml').read_text())
    data['bounds'] = [-20.0, -20.0, 20.0, 20.0]
    data['obstacles'] = list(obstacles)
    data['table'].update(x=15.0, y=15.0)
    data['dropoff'].update(x=15.0, y=15.0)
    data['block_region'] = {'x': [-15.0, -15.0], 'y': [15.0, 15.0], 'yaw': [0.0, 0.0]}
    return parse_world(data, 'open')


def make_sim(world=None, pose=(0.0, 0.0, 0.0), **kw):
    params = SimParams(start_x=pose[0], start_y=pose[1], start_yaw=pose[2], **kw)
    return Simulator(world or open_world(), ROBOT, params)


def run(sim, v, w, seconds):
    for _ in range(int(round(seconds / sim.dt))):
        sim.command(v, w)
        sim.step()


def test_motor_force_parameter_is_effective():
    """pyode's ParamFMax constant is stale for libode 0.16; the probed index must hold the torque limit."""
    p = Physics(open_world(), ROBOT)
    assert p._hinges[0].getParam(PARAM_FMAX) == pytest.approx(p.params.max_wheel_torque)


@pytest.mark.parametrize('v,w', [(0.3, 0.0), (0.5, 0.0), (0.2, 0.5), (0.1, -1.2), (0.0, 1.0), (-0.2, 0.3)])
def test_diff_drive_reaches_commanded_twist_within_5_percent(v, w):
    sim = make_sim(pose=(0.0, 0.0, 0.7))
    run(sim, v, w, 1.0)                       # spin up
    (x0, y0, yaw0), _, _ = sim.ground_truth()
    speeds, yaw_rates = [], []
    for _ in range(int(5.0 / sim.dt)):
        sim.command(v, w)
        sim.step()
        _, v_body, wz = sim.ground_truth()
        speeds.append(v_body[0])
        yaw_rates.append(wz)
    v_true, w_true = float(np.mean(speeds)), float(np.mean(yaw_rates))
    for commanded, true in ((v, v_true), (w, w_true)):
        assert abs(true - commanded) <= 0.05 * max(abs(commanded), 0.05), (v, w, v_true, w_true)
    assert abs(float(np.mean(np.abs([s - v_true for s in speeds])))) < 0.05 * max(abs(v), 0.05)
    assert sim.physics.collision_count == 0


def test_wheel_speed_limit_keeps_the_curvature():
    sim = make_sim()
    left, right = sim.physics.wheel_speeds_for(5.0, 5.0)
    assert max(abs(left), abs(right)) == pytest.approx(ROBOT.max_wheel_speed)
    r, b = ROBOT.wheel_radius, ROBOT.wheel_track
    assert (r * (right - left) / b) / (r * (right + left) / 2) == pytest.approx(1.0)


def test_odometry_drifts_from_ground_truth_by_less_than_5_percent_over_10_m():
    """Accelerating and turning makes the wheels slip a little, so odometry != ground truth, but stays close."""
    sim = make_sim()
    travelled, prev, k = 0.0, np.array(sim.ground_truth()[0][:2]), 0
    while travelled < 10.0:
        v = 0.6 if (k // 300) % 2 == 0 else 0.15
        sim.command(v, 0.9 * math.sin(k * 0.005))
        sim.step()
        k += 1
        p = np.array(sim.ground_truth()[0][:2])
        travelled += float(np.linalg.norm(p - prev))
        prev = p
    (gx, gy, _), _, _ = sim.ground_truth()
    ox, oy, _ = sim.odometry.pose             # odom starts at the start pose (0, 0, 0) here
    err = math.hypot(gx - ox, gy - oy)
    assert err > 1e-4, 'odometry should drift with wheel slip'
    assert err < 0.05 * travelled, err


def test_odometry_noise_parameter_adds_drift_deterministically():
    def drive(seed):
        sim = make_sim(odom_noise=0.05, seed=seed)
        run(sim, 0.4, 0.3, 5.0)
        return sim.odometry.pose.copy(), np.array(sim.ground_truth()[0])
    a, truth = drive(1)
    b, _ = drive(1)
    c, _ = drive(2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert 0 < math.hypot(*(a[:2] - truth[:2])) < 0.1


def test_odometry_twist_is_in_the_child_frame():
    sim = make_sim(pose=(0.0, 0.0, 2.0))
    run(sim, 0.3, 0.0, 2.0)
    assert sim.odometry.v == pytest.approx(0.3, rel=0.05)
    assert abs(sim.odometry.omega) < 0.02


def test_robot_cannot_drive_through_a_wall_and_the_contact_is_counted():
    wall = {'shape': 'box', 'x': 2.0, 'y': 0.0, 'yaw': 0.0, 'size': [0.2, 3.0, 0.6]}   # near face at x = 1.9
    sim = make_sim(world=open_world([wall]))
    run(sim, 0.5, 0.0, 8.0)
    x, _, _ = sim.ground_truth()[0]
    front = x + ROBOT.chassis_center[0] + ROBOT.chassis_size[0] / 2
    assert front < 1.9 + 0.01, front
    assert sim.physics.collision_count > 0 and sim.physics.collision_steps > 0
    assert 'chassis' in sim.physics.last_collision or 'left_wheel' in sim.physics.last_collision \
        or 'right_wheel' in sim.physics.last_collision


def test_driving_in_scene1_free_space_has_no_collision():
    sim = make_sim(world=load_world(TOP / 'worlds' / 'scene1.yaml'), pose=(-2.7, -2.0, 0.5))
    run(sim, 0.3, 0.0, 2.0)
    run(sim, 0.0, 1.0, 3.0)
    assert sim.physics.collision_count == 0


def test_no_command_for_half_a_second_stops_the_robot():
    sim = make_sim()
    run(sim, 0.4, 0.0, 2.0)
    for _ in range(int(1.5 / sim.dt)):
        sim.step()                            # no command
    _, v_body, wz = sim.ground_truth()
    assert abs(v_body[0]) < 0.01 and abs(wz) < 0.01


def test_non_finite_command_is_ignored():
    sim = make_sim()
    assert not sim.command(float('nan'), 0.0)
    assert not sim.command(0.2, float('inf'))
    for _ in range(100):
        sim.step()
    assert math.hypot(*sim.ground_truth()[0][:2]) < 1e-3
    assert sim.command(0.3, 0.0)
    for _ in range(40):
        assert not sim.command(float('nan'), 0.0)   # keeps the last good command
        sim.step()
    assert sim.ground_truth()[0][0] > 0.05


def test_teleport_keeps_odometry_continuous_and_moves_ground_truth():
    sim = make_sim()
    run(sim, 0.3, 0.0, 1.0)
    odom_before = sim.odometry.pose.copy()
    sim.set_robot_pose(5.0, -3.0, 1.0)
    sim.step()
    (x, y, yaw), _, _ = sim.ground_truth()
    assert (x, y, yaw) == pytest.approx((5.0, -3.0, 1.0), abs=2e-3)
    assert np.allclose(sim.odometry.pose, odom_before, atol=2e-3)


def test_block_is_a_dynamic_box_resting_on_the_floor():
    sim = make_sim()
    sim.physics.set_block_pose(1.0, 1.0, 0.3, z=0.3)    # dropped from 0.3 m
    for _ in range(200):
        sim.step()
    pos, _ = sim.block_pose()
    assert pos[2] == pytest.approx(0.025, abs=2e-3)
    assert pos[:2] == pytest.approx([1.0, 1.0], abs=0.02)


def test_low_block_between_the_wheels_is_pushed_by_the_caster_and_counted():
    """The 0.05 m block passes under the 0.07 m chassis between the wheels but not past the caster ball."""
    sim = make_sim()
    sim.physics.set_block_pose(0.6, 0.0, 0.0)
    run(sim, 0.3, 0.0, 6.0)
    pos, _ = sim.block_pose()
    x, _, _ = sim.ground_truth()[0]
    touching = x + ROBOT.caster_position[0] + ROBOT.caster_radius + 0.025    # block face on the caster ball
    assert pos[0] == pytest.approx(touching, abs=0.02), (pos, x)
    assert sim.physics.collision_count > 0
    assert 'caster' in sim.physics.last_collision or 'chassis' in sim.physics.last_collision


def test_teleport_into_an_obstacle_is_refused_and_the_robot_stays():
    wall = {'shape': 'box', 'x': 2.0, 'y': 0.0, 'yaw': 0.0, 'size': [0.2, 3.0, 0.6]}
    sim = make_sim(world=open_world([wall]))
    with pytest.raises(ValueError, match='obstacle'):
        sim.set_robot_pose(2.0, 0.0, 0.0)
    sim.step()
    assert sim.ground_truth()[0] == pytest.approx((0.0, 0.0, 0.0), abs=1e-3)


def test_bad_physics_parameters_are_refused_by_name():
    from alandr.sim.physics import PhysicsParams
    with pytest.raises(ValueError, match='wheel_radius'):
        Physics(open_world(), ROBOT, PhysicsParams(wheel_radius=-0.1))
    with pytest.raises(ValueError, match='max_wheel_torque'):
        Physics(open_world(), ROBOT, PhysicsParams(max_wheel_torque=float('nan')))


@pytest.mark.parametrize('v,w', [(0.3, 0.0), (0.2, 0.6), (0.0, -0.8)])
def test_from_rest_5_s_of_command_give_the_commanded_displacement_within_5_percent(v, w):
    """Including the spin-up from standstill: heading change w*5 and arc length v*5 within 5 %."""
    sim = make_sim(pose=(0.0, 0.0, 0.0))
    travelled, heading, prev, prev_yaw = 0.0, 0.0, np.zeros(2), 0.0
    for _ in range(int(5.0 / sim.dt)):
        sim.command(v, w)
        sim.step()
        (x, y, yaw), _, _ = sim.ground_truth()
        travelled += math.hypot(x - prev[0], y - prev[1])
        heading += math.remainder(yaw - prev_yaw, 2 * math.pi)
        prev, prev_yaw = np.array([x, y]), yaw
    assert travelled == pytest.approx(abs(v) * 5.0, abs=0.05 * max(abs(v) * 5.0, 0.05))
    assert heading == pytest.approx(w * 5.0, abs=0.05 * max(abs(w) * 5.0, 0.05))


def test_resting_block_sleeps_far_from_the_robot_and_wakes_when_it_comes_near():
    sim = make_sim()
    sim.physics.set_block_pose(3.0, 0.0, 0.0, z=0.1)      # dropped 5 cm, 3 m ahead
    assert not sim.physics.block_asleep
    run(sim, 0.0, 0.0, 1.0)
    assert sim.physics.block_asleep
    resting, _ = sim.block_pose()
    assert resting[2] == pytest.approx(0.025, abs=2e-3)
    woke_at = None
    for k in range(int(12.0 / sim.dt)):                  # drive at it; the caster pushes it once it is under
        sim.command(0.3, 0.0)
        sim.step()
        if woke_at is None and not sim.physics.block_asleep:
            woke_at = sim.ground_truth()[0][0]
    assert woke_at is not None and 3.0 - woke_at == pytest.approx(sim.physics.params.block_wake_distance, abs=0.1)
    pos, _ = sim.block_pose()
    assert pos[0] > 3.3, 'the awake block is pushed'
    sim.physics.set_block_pose(-5.0, 0.0, 0.0)
    assert not sim.physics.block_asleep


def test_block_set_down_on_the_table_rests_on_its_top():
    world = load_world(TOP / 'worlds' / 'scene1.yaml')
    sim = make_sim(world=world, pose=(-2.7, -2.0, 0.5))
    sim.physics.set_block_pose(world.dropoff.x, world.dropoff.y, 0.2, z=world.table.top + 0.05)
    run(sim, 0.0, 0.0, 2.0)
    pos, _ = sim.block_pose()
    assert pos[2] == pytest.approx(world.table.top + world.block.size / 2, abs=2e-3)
    assert math.hypot(pos[0] - world.dropoff.x, pos[1] - world.dropoff.y) < 0.01
    assert sim.physics.block_asleep
