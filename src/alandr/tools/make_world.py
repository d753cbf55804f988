# SPDX-License-Identifier: BSD-3-Clause
"""make_world: generate a large random world file (DESIGN.md schema) for scale tests of the simulator.

    rosrun alandr make_world --size 100 --obstacles 2000 --seed 1 --out FILE.yaml

A square room of --size metres centred on the origin, with --obstacles random boxes and cylinders (half each, 0.2 to
1.0 m across, 0.3 to 1.2 m tall, so all of them cross the scan plane), named o0000, o0001, ... The robot start region
(x [-1, 0], y [-0.5, 0.5], any yaw), the block region (x [2, 3], y [-0.5, 0.5]) and the table at (5, 0) with the
drop-off on it are as in a small room; no obstacle comes within --clearance m (default 1.0) of them, and obstacles
keep --gap m (default 0.3) between their bounding circles. The same arguments give the same file. The file is loaded
back and placed once (robot and block) before it is written; the last line printed names it.
"""
import argparse
import math
import pathlib
import sys

import numpy as np

from alandr.robot import load_robot
from alandr.sim.placement import place
from alandr.sim.world import load_world, parse_world

ROBOT_START = ((-1.0, 0.0), (-0.5, 0.5))
BLOCK_REGION = ((2.0, 3.0), (-0.5, 0.5))
TABLE = (5.0, 0.0, (0.8, 0.6, 0.35))
MIN_SIZE = 12.0


def _rect_distance(x, y, rect):
    """Distance from points (x, y) to an axis-aligned rectangle ((x0, x1), (y0, y1)); 0 inside."""
    (x0, x1), (y0, y1) = rect
    return np.hypot(np.maximum(np.maximum(x0 - x, x - x1), 0.0), np.maximum(np.maximum(y0 - y, y - y1), 0.0))


def generate(size, count, seed, clearance=1.0, gap=0.3):
    """The world as a dict (the YAML mapping); raises ValueError when the obstacles do not fit."""
    if not (math.isfinite(size) and size >= MIN_SIZE):
        raise ValueError(f'--size: expected at least {MIN_SIZE} m, got {size}')
    if count < 0:
        raise ValueError(f'--obstacles: expected a count >= 0, got {count}')
    rng = np.random.default_rng(seed)
    h = size / 2.0
    tx, ty, tsize = TABLE
    table = ((tx - tsize[0] / 2, tx + tsize[0] / 2), (ty - tsize[1] / 2, ty + tsize[1] / 2))
    keep_out = [ROBOT_START, BLOCK_REGION, table]
    centres = np.empty((0, 2))
    reach = np.empty(0)
    obstacles = []
    misses = 0
    while len(obstacles) < count:
        misses += 1
        if misses > 10000:
            raise ValueError(f'--obstacles: only {len(obstacles)} of {count} fit in a {size} m room '
                             f'with {gap} m gaps')
        box = rng.random() < 0.5
        if box:
            sx, sy = rng.uniform(0.2, 1.0, 2)
            radius = math.hypot(sx, sy) / 2.0
        else:
            radius = rng.uniform(0.1, 0.5)
        x, y = rng.uniform(-h + radius, h - radius, 2)
        if min(float(_rect_distance(x, y, r)) for r in keep_out) < radius + clearance:
            continue
        if len(reach) and np.min(np.hypot(centres[:, 0] - x, centres[:, 1] - y) - reach) < radius + gap:
            continue
        misses = 0
        centres = np.vstack([centres, (x, y)])
        reach = np.append(reach, radius)
        name = f'o{len(obstacles):04d}'
        height = round(float(rng.uniform(0.3, 1.2)), 3)
        if box:
            obstacles.append({'name': name, 'shape': 'box', 'x': round(float(x), 3), 'y': round(float(y), 3),
                              'yaw': round(float(rng.uniform(-math.pi, math.pi)), 4),
                              'size': [round(float(sx), 3), round(float(sy), 3), height]})
        else:
            obstacles.append({'name': name, 'shape': 'cylinder', 'x': round(float(x), 3), 'y': round(float(y), 3),
                              'radius': round(float(radius), 3), 'height': height})
    return {'name': f'random_{size:g}m_{count}_seed{seed}', 'bounds': [-h, -h, h, h],
            'wall': {'thickness': 0.1, 'height': 0.6}, 'obstacles': obstacles,
            'table': {'x': tx, 'y': ty, 'yaw': 0.0, 'size': list(tsize)},
            'block': {'size': 0.05, 'mass': 0.05, 'color': [0, 200, 0]},
            'robot_start': {'x': list(ROBOT_START[0]), 'y': list(ROBOT_START[1]), 'yaw': [-3.14159, 3.14159]},
            'block_region': {'x': list(BLOCK_REGION[0]), 'y': list(BLOCK_REGION[1]), 'yaw': [-0.785, 0.785]},
            'dropoff': {'x': tx, 'y': ty + 0.15, 'tolerance': 0.15}}


def _flow(value):
    """One YAML flow item: a mapping on one line."""
    if isinstance(value, dict):
        return '{' + ', '.join(f'{k}: {_flow(v)}' for k, v in value.items()) + '}'
    if isinstance(value, list):
        return '[' + ', '.join(_flow(v) for v in value) + ']'
    return str(value)


def to_yaml(data, header):
    lines = [f'# {header}']
    for key, value in data.items():
        if key == 'obstacles':
            lines.append('obstacles:' + ('' if value else ' []'))
            lines += [f'  - {_flow(o)}' for o in value]
        else:
            lines.append(f'{key}: {_flow(value)}')
    return '\n'.join(lines) + '\n'


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--size', type=float, default=100.0, help=f'room side (m), >= {MIN_SIZE:g}, default 100')
    parser.add_argument('--obstacles', type=int, default=2000, help='number of obstacles, default 2000')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--clearance', type=float, default=1.0,
                        help='free floor (m) around the start region, the block region and the table, default 1.0')
    parser.add_argument('--gap', type=float, default=0.3, help='gap (m) between obstacles, default 0.3')
    parser.add_argument('--out', required=True, help='world file to write')
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out)
    try:
        data = generate(args.size, args.obstacles, args.seed, args.clearance, args.gap)
        parse_world(data, out)
        command = (f'make_world --size {args.size:g} --obstacles {args.obstacles} --seed {args.seed} '
                   f'--clearance {args.clearance:g} --gap {args.gap:g}')
        out.write_text(to_yaml(data, f'Generated by {command} (DESIGN.md world schema).'))
        world = load_world(out)
        place(world, np.random.default_rng(args.seed), load_robot().footprint)
    except (OSError, ValueError) as err:
        print(f'make_world: {err}', file=sys.stderr)
        sys.exit(1)
    print(f'make_world: {out}: {len(world.obstacles)} obstacles in a {args.size:g} m x {args.size:g} m room')
