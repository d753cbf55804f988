# SPDX-License-Identifier: BSD-3-Clause
"""Random placement on 1000 seeds: inside the regions, clear of every obstacle (checked independently)."""
import math
import pathlib

import numpy as np
import pytest

from alandr.robot import load_robot
from alandr.sim.placement import (PlacementParams, block_clearance, place, polygon_distance, rectangle,
                                  robot_clearance, robot_pose_problem)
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


# ---------------------------------------------------------------------------------- regions without a free pose
def _edited(**regions):
    import dataclasses
    return dataclasses.replace(WORLD, **{k: dataclasses.replace(getattr(WORLD, k), **v) for k, v in regions.items()})


BLOCKED_REGIONS = [
    # (description, world edit, key)
    ('robot start on the table', dict(robot_start=dict(x=(2.6, 3.0), y=(-2.1, -1.9))), 'robot_start'),
    ('robot start inside the sofa', dict(robot_start=dict(x=(-1.4, -1.2), y=(-2.4, -1.2))), 'robot_start'),
    ('robot start 0.2 m from the west wall', dict(robot_start=dict(x=(-3.9, -3.8), y=(-2.9, 2.9))), 'robot_start'),
    ('block inside the cabinet', dict(block_region=dict(x=(1.8, 2.0), y=(-1.4, -0.6))), 'block_region'),
    ('block on the pillar', dict(block_region=dict(x=(0.6, 0.6), y=(-2.2, -2.2))), 'block_region'),
]


@pytest.mark.parametrize('description,edit,key', BLOCKED_REGIONS, ids=[b[0] for b in BLOCKED_REGIONS])
def test_region_without_a_free_pose_is_refused_at_once(description, edit, key):
    """No rejection draw at all: the free floor eroded by the footprint misses the region (was 2000 draws, 11-25 s)."""
    import time
    world = _edited(**edit)
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    t = time.process_time()
    with pytest.raises(ValueError, match=rf'{key}: no (robot|block) pose with 0.05 m clearance') as err:
        place(world, rng, FOOTPRINT)
    assert time.process_time() - t < 1.0, 'refused by the raster check, not after the draws'
    if key == 'block_region':
        assert 'block_region' in str(err.value)
    else:
        assert rng.bit_generator.state == state, 'no pose was drawn'


NARROW_BUT_FREE = [
    # a robot_start line 0.25 m from the west wall: only yaws within 0.04 rad of +-90 deg fit (0.38 m wide footprint,
    # 0.05 m margin), 2.7 % of the draws
    ('robot start next to the west wall', dict(robot_start=dict(x=(-3.75, -3.75), y=(-0.5, 0.5)))),
    # a block region 0.055 m from the west wall at yaw 0 (0.05 m block, 0.05 m margin)
    ('block next to the west wall', dict(block_region=dict(x=(-3.92, -3.92), y=(-1.0, 1.0), yaw=(0.0, 0.0)))),
]


@pytest.mark.parametrize('description,edit', NARROW_BUT_FREE, ids=[n[0] for n in NARROW_BUT_FREE])
def test_narrow_regions_that_have_a_free_pose_are_not_refused(description, edit):
    world = _edited(**edit)
    robot, block = place(world, np.random.default_rng(3), FOOTPRINT)
    assert robot_clearance(world, robot, FOOTPRINT) >= MARGIN
    assert block_clearance(world, block, robot, FOOTPRINT) >= MARGIN


# ------------------------------------------------------------------------------------------- given robot poses
BAD_POSES = [
    # (description, pose, text that must appear in the message)
    ('inside the sofa', (-1.3, -1.85, 0.0), 'sofa'),
    ('overlapping the west wall', (-3.9, 0.0, 0.0), 'wall_west'),
    ('overlapping the plant by 1 cm', (-1.5 - 0.2 - 0.21, 0.5, 0.0), 'plant'),
    ('outside the room', (6.0, 0.0, 0.0), 'outside the room'),
    ('far outside the room', (-40.0, 25.0, 1.0), 'outside the room'),
    ('not finite', (float('nan'), 0.0, 0.0), 'not finite'),
]


@pytest.mark.parametrize('description,pose,text', BAD_POSES, ids=[b[0] for b in BAD_POSES])
def test_bad_robot_pose_is_named(description, pose, text):
    problem = robot_pose_problem(WORLD, pose, FOOTPRINT)
    assert problem is not None and text in problem, problem
    assert 'pose (' in problem


def test_free_robot_poses_have_no_problem():
    assert robot_pose_problem(WORLD, (-2.7, -2.0, 0.5), FOOTPRINT) is None
    for seed in range(20):
        robot, _ = place(WORLD, np.random.default_rng(seed), FOOTPRINT)
        assert robot_pose_problem(WORLD, robot, FOOTPRINT) is None


def test_unnamed_obstacles_are_named_by_their_index():
    import dataclasses
    unnamed = dataclasses.replace(WORLD, obstacles=[dataclasses.replace(o, name='') for o in WORLD.obstacles])
    assert 'obstacles[0]' in robot_pose_problem(unnamed, (-1.3, -1.85, 0.0), FOOTPRINT)
