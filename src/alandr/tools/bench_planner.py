# SPDX-License-Identifier: BSD-3-Clause
"""bench_planner: time the global planner on a 400 x 400 grid with random obstacles.

    rosrun alandr bench_planner [--size 400] [--resolution 0.05] [--obstacles 60] [--plans 100] [--seed 1]
                                [--unknown-border 0] [--fresh] [--search-margin 1.0]

The grid has walls round it and `--obstacles` random boxes and discs; start/goal pairs are drawn from the free cells
of the largest connected free region of the inflated costmap (so every pair is plannable). Each plan is
astar.plan() (A*, simplification, resampling) on a costmap built once; the costmap build is timed separately.
`--unknown-border N` puts the grid inside N unknown cells on each side, planned through (allow_unknown), like a
SLAM map larger than the room; `--fresh` plans each pair on a costmap of its own, as planner_node does after every
map update, so every plan builds its search (the build of the costmap itself is not counted); `--search-margin` is
PlannerParams.search_margin_m (< 0: A* searches the whole map).
Prints a summary line and, on its last line, JSON with median_ms, p95_ms, max_ms, mean_ms (wall clock per plan),
median_cpu_ms, p95_cpu_ms (process CPU time: less sensitive to other load on the machine), plans, failures,
mean_expansions, mean_path_m, costmap_ms, grid, free_fraction and goal_ms (the design goal, 50 ms median).
"""
import argparse
import json
import sys
import time

import numpy as np

from alandr.planning import astar
from alandr.planning.costmap import Costmap, CostmapParams


def random_grid(size, obstacles, rng):
    """int8 occupancy grid (0 free, 100 occupied) with a border wall and random boxes and discs."""
    grid = np.zeros((size, size), np.int8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 100
    rows, cols = np.mgrid[0:size, 0:size]
    for _ in range(obstacles):
        x, y = rng.integers(0, size, 2)
        if rng.random() < 0.6:
            w, h = rng.integers(size // 80 + 1, size // 10 + 2, 2)
            grid[y:y + h, x:x + w] = 100
        else:
            r = rng.integers(size // 100 + 1, size // 25 + 2)
            grid[(rows - y) ** 2 + (cols - x) ** 2 <= r * r] = 100
    return grid


def run(size=400, resolution=0.05, obstacles=60, plans=100, seed=1, unknown_border=0, fresh=False,
        search_margin=1.0):
    rng = np.random.default_rng(seed)
    grid = random_grid(size, obstacles, rng)
    params = CostmapParams()
    if unknown_border > 0:
        grid = np.pad(grid, unknown_border, constant_values=-1)
        params.allow_unknown = True
    t0 = time.perf_counter()
    costmap = Costmap(grid, resolution, params=params)
    labels = costmap.components()
    costmap_ms = (time.perf_counter() - t0) * 1e3
    inner = labels[unknown_border:unknown_border + size, unknown_border:unknown_border + size]  # pairs in the grid
    counts = np.bincount(inner[inner > 0])
    free = np.argwhere(inner == int(np.argmax(counts))) + unknown_border
    planner = astar.PlannerParams(search_margin_m=search_margin)
    times, cpu, expansions, lengths, failures = [], [], [], [], 0
    for _ in range(plans):
        a, b = free[rng.choice(len(free), 2, replace=False)]
        start = costmap.cell_to_world(a[1], a[0])
        goal = costmap.cell_to_world(b[1], b[0])
        if fresh:
            costmap = Costmap(grid, resolution, params=params)
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            result = astar.plan(costmap, start, goal, planner)
        except astar.PlanningError:
            failures += 1
            continue
        finally:
            times.append((time.perf_counter() - t0) * 1e3)
            cpu.append((time.process_time() - c0) * 1e3)
        expansions.append(result.expansions)
        lengths.append(result.length)
    times = np.array(times)
    return {'median_ms': round(float(np.median(times)), 3), 'p95_ms': round(float(np.percentile(times, 95)), 3),
            'max_ms': round(float(times.max()), 3), 'mean_ms': round(float(times.mean()), 3),
            'median_cpu_ms': round(float(np.median(cpu)), 3), 'p95_cpu_ms': round(float(np.percentile(cpu, 95)), 3),
            'plans': int(plans),
            'failures': failures, 'mean_expansions': round(float(np.mean(expansions)), 1) if expansions else 0.0,
            'mean_path_m': round(float(np.mean(lengths)), 3) if lengths else 0.0,
            'costmap_ms': round(costmap_ms, 3), 'grid': list(grid.shape), 'resolution': resolution,
            'unknown_border': unknown_border, 'fresh': fresh, 'search_margin_m': search_margin,
            'obstacles': obstacles, 'free_fraction': round(float((~costmap.lethal).mean()), 3), 'seed': seed,
            'goal_ms': 50.0}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--size', type=int, default=400, help='grid cells per side')
    parser.add_argument('--resolution', type=float, default=0.05, help='m per cell')
    parser.add_argument('--obstacles', type=int, default=60, help='random boxes and discs')
    parser.add_argument('--plans', type=int, default=100, help='start/goal pairs')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--unknown-border', type=int, default=0, help='unknown cells round the grid')
    parser.add_argument('--fresh', action='store_true', help='a new costmap for every plan')
    parser.add_argument('--search-margin', type=float, default=astar.PlannerParams().search_margin_m,
                        help='PlannerParams.search_margin_m, m (< 0: the whole map)')
    args = parser.parse_args(argv)
    if args.size < 10 or args.plans < 1 or not args.resolution > 0 or args.unknown_border < 0:
        parser.error('--size must be >= 10, --plans >= 1, --resolution > 0, --unknown-border >= 0')
    result = run(args.size, args.resolution, args.obstacles, args.plans, args.seed, args.unknown_border, args.fresh,
                 args.search_margin)
    size = 'x'.join(str(n) for n in reversed(result['grid']))
    print(f'planner on {size} cells ({args.obstacles} obstacles, {args.plans} plans): median '
          f'{result["median_ms"]:.1f} ms, p95 {result["p95_ms"]:.1f} ms, max {result["max_ms"]:.1f} ms '
          f'(CPU median {result["median_cpu_ms"]:.1f} ms), {result["failures"]} failures')
    print(json.dumps(result))
    return 0 if result['failures'] == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
