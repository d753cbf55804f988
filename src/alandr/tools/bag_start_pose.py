# SPDX-License-Identifier: BSD-3-Clause
"""bag_start_pose: print a bag's robot start pose in world as a YAML list [x, y, yaw] (for SLAM's initial_pose).

    rosrun alandr bag_start_pose FILE.bag [--x=X --y=Y --yaw=YAW] [--default-x=-2.7 --default-y=-2.0 --default-yaw=0.5]

The pose is --x/--y/--yaw when all three are given (non-empty), else the first /sim/start_pose of the bag, else the
defaults (the simulator's default start pose); stderr says which. launch/replay_slam.launch reads the output with
<param type="yaml" command="...">. Exits 1 with a message when the bag cannot be read (an unindexed one: it names
rosbag reindex) or a value is not a number.
"""
import argparse
import sys

from alandr.figures.geometry import yaw_from_quaternion
from alandr.tools.replay_slam import open_bag


def start_pose_from_bag(path, topic='/sim/start_pose'):
    """(x, y, yaw) of the first message on topic, or None when the bag has none; ValueError when unreadable."""
    import rosbag
    with open_bag(path) as bag:
        try:
            for _, msg, _ in bag.read_messages(topics=[topic]):
                p = msg.pose.position
                return (p.x, p.y, yaw_from_quaternion(msg.pose.orientation))
        except rosbag.ROSBagException as err:
            raise ValueError(f'{path}: cannot read bag: {err}') from err
    return None


def choose(bag, given, default):
    """given / default: (x, y, yaw) of strings or numbers, '' = unset. Returns ((x, y, yaw), source text)."""
    if all(str(v).strip() != '' for v in given):
        return tuple(float(v) for v in given), 'arguments'
    pose = start_pose_from_bag(bag)
    if pose is not None:
        return pose, f'{bag} /sim/start_pose'
    return tuple(float(v) for v in default), 'defaults (the bag has no /sim/start_pose)'


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag')
    for name, default in (('x', -2.7), ('y', -2.0), ('yaw', 0.5)):
        parser.add_argument(f'--{name}', default='')
        parser.add_argument(f'--default-{name}', default=str(default))
    args = parser.parse_args(argv)
    try:
        pose, source = choose(args.bag, (args.x, args.y, args.yaw),
                              (args.default_x, args.default_y, args.default_yaw))
    except ValueError as err:
        print(f'bag_start_pose: {err}', file=sys.stderr)
        return 1
    print(f'bag_start_pose: start pose ({pose[0]:.4f}, {pose[1]:.4f}, {pose[2]:.4f}) from {source}', file=sys.stderr)
    print('[%.6f, %.6f, %.6f]' % pose)
    return 0


if __name__ == '__main__':
    sys.exit(main())
