#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest (test/ros/sim_exit.test): sim_node exits 0 at the end of ~duration; 1 on a malformed world file, on a world
whose robot_start has no free pose (at once, not after 2000 draws) and on a start pose outside the room or overlapping
an obstacle (fatal at start, naming the pose and what is wrong)."""
import os
import pathlib
import subprocess
import tempfile
import time
import unittest

import rospy
import rostest

SIM_NODE = ['rosrun', 'alandr', 'sim_node']
TOP = pathlib.Path(__file__).resolve().parents[2]


def run_sim(*args, timeout=60.0):
    proc = subprocess.run(SIM_NODE + list(args), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=timeout, env=dict(os.environ, ROSCONSOLE_STDOUT_LINE_BUFFERED='1'))
    return proc.returncode, proc.stdout


class SimExitCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_sim_exit')

    def test_duration_ends_the_node_with_status_0(self):
        status, out = run_sim('__name:=sim_duration', '_duration:=3.0', '_rate:=0', '_seed:=4')
        self.assertEqual(status, 0, out)
        self.assertIn('duration 3.0 s of sim time reached', out)

    def test_malformed_world_exits_1_naming_file_and_key(self):
        text = (TOP / 'worlds' / 'scene1.yaml').read_text().replace('shape: cylinder', 'shape: sphere', 1)
        with tempfile.NamedTemporaryFile('w', suffix='.yaml', delete=False) as bad:
            bad.write(text)
        try:
            status, out = run_sim('__name:=sim_bad_world', f'_world:={bad.name}', '_duration:=1.0', '_rate:=0')
        finally:
            os.unlink(bad.name)
        self.assertEqual(status, 1, out)
        self.assertIn(bad.name, out)
        self.assertIn('obstacles[1].shape', out)

    def test_robot_start_without_a_free_pose_exits_1_at_once(self):
        text = (TOP / 'worlds' / 'scene1.yaml').read_text().replace(
            'robot_start: {x: [-3.2, -2.2], y: [-2.4, -1.6]', 'robot_start: {x: [2.6, 3.0], y: [-2.1, -1.9]')  # table
        self.assertIn('x: [2.6, 3.0]', text)
        with tempfile.NamedTemporaryFile('w', suffix='.yaml', delete=False) as bad:
            bad.write(text)
        try:
            start = time.monotonic()
            status, out = run_sim('__name:=sim_no_start', f'_world:={bad.name}', '_duration:=1.0', '_rate:=0')
            wall = time.monotonic() - start
        finally:
            os.unlink(bad.name)
        self.assertEqual(status, 1, out)
        self.assertIn(f'{bad.name}: robot_start: no robot pose with 0.05 m clearance', out)
        self.assertLess(wall, 10.0, out)   # 2000 draws took 11-25 s

    def test_bad_start_pose_exits_1_naming_the_pose_and_the_problem(self):
        for (x, y), text in (((-1.3, -1.85), 'into sofa'), ((-3.9, 0.0), 'into wall_west'),
                             ((10.0, 0.0), 'outside the room')):
            status, out = run_sim('__name:=sim_bad_start', f'_start_x:={x}', f'_start_y:={y}', '_start_yaw:=0.0',
                                  '_duration:=1.0', '_rate:=0')
            self.assertEqual(status, 1, out)
            self.assertIn(f'start pose ({x:.3f}, {y:.3f}, 0.000)', out)
            self.assertIn(text, out)
            self.assertNotIn('duration 1.0 s of sim time reached', out)


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_sim_exit', SimExitCheck)
