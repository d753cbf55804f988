# SPDX-License-Identifier: BSD-3-Clause
"""trial_worker: the ROS client of one run_trials stack (alandr.tools.run_trials starts one per stack).

    python3 -m alandr.nodes.trial_worker CFG_JSON      # ROS_MASTER_URI = http://127.0.0.1:<cfg port>

CFG_JSON (from run_trials' Job.start_worker): port, world, mode, rate, sim_timeout, wall_timeout, startup_timeout,
launch_args, stack_log, worker_log, tracking_dir, out. The worker starts `roslaunch -p PORT alandr deliver.launch
auto_start:=false rate:=R mode:=M world:=W` (output to stack_log, its own to worker_log), waits until that stack is
up (the master on PORT must be the one this roslaunch started), and speaks the protocol of alandr.trials.processes
on its stdout/stdin. Per seed s it calls sim/reset(seed=s), publishes /initialpose (frame map = world) at the
returned start, waits until tf map -> base_link agrees with it and SLAM has published a new map, sends the
`deliver` goal, waits at most sim_timeout s of sim time, judges the result from ground truth (alandr.task.evaluation
on sim/get_block_pose, as task_node.judge does), reads sim/collisions, and measures the cross-track error of the
ground-truth path against every path sent to follow_path (alandr.trials.tracking; CSVs in tracking_dir).
"""
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import rosgraph
import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rospy.numpy_msg import numpy_msg
from std_msgs.msg import UInt32
from tf2_msgs.msg import TFMessage

from alandr.figures.geometry import yaw_from_quaternion
from alandr.msg import DeliverAction, DeliverGoal, FollowPathActionGoal, FollowPathActionResult
from alandr.nodes.action_client import GoalClient
from alandr.sim.world import load_world
from alandr.srv import GetBlockPose, ResetSim
from alandr.task.evaluation import judge_delivery
from alandr.trials.processes import PROTOCOL_PREFIX, descendants, kill_tree
from alandr.trials.results import TrialRecord
from alandr.trials.tracking import TrialTracking

GOAL_STATUS = {0: 'PENDING', 1: 'ACTIVE', 2: 'PREEMPTED', 3: 'SUCCEEDED', 4: 'ABORTED', 5: 'REJECTED',
               6: 'PREEMPTING', 7: 'RECALLING', 8: 'RECALLED', 9: 'LOST'}   # actionlib_msgs/GoalStatus


class TrialError(Exception):
    """A trial that cannot go on; restart says whether the stack must be replaced."""

    def __init__(self, reason, restart=False):
        super().__init__(reason)
        self.reason, self.restart = reason, restart


def main(argv=None):
    """One stack: start roslaunch on cfg['port'], then run the seeds read from stdin ('quit' or EOF ends)."""
    cfg = json.loads((sys.argv if argv is None else argv)[1])
    proto = os.fdopen(os.dup(1), 'w', buffering=1)
    log = open(cfg['worker_log'], 'a', buffering=1)
    os.dup2(log.fileno(), 1)
    os.dup2(log.fileno(), 2)
    sys.stdout = os.fdopen(1, 'w', buffering=1)
    sys.stderr = os.fdopen(2, 'w', buffering=1)

    def send(text):
        proto.write(PROTOCOL_PREFIX + text + '\n')
        proto.flush()

    def on_term(signum, _frame):
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGINT, on_term)
    launch = None
    try:
        cmd = ['roslaunch', '-p', str(cfg['port']), 'alandr', 'deliver.launch', 'auto_start:=false',
               f'rate:={cfg["rate"]}', f'mode:={cfg["mode"]}', f'world:={cfg["world"]}'] + cfg['launch_args']
        print(f'worker: {" ".join(cmd)}', flush=True)
        with open(cfg['stack_log'], 'a') as stack_log:
            launch = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=stack_log, stderr=subprocess.STDOUT)
        try:
            worker = Worker(cfg, launch)
            worker.setup()
        except TrialError as err:
            send(f'ERROR {err.reason}')
            return 1
        send('READY')
        for line in sys.stdin:
            line = line.strip()
            if not line or line == 'quit':
                break
            record, restart = worker.trial(int(line))
            data = record.to_dict()
            data['restart'] = restart
            send('RESULT ' + json.dumps(data))
            if restart:
                break
        return 0
    finally:
        if launch is not None:
            kill_tree(launch, signal.SIGINT, grace_s=25.0)
        try:
            rospy.signal_shutdown('run_trials worker done')
        except Exception:  # noqa: BLE001 (best effort at exit)
            pass


class Worker:
    """The ROS client of one stack."""

    def __init__(self, cfg, launch):
        self.cfg, self.launch = cfg, launch
        self.world = cfg['world']
        self.lock = threading.Lock()
        self.tracking = None
        self.active_goal = None
        self.state = ''
        self.collisions = (None, -1.0)
        self.map_stamp = -1.0
        self.last_gt = -1.0
        self.clock_seen = (0.0, time.monotonic())

    # --- waiting without trusting the clock
    def _alive(self):
        if self.launch.poll() is not None:
            raise TrialError(f'stack: roslaunch exited with status {self.launch.returncode}', restart=True)

    def _sim_now(self):
        now = rospy.get_time()
        last, wall = self.clock_seen
        if now != last:
            self.clock_seen = (now, time.monotonic())
        elif now > 0 and time.monotonic() - wall > 90.0:
            raise TrialError(f'stack: sim clock stopped at {now:.1f} s for 90 s wall (hung)', restart=True)
        return now

    def wait_until(self, condition, sim_s, wall_s, what):
        """Poll condition() until true; TrialError after sim_s of sim time or wall_s of wall time."""
        start_sim, start_wall = self._sim_now(), time.monotonic()
        while True:
            self._alive()
            value = condition()
            if value:
                return value
            if self._sim_now() - start_sim > sim_s or time.monotonic() - start_wall > wall_s:
                raise TrialError(f'{what}: not within {sim_s:.0f} s sim / {wall_s:.0f} s wall')
            time.sleep(0.05)

    def call(self, proxy, timeout_s=60.0, **req):
        """A service call that cannot hang the worker: TrialError(restart) when no answer within timeout_s wall."""
        box = {}

        def target():
            try:
                box['reply'] = proxy(**req)
            except Exception as err:  # noqa: BLE001 (any failure of the call is the trial's reason)
                box['error'] = err
        t = threading.Thread(target=target, daemon=True)
        t.start()
        t.join(timeout_s)
        if t.is_alive():
            raise TrialError(f'stack: {proxy.resolved_name} did not answer within {timeout_s:.0f} s wall',
                             restart=True)
        if 'error' in box:
            raise TrialError(f'{proxy.resolved_name}: {box["error"]}')
        return box['reply']

    # --- start-up
    def setup(self):
        deadline = time.monotonic() + self.cfg['startup_timeout']
        master = rosgraph.Master('/run_trials_worker')
        while True:
            self._alive()
            try:
                pid = master.getPid()
                if pid != self.launch.pid and pid not in descendants(self.launch.pid):
                    # roslaunch -p joins a master that already runs on the port: another stack's graph
                    raise TrialError(f'stack: the master on port {self.cfg["port"]} (pid {pid}) is not the one '
                                     f'this roslaunch (pid {self.launch.pid}) started: the port was taken',
                                     restart=True)
                if master.hasParam('/use_sim_time'):
                    break
            except (OSError, rosgraph.MasterException):
                pass
            if time.monotonic() > deadline:
                raise TrialError(f'stack: no master with /use_sim_time on port {self.cfg["port"]} within '
                                 f'{self.cfg["startup_timeout"]:.0f} s', restart=True)
            time.sleep(0.5)
        rospy.init_node('run_trials_worker', anonymous=True, disable_signals=True)
        # Paths come in `map`, and world -> map is static (slam_node, map_server): /tf_static is enough, except while
        # relocalise watches map -> base_link. The /tf stream (odom at 50 Hz of sim time, the arm, the map) would
        # otherwise cost this process more than all its work.
        self.tf = tf2_ros.Buffer(rospy.Duration(30.0))
        rospy.Subscriber('/tf_static', TFMessage, self._on_tf_static, queue_size=10)
        self.initialpose = rospy.Publisher('initialpose', PoseWithCovarianceStamped, queue_size=2)
        rospy.Subscriber('ground_truth', Odometry, self._on_ground_truth, queue_size=20)
        rospy.Subscriber('sim/collisions', UInt32, self._on_collisions, queue_size=5)
        rospy.Subscriber('map', numpy_msg(OccupancyGrid), self._on_map, queue_size=1, buff_size=2 ** 24)
        rospy.Subscriber('follow_path/goal', FollowPathActionGoal, self._on_follow_goal, queue_size=10)
        rospy.Subscriber('follow_path/result', FollowPathActionResult, self._on_follow_result, queue_size=10)
        self.client = GoalClient('deliver', DeliverAction)
        self.reset = rospy.ServiceProxy('sim/reset', ResetSim)
        self.get_block = rospy.ServiceProxy('sim/get_block_pose', GetBlockPose)
        left = lambda: max(1.0, deadline - time.monotonic())  # noqa: E731
        self.wait_until(lambda: rospy.get_time() > 0, 1e9, left(), 'stack: sim clock')
        self.wait_until(lambda: self.client.wait_for_server(rospy.Duration(0.5)), 1e9, left(),
                        'stack: deliver action server')
        self.wait_until(lambda: self._has_service('sim/reset') and self._has_service('sim/get_block_pose'), 1e9,
                        left(), 'stack: sim/reset and sim/get_block_pose')
        self.wait_until(lambda: self.initialpose.get_num_connections() > 0, 1e9, left(),
                        'stack: a subscriber of initialpose (SLAM or the localiser)')
        print(f'worker: stack ready at sim time {rospy.get_time():.1f} s', flush=True)

    @staticmethod
    def _has_service(name):
        try:
            return bool(rosgraph.Master('/run_trials_worker').lookupService('/' + name))
        except Exception:  # noqa: BLE001 (not registered yet, or the master is busy)
            return False

    # --- callbacks
    def _on_ground_truth(self, msg):
        t = msg.header.stamp.to_sec()
        if t - self.last_gt < 0.1:
            return
        self.last_gt = t
        yaw = yaw_from_quaternion(msg.pose.pose.orientation)
        with self.lock:
            if self.tracking is not None:
                self.tracking.add(t, (msg.pose.pose.position.x, msg.pose.pose.position.y, yaw))

    def _on_tf_static(self, msg):
        for t in msg.transforms:
            self.tf.set_transform_static(t, msg._connection_header.get('callerid', 'tf_static'))

    def _on_collisions(self, msg):
        self.collisions = (int(msg.data), rospy.get_time())

    def _on_map(self, msg):
        stamp = msg.header.stamp.to_sec()
        self.map_stamp = stamp if stamp > 0 else rospy.get_time()

    def _on_follow_goal(self, msg):
        path = msg.goal.path
        points = [(p.pose.position.x, p.pose.position.y) for p in path.poses]
        frame = path.header.frame_id or 'map'
        if frame != 'world' and points:
            try:
                t = self.tf.lookup_transform('world', frame, rospy.Time(0), rospy.Duration(0.5)).transform
                yaw = 2.0 * math.atan2(t.rotation.z, t.rotation.w)
                c, s = math.cos(yaw), math.sin(yaw)
                points = [(t.translation.x + c * x - s * y, t.translation.y + s * x + c * y) for x, y in points]
            except Exception as err:  # noqa: BLE001 (tf errors: the path is used as it is; map = world here)
                print(f'worker: follow_path goal in {frame}: no tf to world ({err}); used as world', flush=True)
        with self.lock:
            if self.tracking is not None:
                self.tracking.start(points, self.state, msg.header.stamp.to_sec())
                self.active_goal = msg.goal_id.id

    def _on_follow_result(self, msg):
        with self.lock:
            if self.tracking is not None and msg.status.goal_id.id == self.active_goal:
                self.tracking.stop()
                self.active_goal = None

    def _on_feedback(self, fb):
        self.state = fb.state

    # --- one trial
    def relocalise(self, start):
        listener = tf2_ros.TransformListener(self.tf)
        try:
            self._relocalise(start)
        finally:
            listener.unregister()

    def _relocalise(self, start):
        x, y, yaw = start
        last_error = 'no tf map -> base_link'
        for _ in range(3):
            sent = rospy.get_time()
            msg = PoseWithCovarianceStamped()
            msg.header.frame_id, msg.header.stamp = 'map', rospy.Time.now()
            msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
            msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            cov = [0.0] * 36
            cov[0] = cov[7] = 0.01 ** 2
            cov[35] = 0.01 ** 2
            msg.pose.covariance = cov
            self.initialpose.publish(msg)
            deadline_sim, deadline_wall = sent + 8.0, time.monotonic() + 60.0
            agreed_at = None
            while self._sim_now() < deadline_sim and time.monotonic() < deadline_wall:
                self._alive()
                err = self._pose_error(start)
                fresh = self.cfg['mode'] != 'slam' or self.map_stamp > sent
                if err is not None:
                    last_error = f'map -> base_link {err[0]:.3f} m / {err[1]:.3f} rad from the start pose' + (
                        '' if fresh else ', no new map')
                if err is not None and err[0] < 0.05 and err[1] < 0.05 and fresh:
                    agreed_at = agreed_at or rospy.get_time()
                    if rospy.get_time() - agreed_at >= 1.0:       # and it stays there (no stale scan moved it)
                        return
                else:
                    agreed_at = None
                time.sleep(0.05)
        raise TrialError(f'relocalise: {last_error} after 3 initialpose messages', restart=True)

    def _pose_error(self, start):
        try:
            t = self.tf.lookup_transform('map', 'base_link', rospy.Time(0), rospy.Duration(0.2)).transform
        except Exception:  # noqa: BLE001 (not yet)
            return None
        yaw = 2.0 * math.atan2(t.rotation.z, t.rotation.w)
        return (math.hypot(t.translation.x - start[0], t.translation.y - start[1]),
                abs(math.remainder(yaw - start[2], 2 * math.pi)))

    def judge(self):
        a = self.call(self.get_block)
        t = self._sim_now()
        self.wait_until(lambda: self._sim_now() >= t + 1.0, 10.0, 60.0, 'judge: sim time')
        b = self.call(self.get_block)
        dt = max((b.stamp - a.stamp).to_sec(), 1e-6)
        speed = math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)) / dt
        return judge_delivery(load_world(self.world), (b.x, b.y, b.z), speed)

    def trial(self, seed):
        """(TrialRecord, restart) for one seed; never raises for a trial's failure."""
        wall0 = time.monotonic()
        record = TrialRecord(seed=seed, success=False)
        restart = False
        try:
            reply = self.call(self.reset, seed=seed)
            if not reply.success:
                raise TrialError(f'sim/reset: {reply.message}')
            record.start = [reply.robot_x, reply.robot_y, reply.robot_yaw]
            record.block = [reply.block_x, reply.block_y, reply.block_yaw]
            print(f'worker: seed {seed}: start {record.start}, block {record.block}', flush=True)
            t = self._sim_now()
            self.wait_until(lambda: self._sim_now() >= t + 0.5, 10.0, 60.0, 'reset: sim time')  # pre-reset scans out
            self.relocalise(record.start)
            record.setup_wall_s = time.monotonic() - wall0
            self._deliver(record, TrialTracking())
            verdict = self.judge()
            record.block_distance_m = verdict.distance_m
            record.success = verdict.success
            record.reason = '' if verdict.success else (record.task_reason or f'ground truth: {verdict.reason}')
            if record.task_success and not verdict.success:
                record.reason = f'ground truth: {verdict.reason} (the task said success)'
        except TrialError as err:
            record.success, record.reason = False, err.reason
            record.task_reason = record.task_reason or err.reason
            restart = err.restart
        except Exception as err:  # noqa: BLE001 (a bug or a ROS error: record it, replace the stack)
            record.success, record.reason, restart = False, f'worker: {type(err).__name__}: {err}', True
        self._finish_tracking(record)
        record.collisions = self.collisions[0]
        print(f'worker: seed {seed}: {"success" if record.success else "failed: " + record.reason}', flush=True)
        return record, restart

    def _deliver(self, record, tracking):
        with self.lock:
            self.tracking, self.active_goal, self.state = tracking, None, 'Initialise'
        sim0, wall0 = self._sim_now(), time.monotonic()
        self.client.send_goal(DeliverGoal(world=self.world), feedback_cb=self._on_feedback)
        done = False
        try:
            self.wait_until(lambda: self.client.get_state() not in (GoalStatus.PENDING, GoalStatus.ACTIVE),
                            self.cfg['sim_timeout'], self.cfg['wall_timeout'], 'deliver')
            done = True
        except TrialError as err:
            if err.restart:
                raise
            reason = f'timeout: no result within {self.cfg["sim_timeout"]:.0f} s sim / ' \
                     f'{self.cfg["wall_timeout"]:.0f} s wall (state {self.state})'
            self.client.cancel_goal()
            try:
                self.wait_until(lambda: self.client.get_state() not in (GoalStatus.PENDING, GoalStatus.ACTIVE,
                                                                        GoalStatus.PREEMPTING),
                                60.0, 60.0, 'cancel')
            except TrialError:
                raise TrialError(reason + '; the goal did not end when cancelled', restart=True)
        finally:
            record.sim_s, record.wall_s = rospy.get_time() - sim0, time.monotonic() - wall0
        if done:
            # the status topic can end the goal before the result topic brings its result (seen: seed 2 of 2 on one
            # stack recorded 'goal SUCCEEDED without a reason' and no state times)
            try:
                self.wait_until(lambda: self.client.get_result() is not None, 10.0, 30.0, 'deliver: result')
            except TrialError as err:
                if err.restart:
                    raise
        result = self.client.get_result()
        if result is not None:
            record.state_durations = {n: float(d) for n, d in zip(result.state_names, result.state_durations)}
            record.task_success, record.task_reason = bool(result.success), result.reason
        if not done:
            record.task_reason = reason
        elif not record.task_success and not record.task_reason:
            # no result or one without a reason: an exception in task_node's execute callback, a lost goal
            status = self.client.get_state()
            name = GOAL_STATUS.get(status, str(status))
            text = self.client.get_goal_status_text()
            record.task_reason = f'deliver: goal {name}' + (f': {text}' if text else ' without a reason')

    def _finish_tracking(self, record):
        with self.lock:
            tracking, self.tracking = self.tracking, None
        if tracking is None:
            return
        s = tracking.summary()
        record.tracking_mean_m, record.tracking_max_m, record.tracking_samples = s['mean_m'], s['max_m'], s['samples']
        record.tracking_legs = tracking.leg_summaries()
        motion = tracking.motion()
        record.following_s, record.still_fraction = motion['following_s'], motion['still_fraction']
        record.turning_fraction, record.mean_speed_mps = motion['turning_fraction'], motion['mean_speed_mps']
        if s['samples']:
            name = f'seed_{record.seed}'
            try:
                tracking.write_csv(os.path.join(self.cfg['tracking_dir'], name + '.csv'))
                tracking.write_paths(os.path.join(self.cfg['tracking_dir'], name + '_paths.csv'))
                record.tracking_csv = os.path.join('tracking', name + '.csv')
            except OSError as err:
                print(f'worker: tracking CSV of seed {record.seed}: {err}', flush=True)


if __name__ == '__main__':
    sys.exit(main())
