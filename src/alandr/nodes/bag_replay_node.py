# SPDX-License-Identifier: BSD-3-Clause
"""bag_replay: the helper of launch/replay_slam.launch. Checks the bag, passes its tf and scans on without the
transforms the replayed SLAM makes itself, and saves the map SLAM built when the bag has been played; exits 0 (map
saved), 1 (the replay failed: too few scans integrated, no map) or 2 (the bag was refused before playing), the codes
of alandr.mapping.bag_check. Its topics, services and parameters: docs/ros_api.md#bag_replay; docs/slam.md.
"""
import collections
import json
import os
import sys
import threading
import time

import numpy as np
import rosgraph
import rospy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.srv import GetMap
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_srvs.srv import SetBool
from tf2_msgs.msg import TFMessage

from alandr.figures.draw import draw_map
from alandr.figures.geometry import localisation_errors, yaw_from_quaternion
from alandr.mapping.bag_check import BAD_BAG, FAILED, ReplayFrames, replay_verdict
from alandr.mapping.map_files import OccupancyMap, save_map
from alandr.tools.replay_slam import check_bag_file


def _pose_row(stamp, pose):
    return (stamp.to_sec(), pose.position.x, pose.position.y, yaw_from_quaternion(pose.orientation))


class Relay:
    """Passes the bag's tf on without the transforms touching map_frame, and each scan after the tf of its time."""

    def __init__(self, map_frame, base_frame, max_held):
        self.map_frame = map_frame
        self.base_frame = base_frame
        self.children = set()
        self.max_held = max_held
        self.static = {}
        self.dropped = set()
        self.lock = threading.Lock()
        self.held = collections.deque()
        self.tf_stamp = None
        self.last_scan = None
        self.scans = 0
        self.flush_all = False
        self.tf_pub = rospy.Publisher('/tf', TFMessage, queue_size=100)
        self.static_pub = rospy.Publisher('/tf_static', TFMessage, queue_size=10, latch=True)
        self.scan_pub = rospy.Publisher('scan', LaserScan, queue_size=50)

    def subscribe(self):
        """Subscribe to the player's topics; returns {bag topic: subscriber}."""
        return {'/tf': rospy.Subscriber(rospy.get_param('~tf_in', 'bag/tf'), TFMessage, self.on_tf, queue_size=500),
                '/tf_static': rospy.Subscriber(rospy.get_param('~tf_static_in', 'bag/tf_static'), TFMessage,
                                               self.on_static, queue_size=10),
                '/scan': rospy.Subscriber(rospy.get_param('~scan_in', 'bag/scan'), LaserScan, self.on_scan,
                                          queue_size=100)}

    def keep(self, t):
        frames = (t.header.frame_id.lstrip('/'), t.child_frame_id.lstrip('/'))
        if self.map_frame in frames:
            if frames not in self.dropped:
                self.dropped.add(frames)
                rospy.loginfo('bag_replay: not replaying the bag\'s %s -> %s (the replayed SLAM publishes it)',
                              *frames)
            return False
        return True

    def on_tf(self, msg):
        kept = [t for t in msg.transforms if self.keep(t)]
        if kept:
            self.tf_pub.publish(TFMessage(transforms=kept))
            with self.lock:
                for t in kept:
                    self.children.add(t.child_frame_id.lstrip('/'))
                    if t.child_frame_id.lstrip('/') == self.base_frame and (self.tf_stamp is None
                                                                            or t.header.stamp > self.tf_stamp):
                        self.tf_stamp = t.header.stamp
            self.flush()

    def on_static(self, msg):
        for t in msg.transforms:
            if self.keep(t):
                self.static[t.child_frame_id] = t
        self.static_pub.publish(TFMessage(transforms=list(self.static.values())))
        with self.lock:
            self.children.update(c.lstrip('/') for c in self.static)
        self.flush()

    def on_scan(self, msg):
        with self.lock:
            self.held.append(msg)
        self.flush()

    def ready(self, scan):
        """tf has been passed on for the scan's frame and for base_link (odometry) up to the scan's stamp."""
        return (scan.header.frame_id.lstrip('/') in self.children and self.tf_stamp is not None
                and scan.header.stamp <= self.tf_stamp)

    def flush(self):
        """Pass on the held scans that are ready (all of them once the bag has ended, or when too many wait)."""
        out = []
        with self.lock:
            if self.scan_pub.get_num_connections() == 0 and not self.flush_all:
                return
            while self.held and (self.flush_all or len(self.held) > self.max_held or self.ready(self.held[0])):
                out.append(self.held.popleft())
        for msg in out:
            self.scan_pub.publish(msg)
            self.last_scan = msg.header.stamp
            self.scans += 1


def node_alive(master, name):
    try:
        master.lookupNode(name)
        return True
    except (rosgraph.MasterError, rosgraph.MasterException):
        return False


def keep_clock(last_clock, stop):
    """Publish /clock from the last time at real-time rate until stop is set (the player no longer does)."""
    pub = rospy.Publisher('/clock', Clock, queue_size=10)
    t0, w0 = last_clock['t'] or rospy.Time(0), time.time()
    while not stop.is_set() and not rospy.is_shutdown():
        pub.publish(Clock(clock=t0 + rospy.Duration.from_sec(time.time() - w0)))
        time.sleep(0.01)


class Outcome:
    """Ends the node with a status: logs the message, writes ~status_file, exits with the status."""

    def __init__(self, status_file):
        self.status_file = status_file
        self.info = {'scans_in_bag': None, 'scans_integrated': 0, 'known_cells': None, 'map': None}

    def finish(self, status, message):
        (rospy.loginfo if status == 0 else rospy.logfatal)('bag_replay: %s', message)
        if self.status_file:
            with open(self.status_file, 'w') as f:
                json.dump(dict(self.info, status=status, message=message), f, indent=1, sort_keys=True)
        if status:
            sys.exit(status)
        rospy.signal_shutdown(message)


def main():
    rospy.init_node('bag_replay')
    out_dir = rospy.get_param('~out_dir')
    outcome = Outcome(rospy.get_param('~status_file', ''))
    map_name = rospy.get_param('~map_name', 'map')
    player = rospy.get_param('~player_node', '/replay_player')
    player_timeout = float(rospy.get_param('~player_timeout_s', 60.0))
    catch_up_timeout = float(rospy.get_param('~catch_up_timeout_s', 10.0))
    map_timeout = float(rospy.get_param('~map_timeout_s', 10.0))
    min_fraction = float(rospy.get_param('~min_scan_fraction', 0.5))
    frames = ReplayFrames(odom_frame=rospy.get_param('~odom_frame', 'odom'),
                          base_frame=rospy.get_param('~base_frame', 'base_link'),
                          map_frame=rospy.get_param('~map_frame', 'map'))
    bag, summary = rospy.get_param('~bag', ''), None
    if bag:
        summary, problems = check_bag_file(bag, frames)
        if problems:
            outcome.finish(BAD_BAG, 'bag refused, nothing replayed: ' + '; '.join(problems))
        outcome.info['scans_in_bag'] = summary.topics[frames.scan_topic][1]
    relay = Relay(frames.map_frame, frames.base_frame, int(rospy.get_param('~max_held_scans', 200)))
    last = {'pose': None, 't': None}
    truth, slam = [], []

    def on_pose(msg):
        last['pose'] = msg.header.stamp
        slam.append(_pose_row(msg.header.stamp, msg.pose))

    rospy.Subscriber('/clock', Clock, lambda m: last.__setitem__('t', m.clock), queue_size=10)
    rospy.Subscriber('slam_out_pose', PoseStamped, on_pose, queue_size=50)
    if rospy.get_param('~ground_truth', False):
        rospy.Subscriber('ground_truth', Odometry, lambda m: truth.append(_pose_row(m.header.stamp, m.pose.pose)),
                         queue_size=200)
    master = rosgraph.Master(rospy.get_name())

    deadline = time.time() + player_timeout
    while relay.scan_pub.get_num_connections() == 0 or relay.tf_pub.get_num_connections() == 0:
        if rospy.is_shutdown():
            return
        if time.time() > deadline:
            outcome.finish(FAILED, f'SLAM did not subscribe to scan and /tf within {player_timeout:.0f} s')
        time.sleep(0.1)
    subscribers = relay.subscribe()
    # The player starts paused (rosbag play --pause: unlike --wait-for-subscribers it still answers SIGINT, so a
    # refused bag ends the launch at once); it is started once the relay's subscribers are connected to it.
    pause = player + '/pause_playback'
    playing = [t for t in subscribers if summary is None and t != '/tf_static'
               or summary is not None and summary.topics.get(t, ('', 0))[1]]
    while not all(subscribers[t].get_num_connections() for t in playing) or not node_alive(master, player):
        if rospy.is_shutdown():
            return
        if time.time() > deadline:
            outcome.finish(FAILED, f'the player {player} did not start within {player_timeout:.0f} s, or did not '
                           f'publish {", ".join(playing)} (from {bag or "the bag"})')
        time.sleep(0.1)
    try:
        rospy.wait_for_service(pause, timeout=max(1.0, deadline - time.time()))
        rospy.ServiceProxy(pause, SetBool)(False)
    except (rospy.ROSException, rospy.ServiceException) as err:
        outcome.finish(FAILED, f'cannot start the paused player ({pause}): {err}')
    rospy.loginfo('bag_replay: %s is playing the bag', player)
    while node_alive(master, player) and not rospy.is_shutdown():
        time.sleep(0.2)
    stop = threading.Event()
    threading.Thread(target=keep_clock, args=(last, stop), daemon=True).start()
    with relay.lock:
        relay.flush_all = True
    relay.flush()
    rospy.loginfo('bag_replay: the bag has been played (%d scans passed on, the last at %.2f s)', relay.scans,
                  relay.last_scan.to_sec() if relay.last_scan else float('nan'))
    deadline = time.time() + catch_up_timeout
    while time.time() < deadline and relay.last_scan is not None and (last['pose'] is None
                                                                      or last['pose'] < relay.last_scan):
        time.sleep(0.05)
    try:
        rospy.wait_for_service('dynamic_map', timeout=map_timeout)
        grid = rospy.ServiceProxy('dynamic_map', GetMap)().map
    except (rospy.ROSException, rospy.ServiceException) as err:
        stop.set()
        outcome.finish(FAILED, f'no map from dynamic_map: {err}')
    stop.set()
    info = grid.info
    m = OccupancyMap(np.asarray(grid.data, dtype=np.int8).reshape(info.height, info.width), info.resolution,
                     (info.origin.position.x, info.origin.position.y))
    os.makedirs(out_dir, exist_ok=True)
    pgm, yml = save_map(m, os.path.join(out_dir, map_name))
    png = draw_map(os.path.join(out_dir, map_name + '.png'), m, title='map replayed from the bag')
    rospy.loginfo('bag_replay: wrote %s, %s, %s', yml, pgm, png)
    poses = dict((row[0], row) for row in slam)  # one row per scan stamp, the last pose published for it
    trajectory = os.path.join(out_dir, map_name + '_trajectory.csv')
    with open(trajectory, 'w') as f:
        f.write('t,x,y,theta\n')
        f.writelines('%.6f,%.6f,%.6f,%.6f\n' % poses[t] for t in sorted(poses))
    if truth and slam:
        errors = {k: v for k, v in localisation_errors(slam, truth).items() if not hasattr(v, 'shape')}
        path = os.path.join(out_dir, map_name + '_errors.json')
        with open(path, 'w') as f:
            json.dump(errors, f, indent=1, sort_keys=True)
        rospy.loginfo('bag_replay: replayed SLAM vs ground truth %s (%s)', errors, path)
    print(f'bag_replay: wrote {yml} {pgm} {png} {trajectory}', flush=True)
    integrated = len({row[0] for row in slam})
    known = int(np.count_nonzero(np.asarray(grid.data) >= 0))
    in_bag = outcome.info['scans_in_bag'] if outcome.info['scans_in_bag'] is not None else relay.scans
    outcome.info.update(scans_in_bag=in_bag, scans_integrated=integrated, known_cells=known, map=str(yml))
    outcome.finish(*replay_verdict(in_bag, integrated, known, min_fraction))
