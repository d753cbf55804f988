# SPDX-License-Identifier: BSD-3-Clause
"""render_bag: draw a recorded run (rosbag) as PNGs, without a display and without a ROS master.

    rosrun alandr render_bag FILE.bag --out DIR [--world WORLD.yaml] [--robot config/robot.yaml]

Reads (rosbag Python API) the last /map, every /plan, /ground_truth, the estimate (/slam_out_pose, else /amcl_pose,
else tf map -> odom -> base_link), /sim/block_pose, /sim/start_pose, /sim/collisions, /task/state, the last /scan
and /tf_static (world -> map, base_link -> laser). Writes DIR/mission.png (map, plans, driven paths, footprints,
block, drop-off, table), DIR/scan.png (the last scan on the map at the estimated pose), DIR/localisation.png
(estimate vs ground truth over time), DIR/tracking.png (driven path vs plans over time), DIR/map.png; prints each
file and, on its last line, the summary as JSON (alandr.figures.mission.summarize). The world file (drop-off,
table, block size, outlines): --world, else the "world" key of a result.json beside the bag, else
worlds/scene1.yaml. Exits 1 with a message for a missing or unreadable bag or world file, 2 for bad arguments.
"""
import argparse
import json
import pathlib
import sys

import numpy as np

from alandr.figures.geometry import compose, interpolate, inverse, transform_points, yaw_from_quaternion
from alandr.figures.mission import MissionData, Scan, laser_pose_from_robot, render
from alandr.mapping.map_files import OccupancyMap
from alandr.robot import DEFAULT_FILE as ROBOT_FILE, load_robot
from alandr.sim.world import PACKAGE, load_world

DEFAULT_WORLD = PACKAGE / 'worlds' / 'scene1.yaml'
TOPICS = ['/map', '/plan', '/ground_truth', '/slam_out_pose', '/amcl_pose', '/sim/block_pose', '/sim/start_pose',
          '/sim/collisions', '/task/state', '/scan', '/tf_static']


def pose2d(p):
    """(x, y, yaw) of a geometry_msgs/Pose."""
    return (p.position.x, p.position.y, yaw_from_quaternion(p.orientation))


def tf2d(t):
    """(x, y, yaw) of a geometry_msgs/Transform."""
    return (t.translation.x, t.translation.y, yaw_from_quaternion(t.rotation))


def grid_from_msg(msg):
    """nav_msgs/OccupancyGrid -> OccupancyMap (unrotated origin assumed)."""
    info = msg.info
    if isinstance(msg.data, (bytes, bytearray)):
        data = np.frombuffer(msg.data, dtype=np.int8)
    else:
        data = np.asarray(msg.data, dtype=np.int8)
    return OccupancyMap(data.reshape(info.height, info.width), info.resolution,
                        (info.origin.position.x, info.origin.position.y))


def _tf_track(buffer_rows, parent, child):
    """Track (t, x, y, yaw) of child in parent from rows (t, parent, child, pose)."""
    return np.array([(t,) + p for t, a, b, p in buffer_rows if a == parent and b == child]).reshape(-1, 4)


def read_bag(path, map_frame='map', world_frame='world', base_frame='base_link', robot=None):
    """Read a bag into MissionData; raises ValueError naming the file when it cannot be read."""
    import rosbag
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f'{path}: no such bag file')
    try:
        bag = rosbag.Bag(str(path))
    except (rosbag.ROSBagException, OSError) as err:
        raise ValueError(f'{path}: cannot read bag: {err}') from err
    robot = robot or load_robot()
    topics = set(bag.get_type_and_topic_info().topics)
    wanted = [t for t in TOPICS if t in topics]
    need_tf = '/slam_out_pose' not in topics and '/amcl_pose' not in topics
    if need_tf and '/tf' in topics:
        wanted.append('/tf')
    truth, slam, amcl, block, plans, states, tf_rows = [], [], [], [], [], [], []
    last_map = last_scan = start = collisions = None
    statics = {}
    with bag:
        t0, t1 = bag.get_start_time(), bag.get_end_time()
        for topic, msg, t in bag.read_messages(topics=wanted):
            ts = t.to_sec()
            if topic == '/ground_truth':
                truth.append((msg.header.stamp.to_sec(),) + pose2d(msg.pose.pose))
            elif topic == '/slam_out_pose':
                slam.append((msg.header.stamp.to_sec(),) + pose2d(msg.pose))
            elif topic == '/amcl_pose':
                amcl.append((msg.header.stamp.to_sec(),) + pose2d(msg.pose.pose))
            elif topic == '/sim/block_pose':
                block.append((msg.header.stamp.to_sec(),) + pose2d(msg.pose))
            elif topic == '/plan':
                plans.append((ts, msg.header.frame_id, [(p.pose.position.x, p.pose.position.y) for p in msg.poses]))
            elif topic == '/task/state':
                states.append((ts, msg.data))
            elif topic == '/sim/collisions':
                collisions = int(msg.data)
            elif topic == '/sim/start_pose':
                start = pose2d(msg.pose)
            elif topic == '/map':
                last_map = msg
            elif topic == '/scan':
                last_scan = msg
            elif topic in ('/tf_static', '/tf'):
                for tr in msg.transforms:
                    row = (tr.header.stamp.to_sec(), tr.header.frame_id, tr.child_frame_id, tf2d(tr.transform))
                    if topic == '/tf_static':
                        statics[(row[1], row[2])] = row[3]
                    else:
                        tf_rows.append(row)
    T_world_map = statics.get((world_frame, map_frame))
    if T_world_map is None and (map_frame, world_frame) in statics:
        T_world_map = inverse(statics[(map_frame, world_frame)])
    T_world_map = T_world_map or (0.0, 0.0, 0.0)
    if slam:
        estimate, source = slam, 'SLAM (/slam_out_pose)'
    elif amcl:
        estimate, source = amcl, 'localiser (/amcl_pose)'
    else:
        estimate, source = _compose_tf(tf_rows, map_frame, 'odom', base_frame), 'tf map -> base_link'
    T_map_world = inverse(T_world_map)
    map_plans = []
    for ts, frame, pts in plans:
        if not pts:
            continue
        if frame.lstrip('/') == world_frame:
            pts = transform_points(T_map_world, pts)
        map_plans.append((ts, pts))
    scan = None
    laser_frame = last_scan.header.frame_id.lstrip('/') if last_scan is not None else 'laser'
    laser = statics.get((base_frame, laser_frame))
    if laser is None:
        laser = laser_pose_from_robot(robot)
    if last_scan is not None:
        n = len(last_scan.ranges)
        angles = last_scan.angle_min + last_scan.angle_increment * np.arange(n)
        scan = Scan(last_scan.header.stamp.to_sec(), angles, np.asarray(last_scan.ranges, dtype=float),
                    last_scan.range_min, last_scan.range_max)
    return MissionData(map=grid_from_msg(last_map) if last_map is not None else None, plans=map_plans,
                       truth=np.array(truth).reshape(-1, 4), estimate=np.array(estimate).reshape(-1, 4),
                       estimate_source=source if len(estimate) else '', block=np.array(block).reshape(-1, 4),
                       start_pose=start, T_world_map=T_world_map, laser_in_base=laser, last_scan=scan,
                       task_states=states, collisions=collisions, start_time=t0, end_time=t1)


def _compose_tf(rows, map_frame, odom_frame, base_frame):
    """map -> base_link at each odom -> base_link stamp, from the latest map -> odom (interpolated)."""
    map_odom = _tf_track(rows, map_frame, odom_frame)
    odom_base = _tf_track(rows, odom_frame, base_frame)
    if len(map_odom) == 0 or len(odom_base) == 0:
        return []
    mo = interpolate(map_odom, odom_base[:, 0])
    out = []
    for row, m in zip(odom_base, mo):
        if np.isfinite(m[0]):
            out.append((row[0],) + compose(tuple(m), tuple(row[1:4])))
    return out


def world_for(bag_path, world_arg=None):
    """The world file: the argument, else result.json's "world" beside the bag, else worlds/scene1.yaml."""
    if world_arg:
        return world_arg
    result = pathlib.Path(bag_path).with_name('result.json')
    if result.is_file():
        try:
            w = json.loads(result.read_text()).get('world')
            if w:
                return w
        except (ValueError, AttributeError):
            pass
    return str(DEFAULT_WORLD)


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def render_bag(bag, out_dir, world=None, robot_file=ROBOT_FILE, data=None):
    """Read the bag (unless data, its MissionData, is given) and write its PNGs; returns (files, summary with
    'world' and 'bag')."""
    robot = load_robot(robot_file)
    world_path = world_for(bag, world)
    w = load_world(world_path)
    if data is None:
        data = read_bag(bag, robot=robot)
    files, summary = render(data, out_dir, world=w, footprint=robot.footprint)
    summary.update(bag=str(bag), world=str(w.path))
    return files, _jsonable(summary)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag', help='rosbag file')
    parser.add_argument('--out', required=True, help='directory for the PNGs')
    parser.add_argument('--world', default=None, help='world file (default: see above)')
    parser.add_argument('--robot', default=str(ROBOT_FILE), help='robot geometry (footprint, laser pose)')
    args = parser.parse_args(argv)
    try:
        files, summary = render_bag(args.bag, args.out, args.world, args.robot)
    except ValueError as err:
        print(f'render_bag: {err}', file=sys.stderr)
        return 1
    for f in files:
        print(f'render_bag: wrote {f}')
    print(json.dumps(summary, sort_keys=True))
    return 0


if __name__ == '__main__':
    sys.exit(main())
