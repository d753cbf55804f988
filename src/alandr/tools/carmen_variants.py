# SPDX-License-Identifier: BSD-3-Clause
"""Derive variant CARMEN logs from one, to check SLAM figures on more than the logs at hand.

    rosrun alandr carmen_variants IN.log[.gz] OUT_DIR [--start N ...] [--drop K ...]

--start N: the log from scan N on (default 7, 23, 41). --drop K: every K-th scan left out (default 5, 7, 11), so
scans are further apart. A left-out scan takes its reset line with it (the ODOM line right after a FLASER, set to
the corrected pose: ../shared/datasets/README.md), and the ODOM lines up to the next scan are moved into the raw
frame of the lines before it, so the chained odometry across the gap is the composition of the two increments and
no corrected pose leaks in. Writes OUT_DIR/<name>-start<N>.log.gz and <name>-drop<K>.log.gz and prints each path;
run slam_bench on each, e.g.

    for f in OUT_DIR/*.log.gz; do rosrun alandr slam_bench --carmen $f | tail -1; done

The figures of one configuration on two logs move by more than the differences between configurations (docs/slam.md,
sensitivity): compare configurations over such a family.
"""
import argparse
import gzip
import os
import sys

from alandr.tools.carmen_to_bag import compose, inverse, same_pose


def _floats(fields):
    try:
        return tuple(float(v) for v in fields)
    except ValueError:
        return None


def variant(lines, keep_scan):
    """The lines of the log with only the scans k (0-based) where keep_scan(k), odometry re-chained as above."""
    out, k = [], -1
    last = None  # (kept, corrected pose) of the last FLASER, until the next ODOM line (its reset line, if equal)
    frame = None  # (raw pose before the gap, reset pose of the left-out scan): maps later ODOM lines back
    last_raw = None  # last ODOM pose written (after mapping)
    for line in lines:
        f = line.split()
        tag = f[0] if f else ''
        if tag == 'FLASER' and len(f) >= 2 and f[1].isdigit():
            k += 1
            n = int(f[1])
            kept = keep_scan(k)
            ref = _floats(f[2 + n:5 + n]) if len(f) >= 5 + n else None
            last = (kept, ref) if ref is not None else None
            if kept:
                out.append(line)
            continue
        p = _floats(f[1:4]) if tag == 'ODOM' and len(f) >= 4 else None
        if p is not None:
            reset = last is not None and same_pose(p, last[1])
            if reset and not last[0]:
                frame = (last_raw, p) if last_raw is not None else None  # the left-out scan's reset line goes
                last = None
                continue
            if reset:
                frame = None  # a kept scan's reset line starts a new raw frame
            last = None
            if frame is not None:
                p = compose(frame[0], compose(inverse(frame[1]), p))
                f[1:4] = ['%.6f' % v for v in p]
                line = ' '.join(f)
            last_raw = p
        out.append(line)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('input', help='CARMEN log, .log or .log.gz')
    ap.add_argument('out_dir')
    ap.add_argument('--start', type=int, nargs='*', default=[7, 23, 41], metavar='N', help='first scan kept')
    ap.add_argument('--drop', type=int, nargs='*', default=[5, 7, 11], metavar='K', help='every K-th scan left out')
    args = ap.parse_args(argv)
    if any(k < 2 for k in args.drop):
        print('carmen_variants: --drop needs K >= 2 (K = 1 leaves no scan)', file=sys.stderr)
        return 2
    opener = gzip.open if args.input.endswith('.gz') else open
    try:
        with opener(args.input, 'rt') as f:
            lines = f.read().splitlines()
    except (OSError, ValueError) as e:
        print('carmen_variants: cannot read %s: %s' % (args.input, e), file=sys.stderr)
        return 1
    name = os.path.basename(args.input).split('.')[0]
    os.makedirs(args.out_dir, exist_ok=True)
    jobs = [('start%d' % n, lambda k, n=n: k >= n) for n in args.start]
    jobs += [('drop%d' % d, lambda k, d=d: k % d != d - 1) for d in args.drop]
    for tag, keep in jobs:
        path = os.path.join(args.out_dir, '%s-%s.log.gz' % (name, tag))
        with gzip.open(path, 'wt') as f:
            f.write('\n'.join(variant(lines, keep)) + '\n')
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
