#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest (test/ros/sim_exit.test): sim_node exits 0 at the end of ~duration and 1 on a malformed world file."""
import os
import pathlib
import subprocess
import tempfile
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


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_sim_exit', SimExitCheck)
