# SPDX-License-Identifier: BSD-3-Clause
"""bench_ik: convergence and speed of the UR3 Newton-Raphson IK on random reachable poses.

    rosrun alandr bench_ik [--samples 1000] [--seed-mode random|home|near] [--seed 1] [--max-iterations 40]
                           [--no-analytic-seeds]

Each target is FK of a uniformly random configuration within the joint limits (so it is reachable); the solver
starts from another random configuration (``random``, the hard case), from the transit pose (``home``) or from the
target configuration plus 0.1 rad of noise (``near``: an arm tracking a moving goal). --no-analytic-seeds times the
report's Newton-Raphson alone (no closed-form seeds). Prints a summary line and,
on its last line, one JSON object: converged_fraction, median_ms, p95_ms, max_ms, mean_ms (wall clock),
median_cpu_ms (process CPU time: less sensitive to other loads on the machine), max_position_error_m,
max_orientation_error_rad, median_iterations, mean_attempts, samples, seed_mode and the design goals.
"""
import argparse
import json
import sys
import time

import numpy as np

from alandr.arm.ik import IKParams, IKSolver
from alandr.arm.ur3 import load_ur3


def run(samples=1000, seed_mode='random', seed=1, max_iterations=None, analytic_seeds=True):
    model = load_ur3()
    params = IKParams(analytic_seeds=analytic_seeds)
    if max_iterations is not None:
        params = IKParams(max_iterations=max_iterations, analytic_seeds=analytic_seeds)
    solver = IKSolver(model, params)
    rng = np.random.default_rng(seed)
    lower, upper = np.array(model.limits.lower), np.array(model.limits.upper)
    times, cpu_times, iterations, attempts = [], [], [], []
    converged, worst_p, worst_w = 0, 0.0, 0.0
    for _ in range(samples):
        q_true = rng.uniform(lower, upper)
        if seed_mode == 'random':
            q_seed = rng.uniform(lower, upper)
        elif seed_mode == 'home':
            q_seed = model.home
        else:
            q_seed = np.clip(q_true + rng.normal(0.0, 0.1, 6), lower, upper)
        T_target = model.fk(q_true)
        start, start_cpu = time.perf_counter(), time.process_time()
        result = solver.solve(T_target, q_seed)
        times.append((time.perf_counter() - start) * 1000.0)
        cpu_times.append((time.process_time() - start_cpu) * 1000.0)
        iterations.append(result.iterations)
        attempts.append(result.attempts)
        if result.success:
            converged += 1
            worst_p = max(worst_p, result.position_error_m)
            worst_w = max(worst_w, result.orientation_error_rad)
    times = np.array(times)
    return {
        'converged_fraction': converged / samples,
        'median_ms': float(np.median(times)),
        'p95_ms': float(np.percentile(times, 95)),
        'max_ms': float(times.max()),
        'mean_ms': float(times.mean()),
        'median_cpu_ms': float(np.median(cpu_times)),
        'max_position_error_m': worst_p,
        'max_orientation_error_rad': worst_w,
        'median_iterations': float(np.median(iterations)),
        'mean_attempts': float(np.mean(attempts)),
        'samples': samples,
        'seed_mode': seed_mode,
        'analytic_seeds': analytic_seeds,
        'goal_converged_fraction': 0.995,
        'goal_median_ms': 2.0,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--samples', type=int, default=1000)
    parser.add_argument('--seed-mode', choices=('random', 'home', 'near'), default='random')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--max-iterations', type=int, default=None)
    parser.add_argument('--no-analytic-seeds', action='store_true', help="the report's Newton-Raphson alone")
    args = parser.parse_args(argv)
    if args.samples < 1:
        parser.error('--samples must be >= 1')
    summary = run(args.samples, args.seed_mode, args.seed, args.max_iterations, not args.no_analytic_seeds)
    print(f"IK: {summary['converged_fraction'] * 100:.1f} % of {args.samples} converged, median "
          f"{summary['median_ms']:.2f} ms, p95 {summary['p95_ms']:.2f} ms, worst error "
          f"{summary['max_position_error_m'] * 1000:.3f} mm / {summary['max_orientation_error_rad']:.5f} rad")
    print(json.dumps(summary))
    return 0


if __name__ == '__main__':
    sys.exit(main())
