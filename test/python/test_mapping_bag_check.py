# SPDX-License-Identifier: BSD-3-Clause
"""The bag check of replay_slam (alandr.mapping.bag_check, alandr.tools.replay_slam): the fixture
test/data/scene1_drive.bag is replayable; bad copies of it made here with the rosbag API are refused with a message
naming what is missing, and `replay_slam` exits 2 on them without starting a launch. No master."""
import pathlib
import sys

import pytest

from alandr.mapping.bag_check import BAD_BAG, FAILED, OK, BagSummary, ReplayFrames, check_bag, replay_verdict, tf_chain
from alandr.tools import bag_start_pose, replay_slam

TOP = pathlib.Path(__file__).resolve().parents[2]
GOOD = TOP / 'test' / 'data' / 'scene1_drive.bag'
sys.path.insert(0, str(TOP / 'test' / 'ros'))
from bad_bags import make_bad_bags  # noqa: E402

TF = {'base_link': 'odom', 'laser': 'base_link', 'odom': 'map', 'map': 'world'}
TOPICS = {'/scan': ('sensor_msgs/LaserScan', 10), '/tf': ('tf2_msgs/TFMessage', 20)}


@pytest.fixture(scope='module')
def bad(tmp_path_factory):
    return make_bad_bags(GOOD, tmp_path_factory.mktemp('bags'), duration_s=15.0)


def test_tf_chain_follows_parents_and_stops_at_loops():
    assert tf_chain(TF, 'odom', 'laser') == ['laser', 'base_link', 'odom']
    assert tf_chain(TF, 'laser', 'laser') == ['laser']
    assert tf_chain(TF, 'base_link', 'odom') is None
    assert tf_chain({'a': 'b', 'b': 'a'}, 'c', 'a') is None


def test_check_bag_on_summaries():
    assert check_bag(BagSummary('b.bag', TOPICS, TF, 'laser')) == []
    assert check_bag(BagSummary('b.bag', {'/map': ('nav_msgs/OccupancyGrid', 0)})) == ['b.bag: the bag has no messages']
    # a chain through map does not count: the replay drops the bag's transforms touching map
    problems = check_bag(BagSummary('b.bag', TOPICS, {'base_link': 'map', 'odom': 'map', 'laser': 'base_link'},
                                    'laser'))
    assert len(problems) == 1 and 'no transform odom -> base_link' in problems[0], problems
    problems = check_bag(BagSummary('b.bag', TOPICS, TF, 'laser'), ReplayFrames(base_frame='base_footprint'))
    assert [p.split(' (')[0] for p in problems] == ['b.bag: no transform odom -> base_footprint',
                                                    'b.bag: no transform base_footprint -> laser'], problems
    wrong = dict(TOPICS, **{'/scan': ('sensor_msgs/PointCloud2', 10)})
    assert check_bag(BagSummary('b.bag', wrong, TF, 'laser')) == [
        'b.bag: /scan is sensor_msgs/PointCloud2, not sensor_msgs/LaserScan']


def test_replay_verdict():
    assert replay_verdict(100, 60, 500, 0.5)[0] == OK
    assert replay_verdict(100, 40, 500, 0.5)[0] == FAILED
    assert replay_verdict(100, 0, 0, 0.0)[0] == FAILED
    status, message = replay_verdict(100, 90, 0, 0.5)
    assert status == FAILED and 'no known cell' in message


def test_fixture_is_replayable():
    assert replay_slam.check_bag_file(GOOD)[1] == []
    summary = replay_slam.read_bag_summary(GOOD)
    assert summary.topics['/scan'] == ('sensor_msgs/LaserScan', 747)
    assert summary.scan_frame == 'laser'
    assert tf_chain(summary.tf_parents, 'odom', 'laser') == ['laser', 'base_link', 'odom']


@pytest.mark.parametrize('name, expected', [
    ('empty', ['the bag has no messages']),
    ('no_scan', ['no messages on /scan (sensor_msgs/LaserScan); the bag has /clock (']),
    ('scan_no_tf', ['no messages on /tf or /tf_static: the replay needs odom -> base_link (odometry) and '
                    'base_link -> the laser frame']),
    ('no_laser_tf', ['no transform base_link -> laser (the frame of the scans on /scan) in /tf or /tf_static']),
    ('truncated', ['the bag is not indexed (a recording that was cut off?): run `rosbag reindex']),
])
def test_bad_bags_are_refused_naming_what_is_missing(bad, name, expected):
    problems = replay_slam.check_bag_file(bad[name])[1]
    assert len(problems) == len(expected), problems
    for p, e in zip(problems, expected):
        assert p.startswith(f'{bad[name]}: {e}'), p


def test_tf_short_passes_the_check(bad):
    """tf in the first 10 s only (of 15 here, of 75 in test/ros/replay_bad_bags.test): replayable on paper; the
    replay itself fails it there (too few scans integrated)."""
    assert replay_slam.check_bag_file(bad['tf_short'])[1] == []


@pytest.mark.parametrize('name', ['empty', 'no_scan', 'scan_no_tf', 'truncated'])
def test_replay_slam_exits_2_before_any_launch(bad, name, capsys, monkeypatch):
    monkeypatch.setattr(replay_slam.subprocess, 'call', lambda *a, **k: pytest.fail('a launch was started'))
    assert replay_slam.main([str(bad[name]), 'rate:=5']) == BAD_BAG
    err = capsys.readouterr().err
    assert f'replay_slam: {bad[name]}: ' in err and 'bag refused, nothing replayed (exit status 2)' in err, err


def test_replay_slam_usage_errors(capsys):
    assert replay_slam.main([]) == BAD_BAG
    assert replay_slam.main(['rate:=3']) == BAD_BAG
    assert replay_slam.main([str(GOOD), 'rate=3']) == BAD_BAG
    assert 'rosrun alandr replay_slam BAG' in capsys.readouterr().err


def test_bag_start_pose_names_rosbag_reindex(bad, capsys):
    assert bag_start_pose.main([str(bad['truncated'])]) == 1
    assert f'rosbag reindex {bad["truncated"]}' in capsys.readouterr().err
