# SPDX-License-Identifier: BSD-3-Clause
"""Write a CARMEN log of a simulated 180-degree lidar in a room with boxes, whose reference poses are the truth.

    rosrun alandr synthetic_carmen OUT.log[.gz] [--seed N] [--step M] [--laps L] [--range-noise S]
                                   [--odom-noise-trans F] [--odom-noise-rot R] [--laser-offset X]
                                   [--reference base|laser]

The room is 40 m x 30 m with 30 random boxes outside a ring corridor and a 14 m x 4 m block in its middle; the robot
drives --laps laps of the ring (27 m x 17 m, from the origin heading along x), a scan every --step m, 180 beams at 1
deg from -90 deg (as the Radish logs, ../shared/datasets/README.md), ranges with Gaussian noise of --range-noise m,
no return (81.9) beyond 50 m. The lines are written as in the corrected Radish files: after each FLASER (reference =
true pose) an ODOM line reset to that pose, then one ODOM line with the raw odometry at the next scan: the true step
with its translation scaled by 1 + N(0, --odom-noise-trans) and N(0, --odom-noise-rot) rad added to its turn. So
slam_bench's ATE on it is against the truth, not against another SLAM's estimate. The laser sits --laser-offset m
ahead of the robot's centre (PARAM robot_frontlaser_offset; Freiburg 079 has -0.04), and the poses written
(reference and odometry) are the centre's (--reference base, as the datasets' README says of the Radish files) or
the laser's (--reference laser):

    rosrun alandr synthetic_carmen output/syn.log.gz --seed 1 && rosrun alandr slam_bench --carmen output/syn.log.gz
"""
import argparse
import gzip
import math
import sys

import numpy as np

from alandr.sim.lidar import cast_rays
from alandr.tools.carmen_to_bag import beam_angles, compose, inverse

BEAMS = 180
NO_RETURN = 81.9
MAX_RANGE = 50.0


def room(rng, boxes=30):
    """The walls of the room, the central block and the boxes as (start points (M, 2), edge vectors (M, 2)), the form
    alandr.sim.lidar.cast_rays takes."""
    segments = []

    def box(x0, y0, x1, y1):
        segments.extend([((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))])

    box(-6.5, -6.5, 33.5, 23.5)
    box(6.5, 6.5, 20.5, 10.5)
    placed = 0
    while placed < boxes:
        cx, cy = rng.uniform(-5.0, 32.0), rng.uniform(-5.0, 22.0)
        w, h = rng.uniform(0.3, 1.5, 2)
        near_ring = -2.0 - h < cy < 19.0 + h and -2.0 - w < cx < 29.0 + w
        inside_ring = 1.5 + w < cx < 25.5 - w and 1.5 + h < cy < 15.5 - h
        if near_ring and not inside_ring:
            continue  # keep the corridor the robot drives clear
        box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        placed += 1
    segments = np.array(segments)
    return segments[:, 0], segments[:, 1] - segments[:, 0]


def ring_path(step, laps):
    """Poses (x, y, theta) every 'step' m along the ring's rectangle (corners (0, 0) and (27, 17)), counter-clockwise
    from the origin, each heading towards the next pose."""
    corners = [(0.0, 0.0), (27.0, 0.0), (27.0, 17.0), (0.0, 17.0)]
    points = []
    for _ in range(laps):
        for a, b in zip(corners, corners[1:] + corners[:1]):
            a, b = np.array(a), np.array(b)
            n = max(1, int(round(np.linalg.norm(b - a) / step)))
            points.extend(a + (b - a) * k / n for k in range(n))
    points.append(np.array(corners[0]))
    poses = []
    for p, q in zip(points, points[1:] + points[-1:]):
        heading = math.atan2(q[1] - p[1], q[0] - p[0]) if np.linalg.norm(q - p) > 0 else poses[-1][2]
        poses.append((float(p[0]), float(p[1]), heading))
    return poses


def ranges(walls, pose, rng=None, noise=0.0):
    """The BEAMS ranges from 'pose' (the readers' beam angles: -90 deg to +89 deg), NO_RETURN where no wall lies
    within MAX_RANGE."""
    x, y, theta = pose
    first, step = beam_angles(BEAMS)
    angles = theta + first + step * np.arange(BEAMS)
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    r = cast_rays(np.array([x, y]), directions, *walls, np.zeros((0, 2)), np.zeros(0))
    if rng is not None and noise > 0.0:
        r = r + rng.normal(0.0, noise, r.shape)
    return np.where(r < MAX_RANGE, r, NO_RETURN)


def log_lines(seed=1, step=0.5, laps=2, range_noise=0.01, odom_noise_trans=0.02, odom_noise_rot=0.01,
              laser_offset=0.0, reference='base'):
    """The log's lines (without newlines)."""
    rng = np.random.default_rng(seed)
    walls = room(rng)
    centres = ring_path(step, laps)
    lasers = [compose(c, (laser_offset, 0.0, 0.0)) for c in centres]
    poses = centres if reference == 'base' else lasers
    lines = ['PARAM robot_frontlaser_offset %g nohost 0' % laser_offset,
             'ODOM %.6f %.6f %.6f 0 0 0 0.000 host 0.000' % poses[0]]
    t = 0.0
    for k, pose in enumerate(poses):
        r = ranges(walls, lasers[k], rng, range_noise)
        stamp = '%.3f host %.3f' % (t, t)
        lines.append('FLASER %d %s %.6f %.6f %.6f %.6f %.6f %.6f %s'
                     % (BEAMS, ' '.join('%.3f' % v for v in r), *pose, *pose, stamp))
        lines.append('ODOM %.6f %.6f %.6f 0 0 0 %s' % (*pose, stamp))  # reset to the reference
        if k + 1 < len(poses):
            dx, dy, dtheta = compose(inverse(pose), poses[k + 1])
            scale = 1.0 + rng.normal(0.0, odom_noise_trans)
            raw = compose(pose, (dx * scale, dy * scale, dtheta + rng.normal(0.0, odom_noise_rot)))
            t += 0.25
            lines.append('ODOM %.6f %.6f %.6f 0 0 0 %.3f host %.3f' % (*raw, t, t))
            t += 0.25
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(prog='synthetic_carmen', description=__doc__.split('\n')[0])
    ap.add_argument('output', help='.log or .log.gz')
    ap.add_argument('--seed', type=int, default=1, help='boxes and noise (default 1)')
    ap.add_argument('--step', type=float, default=0.5, help='m between scans (default 0.5)')
    ap.add_argument('--laps', type=int, default=2, help='laps of the ring (default 2)')
    ap.add_argument('--range-noise', type=float, default=0.01, help='m, standard deviation (default 0.01)')
    ap.add_argument('--odom-noise-trans', type=float, default=0.02, help='of each step (default 0.02)')
    ap.add_argument('--odom-noise-rot', type=float, default=0.01, help='rad per step (default 0.01)')
    ap.add_argument('--laser-offset', type=float, default=0.0, help='m the laser sits ahead of the centre (default 0)')
    ap.add_argument('--reference', choices=('base', 'laser'), default='base',
                    help="whose poses the log gives: the robot centre's (default) or the laser's")
    args = ap.parse_args(argv)
    for name, value, positive in (('--step', args.step, True), ('--laps', args.laps, True),
                                  ('--range-noise', args.range_noise, False),
                                  ('--odom-noise-trans', args.odom_noise_trans, False),
                                  ('--odom-noise-rot', args.odom_noise_rot, False)):
        if not (value > 0 if positive else value >= 0):
            print('synthetic_carmen: %s must be %s, got %s' % (name, 'positive' if positive else 'at least 0', value),
                  file=sys.stderr)
            return 2
    if not math.isfinite(args.laser_offset):
        print('synthetic_carmen: --laser-offset must be finite, got %s' % args.laser_offset, file=sys.stderr)
        return 2
    lines = log_lines(args.seed, args.step, args.laps, args.range_noise, args.odom_noise_trans, args.odom_noise_rot,
                      args.laser_offset, args.reference)
    opener = gzip.open if args.output.endswith('.gz') else open
    with opener(args.output, 'wt') as f:
        f.write('\n'.join(lines) + '\n')
    print('%s: %d scans' % (args.output, sum(line.startswith('FLASER') for line in lines)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
