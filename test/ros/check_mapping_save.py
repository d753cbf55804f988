#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/mapping_save.test: the map file a mapping run writes (issue 6).

Parameters (private):
  ~world: the world file; ~expected_yaml: where the map must be written (map_dir/<world name>.yaml)
  ~min_surface_fraction (0.95): of the file's occupied cells within two cells (0.1 m) of a real surface
  ~timeout_s (90): wall s until slam_recorder reports the map written (slam_recorder/map_saved)
  ~remove_dir: folder deleted at the end (the test's map_dir)
The file is loaded by alandr.mapping.map_files and by the C++ map_server (started here on saved_map, so that it
serves the file next to slam_node's /map); both must give the cells of the SLAM map (dynamic_map) thresholded as
map_saver does, at the same place.
"""
import os
import shutil
import subprocess
import sys
import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetMap
from std_msgs.msg import String

from alandr.figures.geometry import yaw_from_quaternion
from alandr.mapping.map_files import load_map, map_quality
from alandr.sim.world import load_world
from waiting import wait_for


def thresholded(cells):
    """SLAM cells as map_saver writes and map_server reads them back: 0..25 free, >= 65 occupied, else unknown."""
    out = np.full(cells.shape, -1, dtype=np.int8)
    out[(cells >= 0) & (cells <= 25)] = 0
    out[cells >= 65] = 100
    return out


class MappingSave(unittest.TestCase):
    def test_mapping_run_writes_a_loadable_map(self):
        rospy.init_node('check_mapping_save')
        expected = rospy.get_param('~expected_yaml')
        saved = {}
        rospy.Subscriber('slam_recorder/map_saved', String, lambda m: saved.setdefault('path', m.data))
        try:
            wait_for(lambda: 'path' in saved, 'slam_recorder/map_saved', float(rospy.get_param('~timeout_s', 90.0)),
                     poll_s=0.1)
            self.assertEqual(os.path.realpath(saved['path']), os.path.realpath(expected))
            self.assertTrue(os.path.isfile(expected[:-len('.yaml')] + '.pgm'), 'no PGM next to ' + expected)
            text = open(expected).read()
            for key in ('image: scene1.pgm\n', 'resolution: ', 'origin: [', 'negate: 0\n', 'occupied_thresh: 0.65\n',
                        'free_thresh: 0.196\n', 'mode: trinary\n'):
                self.assertIn(key, text, expected)
            mine = load_map(expected)

            # The SLAM map now (the robot stands still at the route's end, so it no longer changes in the area).
            rospy.wait_for_service('dynamic_map', timeout=10.0)
            slam = rospy.ServiceProxy('dynamic_map', GetMap)().map
            info = slam.info
            self.assertAlmostEqual(mine.resolution, info.resolution, places=6)
            self.assertAlmostEqual(yaw_from_quaternion(info.origin.orientation), mine.origin[2], places=6)
            # The file is cropped to the known cells: an integral cell offset into the SLAM grid.
            dc = (mine.origin[0] - info.origin.position.x) / info.resolution
            dr = (mine.origin[1] - info.origin.position.y) / info.resolution
            self.assertAlmostEqual(dc, round(dc), places=3)
            self.assertAlmostEqual(dr, round(dr), places=3)
            c0, r0 = int(round(dc)), int(round(dr))
            rows, cols = mine.data.shape
            self.assertTrue(0 <= r0 and 0 <= c0 and r0 + rows <= info.height and c0 + cols <= info.width,
                            f'{cols} x {rows} cells at ({c0}, {r0}) outside the SLAM grid {info.width} x {info.height}')
            cells = np.array(slam.data, dtype=np.int16).reshape(info.height, info.width)
            window = thresholded(cells[r0:r0 + rows, c0:c0 + cols])
            known = np.count_nonzero(window >= 0)
            self.assertGreater(known, 1000, 'the SLAM map knows only %d cells' % known)
            differ = np.count_nonzero(window != mine.data)
            self.assertLessEqual(differ, 0.01 * known, f'{differ} of {known} known cells differ from the SLAM map')
            outside = np.count_nonzero(thresholded(cells) >= 0) - known
            self.assertEqual(outside, 0, f'{outside} known cells of the SLAM map were cropped away')

            # The C++ map_server loads it and serves the same cells.
            server = subprocess.Popen(['rosrun', 'alandr', 'map_server', expected, '__name:=saved_map_server',
                                       'map:=saved_map', 'map_metadata:=saved_map_metadata',
                                       'static_map:=saved_static_map'])
            try:
                served = rospy.wait_for_message('saved_map', OccupancyGrid, timeout=30.0)
            finally:
                server.terminate()
                server.wait(10.0)
            self.assertEqual((served.info.width, served.info.height), (cols, rows))
            self.assertAlmostEqual(served.info.origin.position.x, mine.origin[0], places=5)
            self.assertAlmostEqual(served.info.origin.position.y, mine.origin[1], places=5)
            served_cells = np.array(served.data, dtype=np.int8).reshape(rows, cols)
            self.assertTrue(np.array_equal(served_cells, mine.data), 'map_server and map_files disagree')

            # Walls where the world has them (the map frame is the world frame: slam_node got the start pose).
            quality = map_quality(load_world(rospy.get_param('~world')), mine.data, mine.resolution, mine.origin)
            rospy.loginfo('check_mapping_save: %s: %d x %d cells; %s', expected, cols, rows, quality)
            self.assertGreaterEqual(quality.surface_fraction, float(rospy.get_param('~min_surface_fraction', 0.95)),
                                    str(quality))
            self.assertGreater(quality.occupied_cells, 100, str(quality))
            self.assertEqual(quality.free_inside_obstacles, 0, str(quality))
        finally:
            remove = rospy.get_param('~remove_dir', '')
            if remove.startswith('/tmp/'):
                shutil.rmtree(remove, ignore_errors=True)


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_mapping_save', MappingSave, sys.argv)
