# SPDX-License-Identifier: BSD-3-Clause
"""render_bag and deliver_report on a small synthetic bag written here with the rosbag API (no master): the tool
reads every topic, draws the PNGs and its summary has the errors built into the data; deliver_report merges a
result file over what the bag says."""
import json
import math

import numpy as np
import pytest

import rosbag
import rospy
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String, UInt32
from tf2_msgs.msg import TFMessage

from alandr.mapping.map_files import load_map
from alandr.sim.world import PACKAGE
from alandr.tools import deliver_report, render_bag


def _pose(msg_pose, x, y, yaw):
    msg_pose.position.x, msg_pose.position.y = x, y
    msg_pose.orientation.z, msg_pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)


def write_bag(path):
    """20 s: the robot drives from (-2.7, -0.3) east at 0.2 m/s, 0.03 m north of the plan; SLAM 0.01 m off."""
    grid = load_map(PACKAGE / 'test' / 'data' / 'scene1_world_map.yaml')
    with rosbag.Bag(str(path), 'w') as bag:
        st = TFMessage()
        for parent, child, x in (('world', 'map', 0.0), ('base_link', 'laser', 0.2)):
            t = TransformStamped()
            t.header.frame_id, t.child_frame_id = parent, child
            t.transform.translation.x = x
            t.transform.rotation.w = 1.0
            st.transforms.append(t)
        t0 = rospy.Time(1.0)
        bag.write('/tf_static', st, t0)
        start = PoseStamped()
        start.header.frame_id = 'world'
        _pose(start.pose, -2.7, -0.27, 0.0)
        bag.write('/sim/start_pose', start, t0)
        plan = Path()
        plan.header.frame_id = 'map'
        for x in np.linspace(-2.7, 1.3, 9):
            p = PoseStamped()
            _pose(p.pose, x, -0.3, 0.0)
            plan.poses.append(p)
        bag.write('/plan', plan, t0)
        for state, ts in (('Initialise', 1.0), ('TravelToBlock', 2.0), ('Done', 20.5)):
            bag.write('/task/state', String(data=state), rospy.Time(ts))
        for k in range(201):
            ts = rospy.Time(1.0 + 0.1 * k)
            x = -2.7 + 0.02 * k
            gt = Odometry()
            gt.header.stamp, gt.header.frame_id = ts, 'world'
            _pose(gt.pose.pose, x, -0.27, 0.0)
            bag.write('/ground_truth', gt, ts)
            est = PoseStamped()
            est.header.stamp, est.header.frame_id = ts, 'map'
            _pose(est.pose, x, -0.26, 0.0)
            bag.write('/slam_out_pose', est, ts)
            blk = PoseStamped()
            blk.header.stamp, blk.header.frame_id = ts, 'world'
            _pose(blk.pose, 2.8 + 0.05, -1.85, 0.0)
            bag.write('/sim/block_pose', blk, ts)
            bag.write('/sim/collisions', UInt32(data=0), ts)
        scan = LaserScan()
        scan.header.stamp, scan.header.frame_id = rospy.Time(20.0), 'laser'
        scan.angle_min, scan.angle_increment, scan.range_min, scan.range_max = -1.0, 0.01, 0.05, 5.0
        scan.ranges = [2.0] * 201
        bag.write('/scan', scan, rospy.Time(20.0))
        m = OccupancyGrid()
        m.header.frame_id = 'map'
        m.info.resolution, m.info.width, m.info.height = grid.resolution, grid.width, grid.height
        m.info.origin.position.x, m.info.origin.position.y = grid.origin[:2]
        m.info.origin.orientation.w = 1.0
        m.data = grid.data.astype(np.int8).ravel().tolist()
        bag.write('/map', m, rospy.Time(20.0))


def test_render_bag_draws_and_measures(tmp_path, capsys):
    bag = tmp_path / 'run.bag'
    write_bag(bag)
    assert render_bag.main([str(bag), '--out', str(tmp_path / 'out')]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    summary = json.loads(lines[-1])
    written = [ln.split()[-1] for ln in lines[:-1]]
    names = sorted(p.split('/')[-1] for p in written)
    assert names == ['localisation.png', 'map.png', 'mission.png', 'scan.png', 'tracking.png']
    assert summary['tracking']['max_cross_track_m'] == pytest.approx(0.03, abs=1e-6)
    assert summary['localisation']['max_position_m'] == pytest.approx(0.01, abs=1e-6)
    assert summary['block_error_m'] == pytest.approx(0.05, abs=1e-6)
    assert summary['within_tolerance'] is True
    assert summary['path_length_m'] == pytest.approx(4.0, abs=1e-6)
    assert summary['final_state'] == 'Done' and summary['collisions'] == 0
    assert summary['start_pose'] == pytest.approx([-2.7, -0.27, 0.0])
    assert summary['task_elapsed_s'] == pytest.approx(19.5)
    data = render_bag.read_bag(bag)
    assert data.laser_in_base == pytest.approx((0.2, 0.0, 0.0))
    assert data.estimate_source.startswith('SLAM')


def test_render_bag_reports_a_missing_bag(tmp_path, capsys):
    assert render_bag.main([str(tmp_path / 'none.bag'), '--out', str(tmp_path)]) == 1
    assert 'none.bag: no such bag file' in capsys.readouterr().err


def test_deliver_report_merges_the_result_file(tmp_path, capsys):
    write_bag(tmp_path / 'deliver.bag')
    result = {'success': False, 'reason': 'unreachable', 'elapsed': 12.5, 'wall_s': 4.0, 'verdict': 'not delivered',
              'state_durations': {'Initialise': 1.0}, 'collisions': 0}
    (tmp_path / 'result.json').write_text(json.dumps(result))
    assert deliver_report.main(['--dir', str(tmp_path), '--no-rviz']) == 1
    s = json.loads((tmp_path / 'summary.json').read_text())
    for key, value in result.items():
        assert s[key] == value
    assert s['result_source'] == 'result.json'
    assert s['path_errors']['max_cross_track_m'] == pytest.approx(0.03, abs=1e-6)
    assert s['path_errors']['final_block_error_m'] == pytest.approx(0.05, abs=1e-6)
    assert 'mission.png' in s['images'] and 'rviz.png' not in s['images']
    (tmp_path / 'result.json').unlink()
    assert deliver_report.main(['--dir', str(tmp_path), '--no-rviz']) == 0
    s = json.loads((tmp_path / 'summary.json').read_text())
    assert s['success'] is True and s['result_source'].startswith('bag')
    assert s['elapsed'] == pytest.approx(19.5)
    assert s['start_pose'] == pytest.approx({'x': -2.7, 'y': -0.27, 'yaw': 0.0})
    assert s['state_durations'] == pytest.approx({'Initialise': 1.0, 'TravelToBlock': 18.5})
