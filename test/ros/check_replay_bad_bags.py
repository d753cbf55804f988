#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest (test/ros/replay_bad_bags.test, issue 16): `rosrun alandr replay_slam` and replay_slam.launch on bad bags.

Bags made here from test/data/scene1_drive.bag (test/ros/bad_bags.py) in a temp dir. Each replay runs on a master of
its own (tools/with_free_master.sh).
- replay_slam refuses an empty bag, one without /scan, one with /scan but no tf, and a truncated one with exit status
  2 and a message naming what is missing (rosbag reindex for the truncated one), before starting anything;
- roslaunch replay_slam.launch on the empty bag and on the one without tf: bag_replay refuses it within
  ~refuse_wall_s (50 s wall, under the 60 s ~player_timeout_s: roslaunch itself may take 20 s on a loaded machine),
  status 2 in its status file, no node that had to be killed, and writes no map;
- tf only in the bag's first 10 s: the replay runs, SLAM integrates fewer than half of the 747 scans: exit status 1;
- the fixture itself: exit status 0, a map with known cells.
Parameters: ~rate (5), ~refuse_wall_s (50), ~timeout_s (wall, per replay: 150).
"""
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bad_bags import make_bad_bags  # noqa: E402

from alandr.mapping.map_files import load_map  # noqa: E402

TOP = pathlib.Path(__file__).resolve().parents[2]
GOOD = TOP / 'test' / 'data' / 'scene1_drive.bag'
FREE_MASTER = ['bash', str(TOP / 'tools' / 'with_free_master.sh')]


def run(cmd, timeout):
    env = {k: v for k, v in os.environ.items() if not k.startswith('ROS_MASTER_URI')}
    t0 = time.time()
    proc = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout)
    return proc.returncode, proc.stdout, time.time() - t0


class ReplayBadBags(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix='replay_bad_bags_')
        cls.dir = pathlib.Path(cls.tmp.name)
        cls.bags = make_bad_bags(GOOD, cls.dir / 'bags')
        cls.rate = float(rospy.get_param('~rate', 5.0))
        cls.refuse_wall = float(rospy.get_param('~refuse_wall_s', 50.0))
        cls.timeout = float(rospy.get_param('~timeout_s', 150.0))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def replay(self, bag, out):
        return run(FREE_MASTER + ['rosrun', 'alandr', 'replay_slam', str(bag), f'out_dir:={out}', f'rate:={self.rate}'],
                   self.timeout)

    def test_refused_before_launching(self):
        for name, what in (('empty', 'the bag has no messages'), ('no_scan', 'no messages on /scan'),
                           ('scan_no_tf', 'no messages on /tf or /tf_static'),
                           ('truncated', f'rosbag reindex {self.bags["truncated"]}')):
            status, out, wall = run(['rosrun', 'alandr', 'replay_slam', str(self.bags[name])], 60.0)
            print(f'replay_slam {name}: exit {status} after {wall:.1f} s: {out.strip()}', flush=True)
            self.assertEqual(status, 2, f'{name}: {out}')
            self.assertIn(what, out, name)
            self.assertIn('bag refused, nothing replayed', out, name)
            self.assertNotIn('started roslaunch server', out, name)

    def test_launch_refuses_bad_bags_at_once(self):
        for name, what in (('empty', 'the bag has no messages'), ('scan_no_tf', 'no messages on /tf or /tf_static')):
            status_file, out_dir = self.dir / f'{name}_status.json', self.dir / f'{name}_replay'
            status, out, wall = run(FREE_MASTER + ['roslaunch', 'alandr', 'replay_slam.launch',
                                                   f'bag:={self.bags[name]}', f'out_dir:={out_dir}',
                                                   f'status_file:={status_file}'], self.timeout)
            print(f'replay_slam.launch {name}: roslaunch exit {status} after {wall:.1f} s', flush=True)
            self.assertTrue(status_file.is_file(), f'{name}: no status file:\n{out[-3000:]}')
            result = json.loads(status_file.read_text())
            self.assertEqual(result['status'], 2, result)
            self.assertIn(what, result['message'])
            self.assertIn(what, out, 'the log names the problem')
            # before: FATAL "the player did not start within 60 s" (~player_timeout_s) after 73 s; and a player
            # waiting for subscribers ignores SIGINT, roslaunch killed it only 15 s later
            self.assertLess(wall, self.refuse_wall, f'{name}: refused only after {wall:.0f} s')
            self.assertNotIn('escalating to SIGTERM', out, f'{name}: a node ignored SIGINT')
            self.assertFalse((out_dir / 'map.yaml').exists(), f'{name}: a map was written')

    def test_too_few_scans_integrated_fails(self):
        status, out, wall = self.replay(self.bags['tf_short'], self.dir / 'tf_short_replay')
        print(f'replay_slam tf_short: exit {status} after {wall:.0f} s', flush=True)
        self.assertEqual(status, 1, out[-3000:])
        self.assertIn('of the bag\'s 747 scans, fewer than ~min_scan_fraction = 0.5 of them: the replay failed', out)

    def test_good_bag_replays_with_status_0(self):
        out_dir = self.dir / 'good_replay'
        status, out, wall = self.replay(GOOD, out_dir)
        print(f'replay_slam scene1_drive.bag: exit {status} after {wall:.0f} s', flush=True)
        self.assertEqual(status, 0, out[-3000:])
        self.assertIn('of the bag\'s 747 scans; the map has', out)
        known = int((load_map(out_dir / 'map.yaml').data >= 0).sum())
        self.assertGreater(known, 10000, 'the replayed map knows too few cells')


if __name__ == '__main__':
    rospy.init_node('check_replay_bad_bags')
    rostest.rosrun('alandr', 'check_replay_bad_bags', ReplayBadBags, sys.argv)
