# SPDX-License-Identifier: BSD-3-Clause
"""slam_recorder: records a mapping run; writes <~out_dir>/map.png, trajectory.png, trajectory.csv and the map in
map_server format (as map_saver writes it) when the route is done or at shutdown. Its topics, service and
parameters: docs/ros_api.md#slam_recorder.
"""
import math
import os
import threading

import rospy
import tf2_ros
from nav_msgs.msg import Odometry
from nav_msgs.srv import GetMap
from std_msgs.msg import Bool, String

from alandr.figures.geometry import yaw_from_quaternion
from alandr.mapping.map_files import OccupancyMap, crop_to_known, map_quality, save_map
from alandr.mapping.plots import save_map_png, save_trajectory_png
from alandr.sim.world import load_world


def main():
    rospy.init_node('slam_recorder')
    out_dir = rospy.get_param('~out_dir')
    world = rospy.get_param('~world_frame', 'world')
    base = rospy.get_param('~base_frame', 'base_link')
    period = float(rospy.get_param('~sample_period', 0.2))
    exit_when_written = bool(rospy.get_param('~exit_when_written', True))
    os.makedirs(out_dir, exist_ok=True)
    world_path = rospy.get_param('~world', '')
    world_file = None
    if world_path:
        try:
            world_file = load_world(world_path)
        except (OSError, ValueError) as e:
            rospy.logerr('slam_recorder: ~world: %s', e)
    map_dir = rospy.get_param('~map_dir', '')
    map_name = rospy.get_param('~map_name', '') or (world_file.name if world_file is not None else 'map')
    map_base = os.path.join(map_dir, map_name) if map_dir else ''
    crop_margin = int(rospy.get_param('~map_crop_margin', 5))
    occupied, free = int(rospy.get_param('~map_occupied', 65)), int(rospy.get_param('~map_free', 25))
    saved_pub = rospy.Publisher('~map_saved', String, queue_size=1, latch=True)
    buf = tf2_ros.Buffer(rospy.Duration(120.0))
    tf2_ros.TransformListener(buf)
    lock = threading.Lock()
    pending, slam, truth = [], [], []
    state = {'last': None, 'done': False, 'written': False, 'grid': None, 'grid_t': None}

    def fetch_map(timeout):
        try:
            rospy.wait_for_service('dynamic_map', timeout=timeout)
            state['grid'] = rospy.ServiceProxy('dynamic_map', GetMap)().map
        except (rospy.ROSException, rospy.ServiceException) as e:
            rospy.logwarn_throttle(30.0, 'slam_recorder: no map from dynamic_map: %s' % e)

    def on_truth(msg):
        t = msg.header.stamp
        if state['last'] is None or (t - state['last']).to_sec() >= period:
            state['last'] = t
            p = msg.pose.pose
            with lock:
                pending.append((t, (p.position.x, p.position.y, yaw_from_quaternion(p.orientation))))

    def on_done(msg):
        state['done'] = state['done'] or msg.data

    def drain(final):
        with lock:
            batch = list(pending)
            del pending[:]
        for t, gt in batch:
            try:
                tr = buf.lookup_transform(world, base, t)
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
                if not final and (rospy.Time.now() - t).to_sec() < 2.0:
                    with lock:
                        pending.append((t, gt))
                continue
            tt = tr.transform
            slam.append((tt.translation.x, tt.translation.y, yaw_from_quaternion(tt.rotation)))
            truth.append(gt)

    def write(fetch=True):
        if state['written']:
            return
        state['written'] = True
        drain(True)
        with open(os.path.join(out_dir, 'trajectory.csv'), 'w') as f:
            f.write('x,y,theta,gt_x,gt_y,gt_theta\n')
            for s, g in zip(slam, truth):
                f.write('%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n' % (s + g))
        stats = save_trajectory_png(slam, truth, os.path.join(out_dir, 'trajectory.png'))
        rospy.loginfo('slam_recorder: %s', stats)
        if fetch:
            fetch_map(5.0)
        grid = state['grid']  # at shutdown (e.g. the simulator's duration ended): the last map fetched
        if grid is None:
            rospy.logerr('slam_recorder: no map was received from dynamic_map: map.png%s not written',
                         ' and %s.yaml' % map_base if map_base else '')
        else:
            import numpy as np
            cells = np.array(grid.data, dtype=np.int8).reshape(grid.info.height, grid.info.width)
            save_map_png(cells, os.path.join(out_dir, 'map.png'))
            if map_base:
                save_map_file(grid, cells)
        rospy.loginfo('slam_recorder: wrote map.png, trajectory.png, trajectory.csv to %s', out_dir)

    def save_map_file(grid, cells):
        o = grid.info.origin
        origin = (o.position.x, o.position.y, yaw_from_quaternion(o.orientation))
        if crop_margin >= 0:
            cells, origin = crop_to_known(cells, grid.info.resolution, origin, crop_margin)
        try:
            path = save_map(OccupancyMap(cells, grid.info.resolution, origin), map_base, occupied, free).yaml
        except (OSError, ValueError) as e:
            rospy.logerr('slam_recorder: cannot write the map %s.yaml: %s', map_base, e)
            return
        rospy.loginfo('slam_recorder: saved a %d x %d map at %.3f m/cell to %s (frame %s)', cells.shape[1],
                      cells.shape[0], grid.info.resolution, path, grid.header.frame_id)
        if world_file is not None:
            try:  # world -> map is static (identity when slam_node starts at the known start pose)
                tr = buf.lookup_transform(world, grid.header.frame_id, rospy.Time(0))
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as e:
                rospy.logwarn('slam_recorder: no tf %s -> %s, map quality not measured: %s', world,
                              grid.header.frame_id, e)
            else:
                tx, ty = tr.transform.translation.x, tr.transform.translation.y
                tyaw = yaw_from_quaternion(tr.transform.rotation)
                c, s = math.cos(tyaw), math.sin(tyaw)
                in_world = (tx + c * origin[0] - s * origin[1], ty + s * origin[0] + c * origin[1], tyaw + origin[2])
                rospy.loginfo('slam_recorder: map against %s: %s', world_path,
                              map_quality(world_file, cells, grid.info.resolution, in_world, occupied=occupied,
                                          free=free))
        saved_pub.publish(String(data=str(path)))

    rospy.Subscriber('ground_truth', Odometry, on_truth, queue_size=100)
    rospy.Subscriber(rospy.get_param('~done_topic', 'route_driver/done'), Bool, on_done, queue_size=1)
    rospy.on_shutdown(lambda: write(False))
    while not rospy.is_shutdown():
        try:
            rospy.sleep(0.5)
        except rospy.ROSInterruptException:
            break
        drain(False)
        now = rospy.Time.now()
        if state['grid_t'] is None or (now - state['grid_t']).to_sec() >= 10.0:
            state['grid_t'] = now
            fetch_map(0.5)
        if state['done']:
            try:
                rospy.sleep(1.0)
            except rospy.ROSInterruptException:
                pass  # shutting down: write what was recorded all the same
            write()
            if exit_when_written:
                rospy.signal_shutdown('mapping run recorded')
