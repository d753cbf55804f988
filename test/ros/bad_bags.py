# SPDX-License-Identifier: BSD-3-Clause
"""Bags that replay_slam must refuse or fail, made from a good one (test/data/scene1_drive.bag) with the rosbag API:
used by test/python/test_mapping_bag_check.py and test/ros/check_replay_bad_bags.py."""
import pathlib

import genpy
import rosbag


def filtered_copy(good, out, keep, t_end=float('inf')):
    """out: the messages of good up to bag time t_end (s) for which keep(topic, t) holds."""
    with rosbag.Bag(str(good)) as src, rosbag.Bag(str(out), 'w') as dst:
        end = genpy.Time.from_sec(t_end) if t_end != float('inf') else None
        for topic, msg, t in src.read_messages(raw=True, end_time=end):
            if keep(topic, t.to_sec()):
                dst.write(topic, msg, t, raw=True)
    return out


def make_bad_bags(good, out_dir, duration_s=None):
    """{name: path} of bags in out_dir: empty, no_scan (all but /scan), scan_no_tf (no /tf, /tf_static), no_laser_tf
    (/tf only: base_link -> laser is in /tf_static), truncated (the first half of the file: unindexed), tf_short
    (tf only in the first 10 s: passes the check, but SLAM can integrate few scans). duration_s: keep only the
    first duration_s of the good bag (None: all of it)."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with rosbag.Bag(str(good)) as bag:
        t0 = bag.get_start_time()
    t_end = t0 + duration_s if duration_s is not None else float('inf')
    bags = {'empty': out_dir / 'empty.bag'}
    rosbag.Bag(str(bags['empty']), 'w').close()
    for name, keep in (('no_scan', lambda topic, t: topic != '/scan'),
                       ('scan_no_tf', lambda topic, t: topic not in ('/tf', '/tf_static')),
                       ('no_laser_tf', lambda topic, t: topic != '/tf_static'),
                       ('tf_short', lambda topic, t: topic not in ('/tf', '/clock') or t < t0 + 10.0)):
        bags[name] = filtered_copy(good, out_dir / f'{name}.bag', keep, t_end)
    data = pathlib.Path(good).read_bytes()
    bags['truncated'] = out_dir / 'truncated.bag'
    bags['truncated'].write_bytes(data[:len(data) // 2])
    return bags
