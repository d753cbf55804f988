# SPDX-License-Identifier: BSD-3-Clause
"""alandr.task.map_view: the coverage that decides Initialise's mapping pass, and the viewpoints."""
import math

import numpy as np
import pytest

from alandr.planning.costmap import Costmap, CostmapParams
from alandr.task.map_view import map_coverage, to_map, viewpoints


def test_points_just_left_of_and_below_the_origin_are_off_the_grid():
    # 1 m x 1 m, all known, origin (0, 0); the sample points from -0.2 m on: those in (-0.1, 0) lie in cell -1,
    # not in cell 0 (int() truncation counted them as known and inflated the coverage)
    grid = np.zeros((10, 10), np.int8)
    region, margin, step = ((0.3, 0.7), (0.3, 0.7)), 0.5, 0.05
    xs = np.arange(0.3 - margin, 0.7 + margin, step)
    on = np.count_nonzero((xs >= 0.0) & (xs < 1.0))
    expected = on * on / (len(xs) * len(xs))
    assert map_coverage(grid, 0.1, (0.0, 0.0), (0.0, 0.0, 0.0), region, margin, step) == pytest.approx(expected)


def test_coverage_in_a_rotated_map_frame():
    # world rotated by 90 degrees in map: world (x, y) -> map (-y, x); only map x >= 0 is known
    grid = np.full((40, 40), -1, np.int8)
    grid[:, 20:] = 0                                   # origin (-1, -1), res 0.05: map x >= 0
    region = ((-0.5, 0.5), (-0.5, 0.5))
    cov = map_coverage(grid, 0.05, (-1.0, -1.0), (0.0, 0.0, math.pi / 2), region, 0.0)
    # map x = -world y >= 0: world y <= 0, i.e. the half of the samples with y in [-0.5, 0]
    ys = np.arange(-0.5, 0.5, 0.05)
    assert cov == pytest.approx(np.count_nonzero(-ys >= -1e-12) / len(ys), abs=0.051)
    assert cov == pytest.approx(0.5, abs=0.06)


def test_to_map_composes_the_frame():
    x, y, yaw = to_map((1.0, 2.0, math.pi / 2), 1.0, 0.0, 0.25)
    assert (float(x), float(y), yaw) == pytest.approx((1.0, 3.0, math.pi / 2 + 0.25))


def test_viewpoints_skip_obstacles_prefer_known_cells_then_the_nearest():
    grid = np.zeros((60, 60), np.int8)                 # 3 m x 3 m at 0.05 m, origin (0, 0)
    grid[:, 40:] = -1                                  # x >= 2.0 unknown
    grid[:, 5] = 100                                   # a wall at x = 0.25..0.3
    costmap = Costmap(grid, 0.05, (0.0, 0.0), CostmapParams(allow_unknown=True, robot_radius_m=0.1))
    target, robot = (1.5, 1.5), (0.8, 1.5)
    views = viewpoints(costmap, (0.0, 0.0, 0.0), target, robot, (1.0, 1.25), directions=8)
    assert views, 'no viewpoint found'
    for x, y, yaw in views:
        assert math.hypot(x - target[0], y - target[1]) in (pytest.approx(1.0), pytest.approx(1.25))
        assert yaw == pytest.approx(math.atan2(target[1] - y, target[0] - x))
        c, r = costmap.world_to_cell(x, y)
        assert 0 <= c < 60 and 0 <= r < 60 and not costmap.lethal[r, c]
    known = [not costmap.unknown[costmap.world_to_cell(x, y)[::-1]] for x, y, _ in views]
    assert known == sorted(known, reverse=True), 'known cells first'
    n_known = sum(known)
    dists = [math.hypot(x - robot[0], y - robot[1]) for x, y, _ in views[:n_known]]
    assert dists == sorted(dists)
    assert views[0][:2] == pytest.approx((0.5, 1.5)), 'the nearest known point west of the target'
    assert all(x > 0.3 for x, _, _ in views), 'points on or beyond the wall (x = 0.25) are off the lethal cells'
