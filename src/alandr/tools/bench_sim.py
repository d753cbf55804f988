# SPDX-License-Identifier: BSD-3-Clause
"""bench_sim: the simulator core alone, as fast as possible: the robot drives a circle, the lidar scans at its rate,
odometry, ground truth and joint states are computed at the odometry rate (what sim_node publishes, minus ROS).

    rosrun alandr bench_sim --world worlds/scene1.yaml --sim-seconds 120

Prints a progress line per 10 s of sim time and, on its last line, one JSON object:
{"rtf": ..., "sim_seconds": ..., "wall_seconds": ..., "cpu_seconds": ..., "rtf_cpu": ..., "steps": ..., "scans": ...,
"scan_ms": ..., "scan_cpu_ms": ..., ...}; rtf_cpu = sim seconds per CPU second of this process and scan_cpu_ms the
CPU time per scan (both less sensitive to other load than rtf and scan_ms, which are wall clock).
Any world file path works (not only those in worlds/).
"""
import argparse
import json
import sys
import time

from alandr.robot import load_robot
from alandr.sim.simulator import SimParams, Simulator
from alandr.sim.world import load_world


def run(world_path, sim_seconds, seed=0, v=0.2, omega=0.8, params=None):
    """Run the core for sim_seconds; returns the result dict."""
    params = params or SimParams(seed=seed)
    sim = Simulator(load_world(world_path), load_robot(), params)
    steps = int(round(sim_seconds / sim.dt))
    scans = 0
    scan_wall = scan_cpu = 0.0
    start, cpu_start = time.perf_counter(), time.process_time()
    for k in range(steps):
        sim.command(v, omega)
        sim.step()
        if sim.odom_due():
            sim.ground_truth()
            sim.joint_state()
        if sim.scan_due():
            t, c = time.perf_counter(), time.process_time()
            sim.scan()
            scan_wall += time.perf_counter() - t
            scan_cpu += time.process_time() - c
            scans += 1
        if (k + 1) % int(round(10.0 / sim.dt)) == 0:
            elapsed = time.perf_counter() - start
            print(f'bench_sim: {sim.time:.0f} s of sim time in {elapsed:.2f} s wall', flush=True)
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu_start
    return {'rtf': round(sim.time / wall, 2), 'sim_seconds': round(sim.time, 6), 'wall_seconds': round(wall, 4),
            'cpu_seconds': round(cpu, 4), 'rtf_cpu': round(sim.time / max(cpu, 1e-9), 2),
            'steps': steps, 'physics_step': sim.dt, 'scans': scans, 'lidar_rate_hz': params.lidar.rate_hz,
            'scan_ms': round(1000.0 * scan_wall / max(scans, 1), 4),
            'scan_cpu_ms': round(1000.0 * scan_cpu / max(scans, 1), 4),
            'collision_contacts': sim.physics.collision_count, 'world': str(world_path)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--world', required=True, help='world file (DESIGN.md schema), any path')
    parser.add_argument('--sim-seconds', type=float, default=120.0, help='sim time to run (s), default 120')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--v', type=float, default=0.2, help='forward speed of the circle (m/s)')
    parser.add_argument('--omega', type=float, default=0.8, help='turn rate of the circle (rad/s)')
    args = parser.parse_args(argv)
    try:
        result = run(args.world, args.sim_seconds, args.seed, args.v, args.omega)
    except ValueError as err:
        print(f'bench_sim: {err}', file=sys.stderr)
        sys.exit(1)
    print(json.dumps(result))
