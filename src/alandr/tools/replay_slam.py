# SPDX-License-Identifier: BSD-3-Clause
"""replay_slam: replay a bag into SLAM (launch/replay_slam.launch) and exit with the replay's status.

    rosrun alandr replay_slam BAG [NAME:=VALUE ...]

NAME:=VALUE are replay_slam.launch's arguments (out_dir, rate, ground_truth, start_x, start_y, start_yaw, map_name,
odom_frame, base_frame, min_scan_fraction). The bag is checked first (alandr.mapping.bag_check: messages on /scan, tf
odom_frame -> base_frame and base_frame -> the scans' frame) and refused with a message naming what is missing;
then the launch runs (like roslaunch, on ROS_MASTER_URI, starting a master when none answers) and bag_replay writes
its result to a status file that this command reads (roslaunch itself exits 0 when a required node fails).
Exit status: 0 the map was saved and SLAM integrated at least min_scan_fraction (0.5) of the bag's scans; 1 the
replay failed (too few scans integrated, no map, the launch did not start: the message says which); 2 the bag was
refused or an argument is bad.
"""
import json
import os
import pathlib
import subprocess
import sys
import tempfile

from alandr.mapping.bag_check import BAD_BAG, FAILED, TF_TOPICS, BagSummary, ReplayFrames, check_bag, tf_chain
from alandr.mapping.bag_check import unindexed_message


def open_bag(path):
    """rosbag.Bag(path) for reading; ValueError naming the file and the fix (rosbag reindex) when it cannot be read."""
    import rosbag
    try:
        return rosbag.Bag(str(path))
    except rosbag.ROSBagUnindexedException as err:
        raise ValueError(unindexed_message(path)) from err
    except (rosbag.ROSBagException, OSError) as err:
        raise ValueError(f'{path}: cannot read the bag: {err}') from err


def read_bag_summary(path, frames=ReplayFrames()):
    """BagSummary of the bag: topics and counts (from the index), the first scan's frame, and the tf tree read until
    the chains the replay needs are found (or to the end). ValueError when the bag cannot be read."""
    import rosbag
    with open_bag(path) as bag:
        summary = BagSummary(str(path), {t: (i.msg_type, i.message_count)
                                         for t, i in bag.get_type_and_topic_info().topics.items()})
        try:
            for _, msg, _ in bag.read_messages(topics=[frames.scan_topic]):
                summary.scan_frame = getattr(getattr(msg, 'header', None), 'frame_id', '').lstrip('/')
                break
            parents = summary.tf_parents
            for _, msg, _ in bag.read_messages(topics=list(TF_TOPICS)):
                for t in getattr(msg, 'transforms', ()):
                    parents[t.child_frame_id.lstrip('/')] = t.header.frame_id.lstrip('/')
                if (tf_chain(parents, frames.odom_frame, frames.base_frame)
                        and (not summary.scan_frame or tf_chain(parents, frames.base_frame, summary.scan_frame))):
                    break
        except rosbag.ROSBagException as err:
            raise ValueError(f'{path}: cannot read the bag\'s messages: {err}') from err
    return summary


def check_bag_file(path, frames=ReplayFrames()):
    """(BagSummary or None when unreadable, problems): problems [] when the bag can be replayed, else messages naming
    what is missing."""
    try:
        summary = read_bag_summary(path, frames)
    except ValueError as err:
        return None, [str(err)]
    return summary, check_bag(summary, frames)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ('-h', '--help') or argv[0].count(':=') or any(':=' not in a for a in argv[1:]):
        print(__doc__, file=sys.stderr)
        return BAD_BAG
    bag = pathlib.Path(argv[0]).absolute()
    args = dict(a.split(':=', 1) for a in argv[1:])
    frames = ReplayFrames(odom_frame=args.get('odom_frame', 'odom'), base_frame=args.get('base_frame', 'base_link'))
    _, problems = check_bag_file(bag, frames)
    if problems:
        for p in problems:
            print(f'replay_slam: {p}', file=sys.stderr)
        print(f'replay_slam: bag refused, nothing replayed (exit status {BAD_BAG})', file=sys.stderr)
        return BAD_BAG
    with tempfile.TemporaryDirectory(prefix='replay_slam_') as tmp:
        status_file = os.path.join(tmp, 'status.json')
        cmd = ['roslaunch', 'alandr', 'replay_slam.launch', f'bag:={bag}', f'status_file:={status_file}'] + argv[1:]
        try:
            code = subprocess.call(cmd)
        except KeyboardInterrupt:
            code = None
        if not os.path.isfile(status_file):
            print(f'replay_slam: the replay ended without a result (roslaunch exit status {code}): failed',
                  file=sys.stderr)
            return FAILED
        with open(status_file) as f:
            result = json.load(f)
    print(f'replay_slam: {result["message"]} (exit status {result["status"]})',
          file=sys.stderr if result['status'] else sys.stdout)
    return int(result['status'])
