# SPDX-License-Identifier: BSD-3-Clause
"""Convert a CARMEN log (.log or .log.gz) into a ROS bag for slam_node / slam_bench.

    rosrun alandr carmen_to_bag IN.log[.gz] OUT.bag [--scan-topic scan]

Writes /scan (sensor_msgs/LaserScan, frame ``laser``; readings of 50 m and more become +inf, REP 117),
/tf odom->base_link from the chained wheel odometry at every scan, /tf_static base_link->laser
(PARAM robot_frontlaser_offset) and /ground_truth (nav_msgs/Odometry in ``world``: the corrected poses, reference
only). The odometry is rebuilt as ../shared/datasets/README.md explains (and as alandr::io::readCarmenLog does):
the increment between scans k and k+1 is inverse(first ODOM after FLASER k, the reset line) * (last ODOM before
FLASER k+1); the FLASER odom fields are never used. Timestamps that step backwards are kept (counted, printed).
The log is read by the reader rules of include/alandr/io/carmen.h, as slam_bench reads it: a line that breaks them
is skipped with a warning naming its line and why, the totals by reason are printed; a NaN range is a no-return; a
cut .gz keeps the lines read. Exit status 1 only when nothing usable was read (the message says why).

Example: ``carmen_to_bag intel-corrected.log.gz output/intel.bag`` -> "910 scans, 0 lines skipped, 4 timestamps
stepped back".
"""
import argparse
import gzip
import math
import sys
import zlib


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


# Reader rules: the comment block "Reader rules" in include/alandr/io/carmen.h (alandr::io::readCarmenLog), which
# this reader follows line for line: same fields, numbers, skip reasons, warnings, odometry across skipped lines and
# handling of a cut .gz, so both readers accept the same scans and count the same skipped lines.
SKIP_REASONS = ('field_count', 'bad_beam_count', 'bad_number', 'non_finite', 'truncated_file')
MAX_WARNINGS = 20
IDENTITY = (0.0, 0.0, 0.0)


class CarmenLog:
    """A parsed log: scans (dicts with t, ranges, reference, odom or None), offset (m), backsteps, skipped (reason ->
    lines), skipped_total, nan_ranges, truncated, warnings (the first MAX_WARNINGS) and warnings_not_kept."""

    def __init__(self):
        self.scans, self.offset, self.backsteps = [], 0.0, 0
        self.skipped, self.skipped_total = dict.fromkeys(SKIP_REASONS, 0), 0
        self.nan_ranges, self.truncated, self.warnings, self.warnings_not_kept = 0, False, [], 0

    def warn(self, msg):
        if len(self.warnings) < MAX_WARNINGS:
            self.warnings.append(msg)
        else:
            self.warnings_not_kept += 1

    def skip(self, reason, msg):
        self.skipped[reason] += 1
        self.skipped_total += 1
        self.warn(msg + '; line skipped')

    def summary(self):
        """'read 905 scans; skipped 5 lines: field_count 3, bad_number 2[; ...]' as carmenReadSummary."""
        s = 'read %d scans; skipped %d lines' % (len(self.scans), self.skipped_total)
        counts = ', '.join('%s %d' % (r, self.skipped[r]) for r in SKIP_REASONS if self.skipped[r])
        s += ': ' + counts if counts else ''
        for n, what in ((self.nan_ranges, 'NaN ranges read as no-returns'), (self.backsteps, 'timestamps stepped back'),
                        (self.warnings_not_kept, 'more warnings not shown')):
            s += '; %d %s' % (n, what) if n else ''
        return s


class _LineError(Exception):
    def __init__(self, reason, what):
        super().__init__(what)
        self.reason, self.what = reason, what


def _text(tok):
    return tok.decode('utf-8', 'replace')


def _number(f, i, name, finite=False):
    """Field i as a number (reader rules), finite if asked; raises _LineError naming the field."""
    tok = f[i]
    word = tok[1:] if tok[:1] in (b'+', b'-') else tok
    v = None
    if word.lower() in (b'inf', b'infinity', b'nan') or (tok and not tok.translate(None, b'0123456789+-.eE')):
        try:
            v = float(tok)
        except ValueError:
            pass
    if v is None:
        raise _LineError('bad_number', "%s is not a number: '%s'" % (name, _text(tok)))
    if finite and not math.isfinite(v):
        raise _LineError('non_finite', "%s is not finite: '%s'" % (name, _text(tok)))
    return v


def _numbers(f, first, count, name, finite=()):
    """Fields f[first:first + count] as numbers, those at the offsets in finite also finite; raises _LineError naming
    the first bad one (name(offset) gives its name). Fast path for plain decimals, the same rule as _number."""
    toks = f[first:first + count]
    try:
        if not b''.join(toks).translate(None, b'0123456789+-.eE'):
            v = list(map(float, toks))
            if all(math.isfinite(v[i]) for i in finite):
                return v
    except ValueError:
        pass
    return [_number(f, first + i, name(i), i in finite) for i in range(count)]


FLASER_TAIL = ('reference x', 'reference y', 'reference theta', 'odom_x', 'odom_y', 'odom_theta', 'ipc_timestamp')
ODOM_FIELDS = ('ODOM x', 'ODOM y', 'ODOM theta', 'ODOM tv', 'ODOM rv', 'ODOM accel', 'ODOM ipc_timestamp')


def _flaser(f, log):
    """(t, ranges, reference) of a FLASER line; raises _LineError with the first broken rule."""
    if len(f) < 2:
        raise _LineError('field_count', 'FLASER has no beam count')
    count = f[1]
    if not (count.isdigit() and count.isascii() and len(count) <= 6 and 1 <= int(count) <= 100000):
        raise _LineError('bad_beam_count', "FLASER beam count is not a whole number from 1 to 100000: '%s'"
                         % _text(count))
    n = int(count)
    if len(f) != n + 11:
        raise _LineError('field_count', 'FLASER declares %d ranges, so %d fields, but has %d' % (n, n + 11, len(f)))
    ranges = _numbers(f, 2, n, lambda i: 'range %d' % (i + 1))
    x, y, theta, _, _, _, t = _numbers(f, n + 2, 7, FLASER_TAIL.__getitem__, finite=(0, 1, 2, 6))
    _number(f, n + 10, 'logger_timestamp')
    if math.isnan(sum(ranges)):  # NaN (or +inf and -inf): count the NaN ranges, no-returns
        nans = sum(math.isnan(r) for r in ranges)
        log.nan_ranges += nans
        ranges = [math.inf if math.isnan(r) else r for r in ranges]
    return t, ranges, (x, y, normalize(theta))


def _odom(f):
    if len(f) != 10:
        raise _LineError('field_count', 'ODOM has %d fields, 10 expected' % len(f))
    p = _numbers(f, 1, 7, ODOM_FIELDS.__getitem__, finite=(0, 1, 2))
    _number(f, 9, 'ODOM logger_timestamp')
    return tuple(p[:3])


def _parse(lines, source, log):
    last_odom = anchor = chained = last_ref = None
    expect_reset, saw_reset, after_skipped, carried, last_t = False, False, False, IDENTITY, -1e300
    for line_no, line in enumerate(lines, 1):
        line = line.encode('utf-8', 'surrogateescape') if isinstance(line, str) else line
        f = line.split()
        if not f or line.startswith(b'#'):
            continue
        where = '%s:%d: ' % (source, line_no)
        try:
            if f[0] == b'PARAM' and len(f) >= 2 and f[1] == b'robot_frontlaser_offset':
                if len(f) < 3:
                    raise _LineError('field_count', 'robot_frontlaser_offset has no value')
                log.offset = _number(f, 2, 'robot_frontlaser_offset', True)
            elif f[0] == b'ODOM':
                try:
                    p = _odom(f)
                except _LineError:
                    if expect_reset and chained is not None and saw_reset:
                        anchor, expect_reset = last_ref, False  # the last scan's reset line: its corrected pose
                    raise
                if after_skipped and chained is not None and saw_reset:
                    # The reset line of a skipped scan: a new raw frame; carry the motion up to it over the gap.
                    carried, anchor = compose(carried, compose(inverse(anchor), last_odom)), p
                elif expect_reset and chained is not None and same_pose(p, last_ref):
                    anchor, saw_reset = p, True
                after_skipped = expect_reset = False
                last_odom = p
            elif f[0] == b'FLASER':
                try:
                    t, ranges, ref = _flaser(f, log)
                except _LineError:
                    after_skipped, expect_reset = True, False
                    raise
                if t < last_t:
                    log.backsteps += 1
                    log.warn(where + 'time steps backwards by %.6f s' % (last_t - t))
                last_t = t
                odom = None
                if last_odom is not None:
                    if chained is None:
                        chained = last_odom
                    else:
                        chained = compose(chained, compose(carried, compose(inverse(anchor), last_odom)))
                    odom, anchor, carried = chained, last_odom, IDENTITY
                expect_reset, after_skipped, last_ref = True, False, ref
                log.scans.append({'t': t, 'ranges': ranges, 'reference': ref, 'odom': odom})
        except _LineError as e:
            log.skip(e.reason, where + e.what)


def _require_scans(log, source, truncation=None):
    if log.scans:
        return log
    why = '; ' + truncation if truncation else ''
    if log.skipped_total > log.skipped['truncated_file']:
        why += '; ' + log.summary() + (', first: ' + log.warnings[0] if log.warnings else '')
    raise ValueError("carmen: no FLASER records in '%s'%s" % (source, why))


def read_carmen(lines, source='<lines>'):
    """Parse CARMEN lines (str or bytes) into a CarmenLog; ValueError naming the source when no scan is accepted."""
    log = CarmenLog()
    _parse(lines, source, log)
    return _require_scans(log, source)


def read_carmen_file(path):
    """Read PATH (.log or .log.gz, by its magic bytes) into a CarmenLog. A .gz whose data ends early or is damaged
    keeps the whole lines read, with a warning naming the file and line. OSError when it cannot be opened,
    ValueError when no scan is accepted."""
    with open(path, 'rb') as f:
        is_gz = f.read(2) == b'\x1f\x8b'
    error = None
    if not is_gz:
        with open(path, 'rb') as f:
            data = f.read()
    else:
        chunks = []
        with gzip.open(path, 'rb') as f:
            try:
                # read1: one read each, so the data decompressed before the end or the damage is kept
                for chunk in iter(lambda: f.read1(1 << 16), b''):
                    chunks.append(chunk)
            except (EOFError, OSError, zlib.error) as e:
                error = str(e) or type(e).__name__
        data = b''.join(chunks)
    log, truncation = CarmenLog(), None
    if error is not None:
        keep = data.rfind(b'\n') + 1
        lines = data.count(b'\n', 0, keep)
        cut = keep < len(data)
        data = data[:keep]
        truncation = ('%s: the gzip data ends early or is damaged (gzip: %s) ' % (path, error)
                      + ('in line %d: line %d (cut off) and the rest of the file are lost' % (lines + 1, lines + 1)
                         if cut else 'after line %d: the rest of the file is lost' % lines)
                      + ('; kept lines 1-%d' % lines if lines else '; no whole line was read'))
    _parse(data.split(b'\n'), path, log)
    if error is not None:
        log.truncated = True
        log.skipped['truncated_file'] += 1
        log.skipped_total += 1
        log.warn(truncation)
    return _require_scans(log, path, truncation)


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
    try:
        log = read_carmen_file(args.input)
    except OSError as e:
        print('carmen_to_bag: cannot read %s: %s' % (args.input, e), file=sys.stderr)
        return 1
    except ValueError as e:
        print('carmen_to_bag: %s' % e, file=sys.stderr)
        return 1
    for w in log.warnings:
        print('carmen_to_bag: ' + w, file=sys.stderr)
    print('carmen_to_bag: %s: %s' % (args.input, log.summary()), file=sys.stderr)
    scans, offset, backsteps = log.scans, log.offset, log.backsteps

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
    print('carmen_to_bag: %d scans, %d lines skipped, %d timestamps stepped back, laser offset %.3f m -> %s'
          % (len(scans), log.skipped_total, backsteps, offset, args.output))
    return 0
