# SPDX-License-Identifier: BSD-3-Clause
"""The pick and place sequences run on the simulator core (servos, suction, rendered camera, blob detector), no ROS:
blocks at random graspable points of the report's grasp region are picked and put down 0.1 m away."""
import math

import numpy as np

from alandr.arm.reach import GraspPlanner
from alandr.arm.sequence import UNREACHABLE, ArmSequencer
from alandr.robot import load_robot
from alandr.sim.simulator import SimParams, Simulator
from alandr.sim.world import load_world
from alandr.vision.blob import BlobParams, locate_blob


class SimPort:
    """Drives a Simulator directly: set-points to its servos, the rendered camera to the blob detector."""

    def __init__(self, sim, settle_timeout_s=2.0, deadline_s=None):
        self.sim = sim
        self.settle_timeout_s = settle_timeout_s
        self.deadline = deadline_s
        self.phases = []
        self.trajectories = []
        self.suction_calls = []
        self.blob_params = BlobParams.for_rgb(sim.world.block.color)

    def joints(self):
        return self.sim.arm_positions.copy()

    def execute(self, traj):
        self.trajectories.append(traj)
        self.sim.command_arm(traj.times_s, traj.positions)
        end = self.sim.time + traj.duration_s + self.settle_timeout_s
        while self.sim.time < end:
            self.sim.step()
            if self.sim.time >= end - self.settle_timeout_s and not self.sim.servos.moving():
                return True, 'ok'
            if np.max(np.abs(self.sim.arm_positions - traj.positions[-1])) < 1e-3 and \
                    self.sim.time >= end - self.settle_timeout_s:
                return True, 'ok'
        return False, 'timeout: the arm did not settle'

    def locate(self, n, d):
        image = self.sim.render_camera()
        result = locate_blob(image, self.sim.camera.intrinsics, n, d, self.blob_params)
        return result.found, result.point_camera, result.reason

    def set_suction(self, on):
        self.suction_calls.append(bool(on))
        self.sim.set_suction(on)

    def wait_suction(self, expected, timeout_s):
        end = self.sim.time + timeout_s
        while True:
            if self.sim.suction.held == expected:
                return True
            if self.sim.time >= end:
                return False
            self.sim.step()

    def expired(self):
        return self.deadline is not None and self.sim.time > self.deadline

    def phase(self, name):
        self.phases.append(name)

    def settle(self, seconds):
        end = self.sim.time + seconds
        while self.sim.time < end:
            self.sim.step()


def test_pick_and_place_on_the_simulator_core():
    robot = load_robot()
    sim = Simulator(load_world('worlds/empty.yaml'), robot, SimParams(seed=3, start_x=0.0, start_y=0.0,
                                                                      start_yaw=0.0))
    planner = GraspPlanner(sim.ur3, robot)
    port = SimPort(sim)
    seq = ArmSequencer(planner, port)
    rng = np.random.default_rng(11)
    ux, uy = planner.ur3_to_base((0.0, 0.0, 0.0))[:2]
    done = 0
    while done < 4:
        r, bearing = rng.uniform(0.2, 0.375), rng.uniform(-math.radians(130), math.radians(130))
        block = np.array([ux + r * math.cos(bearing), uy + r * math.sin(bearing)])
        place = block + 0.1 * np.array([-math.sin(bearing), math.cos(bearing)])
        if not (planner.check_block(block, (0, 0, 0)).graspable and planner.check_block(place, (0, 0, 0)).graspable):
            continue
        sim.set_block_pose(block[0], block[1], float(rng.uniform(-0.5, 0.5)))
        port.settle(0.2)
        out = seq.pick((block[0], block[1], 0.0))
        assert out.success, out.message
        assert sim.suction.held
        out = seq.place((place[0], place[1], 0.0))
        assert out.success, out.message
        port.settle(0.5)
        pos, R = sim.physics.block_pose()
        assert np.linalg.norm(pos[:2] - place) < 0.01, f'block at {pos} after placing at {place}'
        assert abs(pos[2] - 0.025) < 0.003 and abs(R[2, 2]) > 0.99
        done += 1


def test_a_block_out_of_reach_is_refused_and_no_joint_moves():
    sim = Simulator(load_world('worlds/empty.yaml'), load_robot(), SimParams(seed=3, start_x=0.0, start_y=0.0,
                                                                             start_yaw=0.0))
    port = SimPort(sim)
    sim.set_block_pose(0.8, 0.0, 0.0)
    q0 = sim.arm_positions.copy()
    out = ArmSequencer(GraspPlanner(sim.ur3, sim.robot), port).pick((0.8, 0.0, 0.0))
    assert out.reason == UNREACHABLE and port.trajectories == []
    port.settle(0.5)
    np.testing.assert_array_equal(sim.arm_positions, q0)
