# SPDX-License-Identifier: BSD-3-Clause
"""deliver_report: the outputs of `make deliver` from a recorded delivery (bag) and task_node's result file.

    rosrun alandr deliver_report [--dir output/deliver] [--bag DIR/deliver.bag] [--result DIR/result.json]
                                 [--world WORLD.yaml] [--no-rviz] [--rviz-wait 25] [--rviz-seconds 40]

Run after `roslaunch alandr deliver.launch record:=true bag:=DIR/deliver.bag result_file:=DIR/result.json`. Writes
into DIR: the render_bag PNGs (mission.png, scan.png, localisation.png, tracking.png, map.png), rviz.png (a real
rviz screenshot, `rosrun alandr rviz_snapshot --config config/alandr.rviz`, taken while the last --rviz-seconds of
the bag play back with `rosbag play --clock` on a roscore of its own on a free port; the bag's static tf, the
driven path (/driven_path) and the plan current at the start are published latched beside it), and summary.json:
the result file's keys (success, reason, elapsed, wall_s, state_durations, verdict, collisions, start pose, block
start pose, ...) when it exists, else the same judged from the bag (the last /task/state, the block's last pose
within the drop-off tolerance); plus "path_errors" (cross-track error of the driven path against the plans, final
block error, localisation error), "bag" (render_bag's summary), "images" (file names) and "result_source".
Prints each file it wrote and the summary's headline. Exit status: 0 delivered, 1 not delivered (report written),
2 no report (missing bag, unreadable world file).
"""
import argparse
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np

from alandr.robot import load_robot
from alandr.sim.world import PACKAGE
from alandr.tools.render_bag import read_bag, render_bag
from alandr.tools.run_trials import free_port

RVIZ_CONFIG = PACKAGE / 'config' / 'alandr.rviz'
URDF = PACKAGE / 'urdf' / 'alandr.urdf'


def _pose_dict(p):
    return None if p is None else {'x': p[0], 'y': p[1], 'yaw': p[2]}


def summary_from(result, bag_summary, images):
    """summary.json's dict: the result file (or what the bag says) plus path errors, the bag summary, images."""
    out = {}
    if result is not None:
        out.update(result)
        out['result_source'] = 'result.json'
    else:
        final = bag_summary.get('final_state') or ''
        within = bag_summary.get('within_tolerance')
        out['success'] = bool(final == 'Done' and within)
        out['reason'] = final[len('Failed:'):].strip() if final.startswith('Failed') else (
            '' if out['success'] else f'final state {final or "unknown"}, block within tolerance: {within}')
        out['elapsed'] = bag_summary.get('task_elapsed_s') or bag_summary.get('duration_s')
        out['state_durations'] = bag_summary.get('state_durations')
        out['collisions'] = bag_summary.get('collisions')
        out['start_pose'] = _pose_dict(bag_summary.get('start_pose'))     # as task_node's result file has them
        out['block_start_pose'] = _pose_dict(bag_summary.get('block_start'))
        out['result_source'] = 'bag (no result file)'
    tracking = bag_summary.get('tracking', {})
    out['path_errors'] = {'mean_cross_track_m': tracking.get('mean_cross_track_m'),
                          'max_cross_track_m': tracking.get('max_cross_track_m'),
                          'cross_track_samples': tracking.get('samples'),
                          'plans': tracking.get('plans'),
                          'final_block_error_m': bag_summary.get('block_error_m'),
                          'block_within_tolerance': bag_summary.get('within_tolerance'),
                          'localisation': bag_summary.get('localisation')}
    out['bag'] = bag_summary
    out['images'] = list(images)
    return out


def _stop(proc, sig=signal.SIGINT, timeout=10.0):
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(sig)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def rviz_snapshot(bag, out_png, data, wait_s=25.0, seconds=40.0, log=print):
    """Play the last `seconds` of the bag on a roscore of our own (free port) and save an rviz screenshot."""
    port = free_port()
    uri = f'http://127.0.0.1:{port}'
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_HOSTNAME='127.0.0.1')
    os.environ.update(ROS_MASTER_URI=uri, ROS_HOSTNAME='127.0.0.1')
    core = player = None
    try:
        core = subprocess.Popen(['roscore', '-p', str(port)], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
        import rosgraph
        deadline = time.time() + 60.0
        while not rosgraph.is_master_online(uri):
            if time.time() > deadline or core.poll() is not None:
                raise RuntimeError(f'roscore on port {port} did not start')
            time.sleep(0.2)
        master = rosgraph.Master('/deliver_report', master_uri=uri)
        master.setParam('/use_sim_time', True)
        master.setParam('/robot_description', URDF.read_text())
        _publish_latched(bag, data, data.end_time - seconds)
        start = max(0.0, data.end_time - data.start_time - seconds)
        player = subprocess.Popen(['rosbag', 'play', '--clock', '--quiet', '-s', f'{start:.1f}', str(bag), '--topics',
                                   '/scan', '/tf', '/map', '/plan', '/joint_states', '/amcl_pose'],
                                  env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  start_new_session=True)
        snap = subprocess.run(['rosrun', 'alandr', 'rviz_snapshot', '--config', str(RVIZ_CONFIG), '--out',
                               str(out_png), '--wait', f'{wait_s:.0f}'], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, timeout=wait_s + 120.0)
        if snap.returncode != 0 or not pathlib.Path(out_png).is_file():
            raise RuntimeError(f'rviz_snapshot failed (exit {snap.returncode}): {snap.stdout.strip()[-500:]}')
        log(snap.stdout.strip())
    finally:
        _stop(player)
        try:
            import rospy
            rospy.signal_shutdown('snapshot taken')
        except ImportError:
            pass
        _stop(core)
    return str(out_png)


def _publish_latched(bag, data, before_t):
    """Latched /tf_static (all the bag's static transforms), /driven_path (the estimate) and /plan (the last plan
    received before before_t), from this process as a ROS node."""
    import rosbag
    import rospy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    from tf2_msgs.msg import TFMessage
    rospy.init_node('deliver_report', anonymous=True, disable_signals=True)
    statics = {}
    with rosbag.Bag(str(bag)) as b:
        for _, msg, _ in b.read_messages(topics=['/tf_static']):
            for t in msg.transforms:
                statics[t.child_frame_id] = t
    pubs = {'tf': rospy.Publisher('/tf_static', TFMessage, queue_size=1, latch=True),
            'path': rospy.Publisher('/driven_path', Path, queue_size=1, latch=True),
            'plan': rospy.Publisher('/plan', Path, queue_size=1, latch=True)}
    pubs['tf'].publish(TFMessage(transforms=list(statics.values())))

    def path_msg(points):
        msg = Path()
        msg.header.frame_id = 'map'
        for x, y in points:
            p = PoseStamped()
            p.header.frame_id = 'map'
            p.pose.position.x, p.pose.position.y = float(x), float(y)
            p.pose.orientation.w = 1.0
            msg.poses.append(p)
        return msg

    est = data.estimate if len(data.estimate) else data.truth_in_map()
    pubs['path'].publish(path_msg(est[::10, 1:3] if len(est) else np.zeros((0, 2))))
    earlier = [p for t, p in data.plans if t <= before_t]
    if earlier:
        pubs['plan'].publish(path_msg(earlier[-1]))
    _publish_latched.keep = pubs  # the publishers must outlive this call


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--dir', default=str(PACKAGE / 'output' / 'deliver'), help='output directory')
    parser.add_argument('--bag', default=None, help='bag (default DIR/deliver.bag)')
    parser.add_argument('--result', default=None, help="task_node's result file (default DIR/result.json)")
    parser.add_argument('--world', default=None, help='world file (default: result.json "world", else scene1)')
    parser.add_argument('--no-rviz', action='store_true', help='skip the rviz screenshot')
    parser.add_argument('--rviz-wait', type=float, default=25.0, help='wall seconds rviz collects data')
    parser.add_argument('--rviz-seconds', type=float, default=40.0, help='seconds of the bag played for rviz')
    args = parser.parse_args(argv)
    out = pathlib.Path(args.dir)
    bag = pathlib.Path(args.bag) if args.bag else out / 'deliver.bag'
    result_path = pathlib.Path(args.result) if args.result else out / 'result.json'
    result = None
    if result_path.is_file():
        try:
            result = json.loads(result_path.read_text())
        except ValueError as err:
            print(f'deliver_report: {result_path}: not JSON ({err}); judging from the bag', file=sys.stderr)
    world = args.world or (result or {}).get('world')
    try:
        data = read_bag(bag, robot=load_robot())
        files, bag_summary = render_bag(bag, out, world, data=data)
    except ValueError as err:
        print(f'deliver_report: {err}', file=sys.stderr)
        return 2
    if not args.no_rviz:
        try:
            files.append(rviz_snapshot(bag, out / 'rviz.png', data, args.rviz_wait, args.rviz_seconds))
        except (RuntimeError, OSError, subprocess.SubprocessError, ValueError) as err:
            print(f'deliver_report: no rviz screenshot: {err}', file=sys.stderr)
            bag_summary['rviz_snapshot_error'] = str(err)
    summary = summary_from(result, bag_summary, [pathlib.Path(f).name for f in files])
    (out / 'summary.json').write_text(json.dumps(summary, indent=1, sort_keys=True) + '\n')
    for f in files + [str(out / 'summary.json')]:
        print(f'deliver_report: wrote {f}')
    pe = summary['path_errors']
    print(f"deliver_report: success {summary.get('success')} ({summary['result_source']}), reason "
          f"'{summary.get('reason', '')}', cross-track mean {pe['mean_cross_track_m'] or 0:.3f} m max "
          f"{pe['max_cross_track_m'] or 0:.3f} m, final block error "
          f"{pe['final_block_error_m'] if pe['final_block_error_m'] is not None else float('nan'):.3f} m")
    return 0 if summary.get('success') else 1


if __name__ == '__main__':
    sys.exit(main())
