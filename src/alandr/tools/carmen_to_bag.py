# SPDX-License-Identifier: BSD-3-Clause
"""Convert a CARMEN log (.log or .log.gz) into a ROS bag for slam_node / slam_bench.

    rosrun alandr carmen_to_bag IN.log[.gz] OUT.bag [--scan-topic scan]

Writes /scan (sensor_msgs/LaserScan, frame ``laser``; readings of 50 m and more become +inf, REP 117),
/tf odom->base_link from the chained wheel odometry at every scan, /tf_static base_link->laser
(PARAM robot_frontlaser_offset) and /ground_truth (nav_msgs/Odometry in ``world``: the corrected poses, reference
only). The odometry is rebuilt as ../shared/datasets/README.md explains (and as alandr::io::readCarmenLog does):
the increment between scans k and k+1 is inverse(first ODOM after FLASER k, the reset line) * (last ODOM before
FLASER k+1); the FLASER odom fields are never used. Timestamps that step backwards are kept (counted, printed).

Example: ``carmen_to_bag intel-corrected.log.gz output/intel.bag`` -> "910 scans, 4 timestamps stepped back".
"""
import argparse
import gzip
import math
import sys


def normalize(a):
    """Wrap an angle to (-pi, pi]."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def compose(a, b):
    """SE(2) composition a * b of (x, y, theta) tuples."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], normalize(a[2] + b[2]))


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], normalize(-a[2]))


def beam_angles(n):
    """First reading at -90 deg; 1 deg spacing for 180/181 readings, 0.5 deg for 360/361, else 180 deg spread."""
    if n in (180, 181):
        step = math.radians(1.0)
    elif n in (360, 361):
        step = math.radians(0.5)
    else:
        step = math.pi / (n - 1) if n > 1 else 0.0
    return -math.pi / 2.0, step


def same_pose(a, b):
    return abs(a[0] - b[0]) < 1e-6 and abs(a[1] - b[1]) < 1e-6 and abs(normalize(a[2] - b[2])) < 1e-6


def read_carmen(lines):
    """Parse CARMEN lines; returns (scans, laser_offset, backsteps).

    Each scan is a dict with t, ranges, reference (corrected pose), odom (chained odometry pose or None).
    """
    scans, offset, backsteps = [], 0.0, 0
    last_odom = anchor = chained = last_ref = None
    expect_reset, last_t = False, -1e300
    for line in lines:
        f = line.split()
        if not f or f[0].startswith('#'):
            continue
        if f[0] == 'PARAM' and len(f) >= 3 and f[1] == 'robot_frontlaser_offset':
            offset = float(f[2])
        elif f[0] == 'ODOM' and len(f) >= 4:
            try:
                p = (float(f[1]), float(f[2]), float(f[3]))
            except ValueError:
                continue
            if expect_reset and chained is not None and same_pose(p, last_ref):
                anchor = p
            expect_reset = False
            last_odom = p
        elif f[0] == 'FLASER' and len(f) >= 2:
            n = int(f[1])
            if len(f) < 2 + n + 7:
                continue
            ranges = [float(v) for v in f[2:2 + n]]
            ref = (float(f[2 + n]), float(f[3 + n]), normalize(float(f[4 + n])))
            t = float(f[8 + n])
            if t < last_t:
                backsteps += 1
            last_t = t
            odom = None
            if last_odom is not None:
                if chained is None:
                    chained = last_odom
                else:
                    chained = compose(chained, compose(inverse(anchor), last_odom))
                odom = chained
                anchor = last_odom
            expect_reset, last_ref = True, ref
            scans.append({'t': t, 'ranges': ranges, 'reference': ref, 'odom': odom})
    return scans, offset, backsteps


def main(argv=None):
    import rosbag
    import rospy
    from geometry_msgs.msg import TransformStamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan
    from tf2_msgs.msg import TFMessage

    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('input', help='CARMEN log, .log or .log.gz')
    ap.add_argument('output', help='bag to write')
    ap.add_argument('--scan-topic', default='scan')
    args = ap.parse_args(rospy.myargv(argv if argv is not None else sys.argv)[1:])
    opener = gzip.open if args.input.endswith('.gz') else open
    try:
        with opener(args.input, 'rt') as f:
            scans, offset, backsteps = read_carmen(f)
    except (OSError, ValueError) as e:
        print('carmen_to_bag: cannot read %s: %s' % (args.input, e), file=sys.stderr)
        return 1
    if not scans:
        print('carmen_to_bag: no FLASER records in %s' % args.input, file=sys.stderr)
        return 1

    def quat(msg, yaw):
        msg.z, msg.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)

    last_write = None
    with rosbag.Bag(args.output, 'w') as bag:
        t0 = rospy.Time.from_sec(scans[0]['t'])
        st = TransformStamped()
        st.header.stamp, st.header.frame_id, st.child_frame_id = t0, 'base_link', 'laser'
        st.transform.translation.x = offset
        st.transform.rotation.w = 1.0
        bag.write('/tf_static', TFMessage([st]), t0)
        for i, s in enumerate(scans):
            stamp = rospy.Time.from_sec(s['t'])
            write_t = stamp if last_write is None or stamp > last_write else last_write
            last_write = write_t
            if s['odom'] is not None:
                tf = TransformStamped()
                tf.header.stamp, tf.header.frame_id, tf.child_frame_id = stamp, 'odom', 'base_link'
                tf.transform.translation.x, tf.transform.translation.y = s['odom'][0], s['odom'][1]
                quat(tf.transform.rotation, s['odom'][2])
                bag.write('/tf', TFMessage([tf]), write_t)
            a0, step = beam_angles(len(s['ranges']))
            scan = LaserScan()
            scan.header.seq, scan.header.stamp, scan.header.frame_id = i, stamp, 'laser'
            scan.angle_min, scan.angle_increment = a0, step
            scan.angle_max = a0 + step * (len(s['ranges']) - 1)
            scan.range_min, scan.range_max = 0.0, 50.0
            scan.ranges = [r if r < 50.0 else float('inf') for r in s['ranges']]
            bag.write('/' + args.scan_topic.lstrip('/'), scan, write_t)
            gt = Odometry()
            gt.header.stamp, gt.header.frame_id, gt.child_frame_id = stamp, 'world', 'base_link'
            gt.pose.pose.position.x, gt.pose.pose.position.y = s['reference'][0], s['reference'][1]
            quat(gt.pose.pose.orientation, s['reference'][2])
            bag.write('/ground_truth', gt, write_t)
    print('carmen_to_bag: %d scans, %d timestamps stepped back, laser offset %.3f m -> %s'
          % (len(scans), backsteps, offset, args.output))
    return 0
