# SPDX-License-Identifier: BSD-3-Clause
"""sim_node: the ODE simulator (alandr.sim.simulator) as a ROS node; it owns sim time (/clock) and publishes the
lidar, odometry, joint states, camera and suction sensor, and the evaluation-only ground truth (never on tf).
Topic commands are applied in the main loop between steps. Parameters: defaults in alandr.sim.simulator.SimParams
under the names of alandr.sim.simulator.FLAT_PARAMS, set by config/sim.yaml; ~duration > 0 makes the node exit 0
after that many sim seconds.
Its topics, services and parameters: docs/ros_api.md#sim_node; docs/simulator.md.
"""
import math
import queue
import sys
import threading
import time
import warnings

import rospy
from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState, LaserScan
from std_msgs.msg import Bool, UInt32
from std_srvs.srv import SetBool, SetBoolResponse
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import JointTrajectory

from alandr.robot import load_robot
from alandr.sim.simulator import Simulator, params_from
from alandr.sim.world import load_world
from alandr.srv import (GetBlockPose, GetBlockPoseResponse, ResetSim, ResetSimResponse, SetBlockPose,
                        SetBlockPoseResponse, SetRobotPose, SetRobotPoseResponse)

WORLD_FRAME, ODOM_FRAME, BASE_FRAME, LASER_FRAME = 'world', 'odom', 'base_link', 'laser'
CAMERA_FRAME = 'camera_optical_frame'


def _direct_publisher(topic, msg_class):
    """A rospy publisher without a send queue (queue_size=None): publish() writes to each subscriber's socket
    itself. A queued publisher hands every message to one thread per subscriber and yields to it, which made up
    half of sim_node's CPU (ten /clock subscribers at ~clock_rate times the real-time factor, seven on /tf).
    Only for tiny messages with many subscribers (/clock, sim_node's /tf, suction/state): a subscriber that stops
    reading then blocks the loop only once its socket buffer is full, tens of minutes of sim time later. The
    larger messages keep their queues."""
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', SyntaxWarning)   # rospy's advice to pass a queue_size
        return rospy.Publisher(topic, msg_class, queue_size=None)


def _quaternion_z(yaw):
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def _pose_stamped(stamp, x, y, yaw, z=0.0, quaternion=None):
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = WORLD_FRAME
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    q = quaternion if quaternion is not None else _quaternion_z(yaw)
    (msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w) = q
    return msg


class SimNode:
    """Params + pubs/subs/services around a Simulator; the main loop steps it and publishes what is due."""

    def __init__(self):
        self.params = params_from(lambda name, default: rospy.get_param('~' + name, default))
        world = load_world(self.params.world)
        self.sim = Simulator(world, load_robot(), self.params)
        if self.params.start_x is not None and self.sim.start_clearance() < self.params.placement.margin:
            rospy.logwarn('sim: the given start pose %s is %.3f m from an obstacle', self.sim.start_pose,
                          self.sim.start_clearance())
        self._commands = queue.SimpleQueue()  # topic commands, applied by the main loop (see _on_cmd_vel)
        self._requests = queue.Queue()
        self._last_warn = -math.inf
        lp = self.params.lidar
        self._scan = LaserScan()
        self._scan.header.frame_id = LASER_FRAME
        self._scan.angle_min, self._scan.angle_max = lp.angle_min, lp.angle_max
        self._scan.angle_increment = lp.angle_increment
        self._scan.scan_time = 1.0 / lp.rate_hz
        self._scan.time_increment = 0.0
        self._scan.range_min, self._scan.range_max = lp.range_min, lp.range_max
        self.clock_pub = _direct_publisher('/clock', Clock)
        self.tf_pub = _direct_publisher('/tf', TFMessage)
        self.suction_pub = _direct_publisher('suction/state', Bool)
        self.scan_pub = rospy.Publisher('scan', LaserScan, queue_size=5)
        self.odom_pub = rospy.Publisher('odom', Odometry, queue_size=10)
        self.truth_pub = rospy.Publisher('ground_truth', Odometry, queue_size=10)
        self.joint_pub = rospy.Publisher('joint_states', JointState, queue_size=10)
        self.block_pub = rospy.Publisher('sim/block_pose', PoseStamped, queue_size=5)
        self.start_pub = rospy.Publisher('sim/start_pose', PoseStamped, queue_size=1, latch=True)
        self.collision_pub = rospy.Publisher('sim/collisions', UInt32, queue_size=5)
        self.image_pub = rospy.Publisher('camera/image_raw', Image, queue_size=2)
        self.info_pub = rospy.Publisher('camera/camera_info', CameraInfo, queue_size=2)
        self._bridge = None
        self._camera_info = self._make_camera_info()
        rospy.Subscriber('cmd_vel', Twist, self._on_cmd_vel, queue_size=5)
        rospy.Subscriber('arm/command', JointTrajectory, self._on_arm_command, queue_size=5)
        rospy.Service('suction/enable', SetBool, self._call(self._suction))
        rospy.Service('sim/set_block_pose', SetBlockPose, self._call(self._set_block_pose))
        rospy.Service('sim/reset', ResetSim, self._call(self._reset))
        rospy.Service('sim/set_robot_pose', SetRobotPose, self._call(self._set_robot_pose))
        rospy.Service('sim/get_block_pose', GetBlockPose, self._call(self._get_block_pose))
        rospy.loginfo('sim: world %s (%s), seed %d, start %s, block %s, rate %s', world.name, world.path,
                      self.params.seed, _fmt(self.sim.start_pose), _fmt(self.sim.block_start), self.params.rate)

    # ------------------------------------------------------------------------------------------------ callbacks
    # Topic callbacks only queue the command: the main loop applies it before its next step. A lock around
    # sim.step() would starve them while the loop runs behind its rate (it never sleeps then, and re-takes the
    # lock at once), so an arm trajectory could start seconds of sim time after it was sent.
    def _on_cmd_vel(self, msg):
        self._commands.put(lambda: self._apply_cmd_vel(msg.linear.x, msg.angular.z))

    def _apply_cmd_vel(self, v, w):
        if not self.sim.command(v, w):
            now = time.monotonic()
            if now - self._last_warn > 5.0:
                self._last_warn = now
                rospy.logwarn('sim: ignoring cmd_vel with a non-finite value (linear.x=%s, angular.z=%s)', v, w)

    def _on_arm_command(self, msg):
        self._commands.put(lambda: self._apply_arm_command(msg))

    def _apply_arm_command(self, msg):
        try:
            if not msg.points:
                raise ValueError('arm command: no points')
            names = tuple(msg.joint_names)
            times = [p.time_from_start.to_sec() for p in msg.points]
            positions = [list(p.positions) for p in msg.points]
            start = msg.header.stamp.to_sec()
            self.sim.command_arm(times, positions, names, start_time=start if start > 0 else None)
        except ValueError as err:
            rospy.logerr('sim: arm/command refused: %s', err)

    def _suction(self, req):
        self.sim.set_suction(req.data)
        return SetBoolResponse(success=True, message='suction ' + ('on' if req.data else 'off'))

    def _set_block_pose(self, req):
        try:
            self.sim.set_block_pose(req.x, req.y, req.yaw, req.z if req.z > 0 else None)
        except ValueError as err:
            return SetBlockPoseResponse(success=False, message=str(err))
        return SetBlockPoseResponse(success=True, message='')

    def _make_camera_info(self):
        k = self.sim.camera.intrinsics
        info = CameraInfo()
        info.header.frame_id = CAMERA_FRAME
        info.width, info.height = k.width, k.height
        info.distortion_model = 'plumb_bob'
        info.D = [0.0] * 5
        info.K = k.K
        info.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        info.P = [k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
        return info

    def _publish_camera(self, stamp):
        self._camera_info.header.stamp = stamp
        if self.image_pub.get_num_connections() == 0:
            if self.info_pub.get_num_connections():
                self.info_pub.publish(self._camera_info)     # cheap: no rendering
            return
        if self._bridge is None:
            from cv_bridge import CvBridge
            self._bridge = CvBridge()
        msg = self._bridge.cv2_to_imgmsg(self.sim.render_camera(), encoding='bgr8')
        msg.header.stamp = stamp
        msg.header.frame_id = CAMERA_FRAME
        self.info_pub.publish(self._camera_info)
        self.image_pub.publish(msg)

    def _call(self, handler):
        """A service callback that runs handler(req) in the main loop between physics steps and returns its reply."""
        def callback(req):
            done = threading.Event()
            box = {}
            self._requests.put((handler, req, box, done))
            if not done.wait(30.0):
                raise rospy.ServiceException('simulator main loop did not answer within 30 s')
            if 'error' in box:
                raise rospy.ServiceException(box['error'])
            return box['reply']
        return callback

    def _serve_requests(self):
        while True:
            try:
                self._commands.get_nowait()()
            except queue.Empty:
                break
        while not self._requests.empty():
            handler, req, box, done = self._requests.get_nowait()
            try:
                box['reply'] = handler(req)
            except Exception as err:  # a bad request must not kill the simulator
                box['error'] = str(err)
            done.set()

    def _reset(self, req):
        try:
            robot, block = self.sim.reset(req.seed)
        except ValueError as err:
            return ResetSimResponse(success=False, message=str(err))
        self._publish_start()
        rospy.loginfo('sim: reset with seed %d: robot %s, block %s', req.seed, _fmt(robot), _fmt(block))
        return ResetSimResponse(success=True, message='', robot_x=robot[0], robot_y=robot[1], robot_yaw=robot[2],
                                block_x=block[0], block_y=block[1], block_yaw=block[2])

    def _set_robot_pose(self, req):
        if not all(math.isfinite(v) for v in (req.x, req.y, req.yaw)):
            return SetRobotPoseResponse(success=False, message=f'non-finite pose ({req.x}, {req.y}, {req.yaw})')
        try:
            self.sim.set_robot_pose(req.x, req.y, req.yaw)
        except ValueError as err:
            return SetRobotPoseResponse(success=False, message=str(err))
        rospy.loginfo('sim: robot teleported to (%.3f, %.3f, %.3f)', req.x, req.y, req.yaw)
        return SetRobotPoseResponse(success=True, message='')

    def _get_block_pose(self, _):
        pos, q = self.sim.block_pose()
        return GetBlockPoseResponse(stamp=self._stamp(), x=pos[0], y=pos[1], z=pos[2], qx=q[0], qy=q[1], qz=q[2],
                                    qw=q[3])

    # ---------------------------------------------------------------------------------------------- publishing
    def _stamp(self):
        # Rounded to the nanosecond: rospy.Time.from_sec truncates (0.29 s would become 0.289999999 s).
        return rospy.Time(0, int(round(self.sim.time * 1e9)))

    def _publish_start(self):
        self.start_pub.publish(_pose_stamped(self._stamp(), *self.sim.start_pose))

    def _publish_scan(self, stamp):
        self._scan.header.stamp = stamp
        self._scan.ranges = self.sim.scan().tolist()
        self.scan_pub.publish(self._scan)
        pos, q = self.sim.block_pose()
        self.block_pub.publish(_pose_stamped(stamp, pos[0], pos[1], 0.0, pos[2], q))
        self.collision_pub.publish(UInt32(data=min(self.sim.physics.collision_count, 2 ** 32 - 1)))

    def _publish_odom(self, stamp):
        x, y, yaw = self.sim.odometry.pose
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = ODOM_FRAME
        odom.child_frame_id = BASE_FRAME
        odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
        q = _quaternion_z(yaw)
        (odom.pose.pose.orientation.x, odom.pose.pose.orientation.y, odom.pose.pose.orientation.z,
         odom.pose.pose.orientation.w) = q
        odom.pose.covariance[0] = odom.pose.covariance[7] = 1e-3
        odom.pose.covariance[35] = 1e-3
        odom.twist.twist.linear.x = self.sim.odometry.v
        odom.twist.twist.angular.z = self.sim.odometry.omega
        odom.twist.covariance[0] = odom.twist.covariance[35] = 1e-3
        self.odom_pub.publish(odom)
        tf = TransformStamped()
        tf.header = odom.header
        tf.child_frame_id = BASE_FRAME
        tf.transform.translation.x, tf.transform.translation.y = x, y
        tf.transform.rotation = odom.pose.pose.orientation
        self.tf_pub.publish(TFMessage(transforms=[tf]))
        (gx, gy, gyaw), v_body, wz = self.sim.ground_truth()
        truth = Odometry()
        truth.header.stamp = stamp
        truth.header.frame_id = WORLD_FRAME
        truth.child_frame_id = BASE_FRAME
        truth.pose.pose.position.x, truth.pose.pose.position.y = gx, gy
        (truth.pose.pose.orientation.x, truth.pose.pose.orientation.y, truth.pose.pose.orientation.z,
         truth.pose.pose.orientation.w) = _quaternion_z(gyaw)
        truth.twist.twist.linear.x, truth.twist.twist.linear.y = float(v_body[0]), float(v_body[1])
        truth.twist.twist.angular.z = wz
        self.truth_pub.publish(truth)
        self.suction_pub.publish(Bool(data=self.sim.suction.held))

    def _publish_joint_states(self, stamp):
        names, positions, velocities = self.sim.joint_state()
        js = JointState()
        js.header.stamp = stamp
        js.name = list(names)
        js.position = positions.tolist()
        js.velocity = velocities.tolist()
        self.joint_pub.publish(js)

    # --------------------------------------------------------------------------------------------------- loop
    def run(self):
        """Step and publish until shutdown or ~duration; returns the exit status."""
        p = self.params
        sim = self.sim
        self.clock_pub.publish(Clock(clock=self._stamp()))
        self._publish_start()
        self._wall_start = time.monotonic()
        wall_anchor, sim_anchor = self._wall_start, sim.time
        log_wall, log_sim = wall_anchor, sim.time
        next_log = sim.time + p.rtf_log_period
        while not rospy.is_shutdown():
            self._serve_requests()
            sim.step()
            stamp = self._stamp()
            odom_due, scan_due, camera_due = sim.odom_due(), sim.scan_due(), sim.camera_due()
            joints_due = sim.joint_state_due()
            # /clock first: no stamp is ever ahead of the clock
            if odom_due or scan_due or camera_due or joints_due or sim.clock_due():
                self.clock_pub.publish(Clock(clock=stamp))
            if odom_due:
                self._publish_odom(stamp)
            if joints_due:
                self._publish_joint_states(stamp)
            if scan_due:
                self._publish_scan(stamp)
            if camera_due:
                self._publish_camera(stamp)
            now = time.monotonic()
            if sim.time >= next_log - 1e-9:
                last = sim.physics.last_collision
                rospy.loginfo('sim: t = %.1f s, real-time factor %.1f over the last %.0f s of sim time, '
                              '%d collision contacts%s', sim.time, (sim.time - log_sim) / max(now - log_wall, 1e-9),
                              sim.time - log_sim, sim.physics.collision_count,
                              f' (last: {last[0]} with {last[1]})' if last else '')
                log_wall, log_sim, next_log = now, sim.time, next_log + p.rtf_log_period
            if 0.0 < p.duration <= sim.time + 1e-9:
                wall = time.monotonic() - self._wall_start
                rospy.loginfo('sim: duration %.1f s of sim time reached in %.1f s wall (real-time factor %.1f, '
                              'process CPU %.1f s); exiting', p.duration, wall, sim.time / max(wall, 1e-9),
                              time.process_time())
                return 0
            if p.rate > 0.0:
                ahead = (sim.time - sim_anchor) / p.rate - (now - wall_anchor)
                if ahead > 0.001:
                    time.sleep(ahead)
                elif ahead < -0.5:   # far behind (e.g. after a pause): re-anchor rather than rush
                    wall_anchor, sim_anchor = now, sim.time
        return 0


def _fmt(pose):
    return '(%.3f, %.3f, %.3f)' % tuple(pose)


def main():
    rospy.init_node('sim_node')
    try:
        node = SimNode()
    except ValueError as err:
        rospy.logfatal('sim: %s', err)
        sys.exit(1)
    status = node.run()
    rospy.signal_shutdown('simulation finished')
    sys.exit(status)
