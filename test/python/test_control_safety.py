# SPDX-License-Identifier: BSD-3-Clause
"""Safety stop on the scan, progress monitor, tracking CSV."""
import math

import numpy as np
import pytest

from alandr.control import safety
from alandr.control.controllers import make_controller
from alandr.control.path_controller import FollowerParams
from alandr.control.progress import ProgressMonitor
from alandr.control.tracking_log import COLUMNS, TrackingLog, read_csv
from alandr.robot import load_robot

ROBOT = load_robot()
LASER = (ROBOT.laser_pose[0], ROBOT.laser_pose[1], ROBOT.laser_pose[3])
ANGLES = -1.39626336098 + 0.00409061554819 * np.arange(683)


def scan_with(points_base):
    """A scan (REP 117: +Inf = no return) whose returns are the given base_link points."""
    ranges = np.full(683, np.inf)
    for x, y in points_base:
        lx, ly = x - LASER[0], y - LASER[1]
        k = int(np.argmin(np.abs(ANGLES - math.atan2(ly, lx))))
        ranges[k] = math.hypot(lx, ly)
    return ranges


def ahead(points, direction=0.0, **kw):
    kw.setdefault('stop_distance', 0.15)
    return safety.obstacle_ahead(scan_with(points), ANGLES, LASER, ROBOT.footprint, direction, range_min=0.05,
                                 range_max=5.0, **kw)


def test_obstacle_ahead_closer_than_stop_distance_stops():
    front = ROBOT.footprint[2]
    r = ahead([(front + 0.10, 0.0)])
    assert r.blocked and r.distance == pytest.approx(0.10, abs=0.002)
    assert 'ahead' in r.describe()
    assert not ahead([(front + 0.30, 0.0)]).blocked


def test_obstacles_beside_or_behind_the_direction_of_travel_do_not_stop():
    front = ROBOT.footprint[2]
    assert not ahead([(front + 0.05, ROBOT.footprint[3] + 0.08)]).blocked, 'beside the corridor'
    assert ahead([(front + 0.05, ROBOT.footprint[3] - 0.01)]).blocked, 'inside the corridor edge'
    assert not ahead([(front + 0.05, 0.0)], direction=math.pi).blocked, 'reversing away from it'


def test_a_planned_stop_before_the_obstacle_is_not_blocked():
    front = ROBOT.footprint[2]
    assert not ahead([(front + 0.10, 0.0)], remaining=0.05).blocked  # stops 0.05 m short of it
    assert ahead([(front + 0.10, 0.0)], remaining=0.09).blocked  # would stop 0.01 m short: less than 0.03


def test_invalid_returns_are_ignored():
    ranges = np.full(683, np.nan)
    ranges[341] = 0.01  # below range_min
    ranges[342] = -np.inf
    r = safety.obstacle_ahead(ranges, ANGLES, LASER, ROBOT.footprint, 0.0, 0.15, range_min=0.05, range_max=5.0)
    assert not r.blocked and r.distance == math.inf
    with pytest.raises(ValueError, match='683 ranges'):
        safety.obstacle_ahead(ranges, ANGLES[:5], LASER, ROBOT.footprint, 0.0, 0.15)


def test_progress_monitor_fails_with_a_reason_after_the_timeout():
    m = ProgressMonitor(timeout_s=10.0, min_progress=0.05)
    for t in range(0, 50):
        assert m.update(float(t), 5.0 - 0.1 * t) is None  # steady progress
    for t in range(50, 60):
        assert m.update(float(t), 0.1) is None
    reason = m.update(60.5, 0.1)
    assert reason is not None and 'no progress for 10.0 s' in reason


def test_tracking_log_csv_round_trip(tmp_path):
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    ctl = make_controller(path, params=FollowerParams(controller='pursuit'))
    log = TrackingLog(path)
    poses = [(0.0, 0.0, 0.0), (0.5, 0.05, 0.1), (1.1, 0.5, 1.5), (0.9, 0.8, 1.6)]
    for t, pose in enumerate(poses):
        cmd = ctl.compute(pose, float(t))
        log.add(float(t), pose, cmd, target=(1.0, 0.0))
    out = tmp_path / 'track.csv'
    log.write_csv(out)
    header = out.read_text().splitlines()[0].split(',')
    assert tuple(header) == COLUMNS
    data = read_csv(out)
    assert np.allclose(data['time'], [0, 1, 2, 3])
    assert np.allclose(data['position_error'], [0.0, 0.05, 0.1, 0.1], atol=1e-6)
    assert np.allclose(data['desired_x'], [0.0, 0.5, 1.0, 1.0], atol=1e-6)
    assert np.allclose(data['orientation_error'], [0.0, 0.1, 1.5 - math.pi / 2, 1.6 - math.pi / 2], atol=1e-6)
    assert np.allclose(data['target_x'], 1.0)
    s = log.summary()
    assert s['samples'] == 4 and s['max_position_error'] == pytest.approx(0.1, abs=1e-6)
    bad = tmp_path / 'bad.csv'
    bad.write_text('time,x\n0,1\n')
    with pytest.raises(ValueError, match='missing column'):
        read_csv(bad)
