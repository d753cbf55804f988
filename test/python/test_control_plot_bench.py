# SPDX-License-Identifier: BSD-3-Clause
"""The command-line tools: plot_tracking writes PNGs from a tracking CSV; bench_planner ends with JSON."""
import json
import math

import numpy as np

from alandr.control.controllers import make_controller
from alandr.control.path_controller import FollowerParams
from alandr.control.tracking_log import TrackingLog
from alandr.planning import polyline
from alandr.tools import bench_planner, plot_tracking

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def tracking_csv(tmp_path):
    path = polyline.resample([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)], 0.25)
    ctl = make_controller(path, params=FollowerParams(controller='pd'))
    log = TrackingLog(path)
    x, y, yaw, t = 0.0, 0.0, 0.5, 0.0
    while t < 60.0:
        cmd = ctl.compute((x, y, yaw), t)
        log.add(t, (x, y, yaw), cmd)
        if cmd.state == 'done':
            break
        x, y = x + cmd.v * math.cos(yaw) * 0.05, y + cmd.v * math.sin(yaw) * 0.05
        yaw, t = yaw + cmd.omega * 0.05, t + 0.05
    out = tmp_path / 'track.csv'
    log.write_csv(out)
    return out


def test_plot_tracking_writes_pngs(tmp_path, capsys):
    csv = tracking_csv(tmp_path)
    assert plot_tracking.main([str(csv), '--separate', '--title', 'test run']) == 0
    files = [tmp_path / n for n in ('track.png', 'track_xy.png', 'track_path.png', 'track_position_error.png',
                                    'track_orientation_error.png')]
    for f in files:
        assert f.read_bytes()[:8] == PNG_MAGIC and f.stat().st_size > 5000, f
    assert 'position error: mean' in capsys.readouterr().out


def test_plot_tracking_refuses_a_bad_csv(tmp_path, capsys):
    bad = tmp_path / 'bad.csv'
    bad.write_text('a,b\n1,2\n')
    assert plot_tracking.main([str(bad)]) == 1
    assert 'missing column' in capsys.readouterr().err
    assert plot_tracking.main([str(tmp_path / 'none.csv')]) == 1


def test_bench_planner_prints_json_last(capsys):
    assert bench_planner.main(['--size', '120', '--plans', '5', '--obstacles', '10']) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    result = json.loads(last)
    for key in ('median_ms', 'p95_ms', 'plans', 'failures', 'mean_expansions', 'costmap_ms'):
        assert key in result
    assert result['plans'] == 5 and result['failures'] == 0
    assert result['median_ms'] > 0 and result['p95_ms'] >= result['median_ms']


def test_bench_grid_has_walls_and_obstacles():
    grid = bench_planner.random_grid(100, 8, np.random.default_rng(0))
    assert grid.shape == (100, 100) and grid[0].min() == 100 and grid[:, -1].min() == 100
    assert 0.02 < (grid[1:-1, 1:-1] == 100).mean() < 0.6
