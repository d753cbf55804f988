# SPDX-License-Identifier: BSD-3-Clause
"""synthetic_carmen: the readers take its log, its beams end on the walls, its noise is the asked one, and slam_bench
maps it against the truth."""
import gzip
import json
import math
import subprocess

import numpy as np
import pytest

from alandr.tools import carmen_to_bag, synthetic_carmen
from alandr.tools.carmen_to_bag import beam_angles, compose, inverse

QUIET = dict(range_noise=0.0, odom_noise_trans=0.0, odom_noise_rot=0.0)


def test_the_readers_take_it_and_its_reference_is_the_driven_ring():
    log = carmen_to_bag.read_carmen(synthetic_carmen.log_lines(seed=2, laps=1, **QUIET))
    poses = synthetic_carmen.ring_path(0.5, 1)
    assert log.skipped_total == 0 and len(log.scans) == len(poses) == 177
    for s, pose in zip(log.scans, poses):
        assert compose(inverse(pose), s['reference']) == pytest.approx((0.0, 0.0, 0.0), abs=2e-6)
    # Without noise the chained odometry is the truth (the reset lines do not leak into it).
    for a, b in zip(log.scans, log.scans[1:]):
        odom, truth = compose(inverse(a['odom']), b['odom']), compose(inverse(a['reference']), b['reference'])
        assert odom == pytest.approx(truth, abs=2e-6)


def _crosses(p, q, a, b):
    """Whether segment p-q crosses segment a-b (orientation signs; touching does not count)."""
    def side(u, v, w):
        return np.sign((v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]))
    return side(p, q, a) * side(p, q, b) < 0 and side(a, b, p) * side(a, b, q) < 0


def _distance_to_segment(p, a, b):
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return np.linalg.norm(p - (a + t * (b - a)))


def test_every_beam_ends_on_the_first_wall_along_it():
    lines = synthetic_carmen.log_lines(seed=3, laps=1, **QUIET)
    starts, edges = synthetic_carmen.room(np.random.default_rng(3))
    walls = [(a, a + e) for a, e in zip(starts, edges)]
    scans = carmen_to_bag.read_carmen(lines).scans
    first, step = beam_angles(synthetic_carmen.BEAMS)
    checked = 0
    for s in scans[::20]:
        x, y, theta = s['reference']
        for i, r in enumerate(s['ranges']):
            assert r < synthetic_carmen.MAX_RANGE, 'the room is closed: every beam returns'
            a = theta + first + i * step
            end = np.array([x + r * math.cos(a), y + r * math.sin(a)])
            # On a wall (ranges are written to the mm) ...
            d = min(_distance_to_segment(end, w[0], w[1]) for w in walls)
            assert d < 1e-3
            # ... and no wall before it.
            short = np.array([x, y]) + 0.995 * (end - np.array([x, y]))
            assert not any(_crosses((x, y), short, w[0], w[1]) for w in walls)
            checked += 1
    assert checked == 9 * synthetic_carmen.BEAMS


def test_range_noise_is_the_asked_one():
    quiet = carmen_to_bag.read_carmen(synthetic_carmen.log_lines(seed=4, laps=1, **QUIET)).scans
    noisy = carmen_to_bag.read_carmen(synthetic_carmen.log_lines(seed=4, laps=1, range_noise=0.02)).scans
    diff = np.array([np.subtract(n['ranges'], q['ranges']) for n, q in zip(noisy, quiet)]).ravel()
    assert abs(diff.mean()) < 0.001 and diff.std() == pytest.approx(0.02, rel=0.05)


def test_main_writes_a_gzipped_log_and_refuses_a_bad_option(tmp_path, capsys):
    out = str(tmp_path / 'syn.log.gz')
    assert synthetic_carmen.main([out, '--laps', '1', '--step', '1.0']) == 0
    assert capsys.readouterr().out.strip() == out + ': 89 scans'
    with gzip.open(out, 'rt') as f:
        assert sum(line.startswith('FLASER') for line in f) == 89
    assert synthetic_carmen.main([out, '--range-noise', '-0.1']) == 2
    assert '--range-noise must be at least 0, got -0.1' in capsys.readouterr().err


def _bench(package_binary, log, *args):
    run = subprocess.run([package_binary('slam_bench'), '--carmen', log, *args], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_slam_bench_maps_it_within_a_few_centimetres_of_the_truth(tmp_path, package_binary):
    """The default log (two laps, 1 cm range noise, 2 % odometry noise) through the one map: measured ATE 0.026 m,
    the trajectory 0.07 % too small."""
    out = str(tmp_path / 'syn.log.gz')
    assert synthetic_carmen.main([out]) == 0
    bench = _bench(package_binary, out)
    assert bench['ate_rmse_m'] < 0.10 and not bench['lost']
    assert abs(bench['estimate_scale'] - 1.0) < 0.005


def test_a_laser_offset_moves_the_beams_and_reference_laser_writes_the_lasers_poses():
    centre = carmen_to_bag.read_carmen(synthetic_carmen.log_lines(seed=5, laps=1, **QUIET)).scans
    ahead = synthetic_carmen.log_lines(seed=5, laps=1, laser_offset=0.2, reference='laser', **QUIET)
    assert ahead[0].split()[:3] == ['PARAM', 'robot_frontlaser_offset', '0.2']
    ahead = carmen_to_bag.read_carmen(ahead).scans
    forward = synthetic_carmen.BEAMS // 2  # the beam along the heading (-90 deg + 90 x 1 deg)
    shorter = [c['ranges'][forward] - a['ranges'][forward] for c, a in zip(centre, ahead)]
    # Most forward beams end on a wall across the heading: 0.2 m further ahead, they are 0.2 m shorter.
    assert np.median(shorter) == pytest.approx(0.2, abs=1e-3)
    for c, a in zip(centre, ahead):
        assert a['reference'] == pytest.approx(compose(c['reference'], (0.2, 0.0, 0.0)), abs=2e-6)


def test_slam_bench_estimates_the_centre_and_compares_the_point_the_reference_gives(tmp_path, package_binary):
    """A laser 0.2 m ahead of the centre: with the centre's poses as reference the estimate is the centre's (measured
    ATE 0.025 m; with the offset ignored or its sign turned it would be 0.2 or 0.4 m off); with the laser's poses as
    reference --reference-point laser compares those (0.009 m against 0.110 m)."""
    logs = {}
    for reference in ('base', 'laser'):
        logs[reference] = str(tmp_path / ('%s.log.gz' % reference))
        assert synthetic_carmen.main([logs[reference], '--laser-offset', '0.2', '--reference', reference]) == 0
    centre = _bench(package_binary, logs['base'])
    assert centre['reference_point'] == 'base' and centre['ate_rmse_m'] < 0.10
    at_base = _bench(package_binary, logs['laser'])
    at_laser = _bench(package_binary, logs['laser'], '--reference-point', 'laser')
    assert at_laser['reference_point'] == 'laser'
    assert at_base['ate_rmse_m'] > 0.08 and at_laser['ate_rmse_m'] < 0.5 * at_base['ate_rmse_m']
    run = subprocess.run([package_binary('slam_bench'), '--carmen', logs['base'], '--reference-point', 'top'],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "--reference-point takes base or laser, not 'top'" in run.stderr
