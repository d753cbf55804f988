# SPDX-License-Identifier: BSD-3-Clause
"""Random placement on 1000 seeds: inside the regions, clear of every obstacle (checked independently)."""
import math
import pathlib

import numpy as np
import pytest

from alandr.robot import load_robot
from alandr.sim.placement import PlacementParams, place, polygon_distance, rectangle
from alandr.sim.world import load_world

TOP = pathlib.Path(__file__).resolve().parents[2]
WORLD = load_world(TOP / 'worlds' / 'scene1.yaml')
FOOTPRINT = load_robot().footprint
MARGIN = PlacementParams().margin


def outline(pose, x0, y0, x1, y1, step=0.005):
    """Points every `step` m along a rectangle's border, in world."""
    pts = []
    for (ax, ay), (bx, by) in (((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))):
        n = max(2, int(math.ceil(math.hypot(bx - ax, by - ay) / step)))
        t = np.linspace(0.0, 1.0, n, endpoint=False)[:, None]
        pts.append(np.hstack([ax + t * (bx - ax), ay + t * (by - ay)]))
    local = np.vstack(pts)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return local @ np.array([[c, s], [-s, c]]) + np.array(pose[:2])


def point_distances(points, world):
    """Distance of each point to the nearest wall/obstacle/table (0 inside), by box-local clamping."""
    best = np.full(len(points), np.inf)
    for box in world.static_boxes():
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        d = points - np.array([box.x, box.y])
        local = np.abs(np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1))
        outside = np.maximum(local - np.array(box.size[:2]) / 2, 0.0)
        best = np.minimum(best, np.linalg.norm(outside, axis=1))
    for cyl in world.static_cylinders():
        best = np.minimum(best, np.maximum(np.linalg.norm(points - [cyl.x, cyl.y], axis=1) - cyl.radius, 0.0))
    return best


def inside_rect(point, pose, x0, y0, x1, y1):
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = point[0] - pose[0], point[1] - pose[1]
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    return x0 <= lx <= x1 and y0 <= ly <= y1


def test_placement_respects_regions_and_clearance_on_1000_seeds():
    h = WORLD.block.size / 2
    centres = [(o.x, o.y) for o in WORLD.obstacles] + [(WORLD.table.x, WORLD.table.y)]
    for seed in range(1000):
        robot, block = place(WORLD, np.random.default_rng(seed), FOOTPRINT)
        for pose, region in ((robot, WORLD.robot_start), (block, WORLD.block_region)):
            assert region.x[0] <= pose[0] <= region.x[1] and region.y[0] <= pose[1] <= region.y[1], (seed, pose)
            assert region.yaw[0] <= pose[2] <= region.yaw[1], (seed, pose)
        robot_pts = outline(robot, *FOOTPRINT)
        block_pts = outline(block, -h, -h, h, h, step=0.002)
        assert point_distances(robot_pts, WORLD).min() >= MARGIN - 1e-9, seed
        assert point_distances(block_pts, WORLD).min() >= MARGIN - 1e-9, seed
        assert not any(inside_rect(c, robot, *FOOTPRINT) for c in centres), seed
        assert not any(inside_rect(p, robot, *FOOTPRINT) for p in block_pts), seed


def test_same_seed_same_placement_and_seeds_differ():
    a = place(WORLD, np.random.default_rng(7), FOOTPRINT)
    b = place(WORLD, np.random.default_rng(7), FOOTPRINT)
    c = place(WORLD, np.random.default_rng(8), FOOTPRINT)
    assert a == b and a != c


def test_polygon_distance_cases():
    unit = rectangle(0.0, 0.0, 0.0, -0.5, -0.5, 0.5, 0.5)
    assert polygon_distance(unit, rectangle(2.0, 0.0, 0.0, -0.5, -0.5, 0.5, 0.5)) == pytest.approx(1.0)
    assert polygon_distance(unit, rectangle(0.5, 0.5, 0.3, -0.5, -0.5, 0.5, 0.5)) == 0.0
    diamond = rectangle(1.5 + math.sqrt(0.5), 0.0, math.pi / 4, -0.5, -0.5, 0.5, 0.5)
    assert polygon_distance(unit, diamond) == pytest.approx(1.0)


def test_impossible_region_raises_naming_the_key():
    import dataclasses
    crowded = dataclasses.replace(WORLD, robot_start=dataclasses.replace(WORLD.robot_start, x=(2.8, 2.8),
                                                                         y=(-2.0, -2.0)))   # on the table
    with pytest.raises(ValueError, match='robot_start'):
        place(crowded, np.random.default_rng(0), FOOTPRINT, PlacementParams(max_attempts=50))
