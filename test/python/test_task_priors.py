# SPDX-License-Identifier: BSD-3-Clause
"""World priors (walls, table) and the approach choice on a map (alandr.task.priors, alandr.task.approach)."""
import doctest
import math

import numpy as np
import pytest

from alandr.arm.reach import GraspPlanner
from alandr.arm.ur3 import load_ur3
from alandr.robot import load_robot
from alandr.sim.world import load_world
from alandr.task import approach, delivery, evaluation, map_view, priors, search
from alandr.task.approach import choose_on_map, keep_out_violated, rectangles_overlap
from alandr.task.priors import burn_priors
from alandr.tools.map_from_world import rasterize
from alandr.planning.costmap import Costmap, CostmapParams
from alandr.planning.docking import plan_docking, robot_rectangles

WORLD = load_world('worlds/scene1.yaml')
TABLE = WORLD.table
KEEP_OUT = [(TABLE.x, TABLE.y, TABLE.yaw, TABLE.size[0], TABLE.size[1])]
RES = 0.05


@pytest.fixture(scope='module')
def planner():
    return GraspPlanner(load_ur3(), load_robot())


@pytest.mark.parametrize('module', [approach, delivery, evaluation, map_view, priors, search])
def test_docstring_examples(module):
    failures, tried = doctest.testmod(module)
    assert tried > 0 and failures == 0


def cell_centres(grid, origin):
    xs = origin[0] + (np.arange(grid.shape[1]) + 0.5) * RES
    ys = origin[1] + (np.arange(grid.shape[0]) + 0.5) * RES
    return np.meshgrid(xs, ys)


@pytest.mark.parametrize('frame', [(0.0, 0.0, 0.0), (0.7, -0.4, 0.5), (-1.0, 2.0, -2.5)])
def test_priors_occupy_the_table_and_the_outside_in_any_map_frame(frame):
    grid = np.full((240, 240), -1, np.int8)
    origin = (-6.0, -6.0)
    out = burn_priors(grid, RES, origin, frame, WORLD)
    mx, my = cell_centres(grid, origin)
    c, s = math.cos(frame[2]), math.sin(frame[2])
    wx, wy = c * (mx - frame[0]) + s * (my - frame[1]), -s * (mx - frame[0]) + c * (my - frame[1])
    x0, y0, x1, y1 = WORLD.bounds
    outside = (wx < x0) | (wx > x1) | (wy < y0) | (wy > y1)
    on_table = (np.abs(wx - TABLE.x) <= TABLE.size[0] / 2) & (np.abs(wy - TABLE.y) <= TABLE.size[1] / 2)
    assert np.all(out[outside | on_table] == 100)
    assert np.all(out[~(outside | on_table)] == -1)                 # nothing else is invented
    assert on_table.sum() * RES ** 2 == pytest.approx(TABLE.size[0] * TABLE.size[1], rel=0.1)
    assert np.all(grid == -1)                                         # the input is not modified


def test_keep_out_is_exact_geometry():
    rects = robot_rectangles(load_robot())
    # beside the table's north edge (y = -1.7), facing east: the footprint's half-width is 0.19 m
    assert not keep_out_violated((2.7, -1.7 + 0.19 + 0.09, 0.0), rects, KEEP_OUT, 0.08)
    assert keep_out_violated((2.7, -1.7 + 0.19 + 0.07, 0.0), rects, KEEP_OUT, 0.08)
    square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    diamond = [(1.5, 0.5), (2.0, 0.0), (2.5, 0.5), (2.0, 1.0)]
    assert not rectangles_overlap(square, diamond) and rectangles_overlap(square, [(0.5, 0.5), (2, 0), (2, 1), (1, 2)])


def unseen_east(grid, origin, x_from):
    out = grid.copy()
    mx, _ = cell_centres(grid, origin)
    out[mx > x_from] = -1
    return out


@pytest.mark.parametrize('shift', [0.0, 0.013, 0.026, 0.041])
def test_dropoff_approach_behind_the_cabinet_is_right_first_time(planner, shift):
    """The table is unknown to the map (behind the cabinet): with the priors the chosen approach keeps the table
    margin, reaches the drop-off and has a docking plan on the true map (any grid alignment)."""
    grid, origin = rasterize(WORLD, RES, 0.2)
    origin = (origin[0] + shift, origin[1] + shift)
    frame = (shift, shift, 0.0)                                       # the map is the world shifted by `shift`
    seen = burn_priors(unseen_east(grid, origin, 1.75 + shift), RES, origin, frame, WORLD)
    robot = (0.35, -0.46, 2.09)                                       # where the block was picked
    choice = choose_on_map(planner, seen, RES, origin, frame, (WORLD.dropoff.x, WORLD.dropoff.y), 'place', robot,
                           surface_z=TABLE.top, keep_out=KEEP_OUT, keep_out_margin_m=0.08)
    assert choice.approach.ok, choice.approach.reason
    pose = choice.approach.pose
    rects = robot_rectangles(load_robot())
    assert not keep_out_violated(pose, rects, KEEP_OUT, 0.08)
    assert approach.reachable(planner, (WORLD.dropoff.x, WORLD.dropoff.y), pose, 'place', TABLE.top)
    # the same pose is accepted on the true map (a docking plan exists with the cabinet and the table mapped)
    truth = choose_on_map(planner, burn_priors(grid, RES, origin, frame, WORLD), RES, origin, frame,
                          (WORLD.dropoff.x, WORLD.dropoff.y), 'place', robot, surface_z=TABLE.top,
                          keep_out=KEEP_OUT, keep_out_margin_m=0.08)
    assert truth.approach.ok and truth.dock_failures == 0
    assert math.dist(truth.approach.pose[:2], pose[:2]) < 1e-6


@pytest.mark.parametrize('purpose, target, robot', [
    ('pick', (1.126, -0.329), (-0.5, -0.3, 0.0)),
    ('place', (WORLD.dropoff.x, WORLD.dropoff.y), (0.35, -0.46, 2.09))])
def test_cropping_a_slam_sized_map_to_the_bounds_changes_no_choice(planner, purpose, target, robot):
    room, room_origin = rasterize(WORLD, RES, 0.2)
    big = np.full((512, 512), -1, np.int8)                      # hector-style: the room inside a 25.6 m grid
    r0, c0 = 200, 190
    big[r0:r0 + room.shape[0], c0:c0 + room.shape[1]] = room
    origin = (room_origin[0] - c0 * RES, room_origin[1] - r0 * RES)
    frame = (0.0, 0.0, 0.0)
    part, part_origin = priors.crop_to_bounds(big, RES, origin, frame, WORLD)
    assert part.shape[0] * part.shape[1] < big.size / 10
    choices = [choose_on_map(planner, burn_priors(g, RES, o, frame, WORLD), RES, o, frame, target, purpose, robot,
                             surface_z=TABLE.top if purpose == 'place' else 0.0, keep_out=KEEP_OUT,
                             keep_out_margin_m=0.08, straight_in=purpose == 'place')
               for g, o in ((big, origin), (part, part_origin))]
    assert choices[0].approach.ok, choices[0].approach.reason
    assert choices[1].approach.pose == pytest.approx(choices[0].approach.pose, abs=1e-9)
    assert choices[1].dock_failures == choices[0].dock_failures


def test_without_priors_an_approach_into_the_unseen_table_is_taken(planner):
    grid, origin = rasterize(WORLD, RES, 0.2)
    seen = unseen_east(grid, origin, 1.75)
    choice = choose_on_map(planner, seen, RES, origin, (0.0, 0.0, 0.0), (WORLD.dropoff.x, WORLD.dropoff.y), 'place',
                           (0.35, -0.46, 2.09), surface_z=TABLE.top)
    assert choice.approach.ok and choice.over_unknown
    assert keep_out_violated(choice.approach.pose, robot_rectangles(load_robot()), KEEP_OUT, 0.08)


def test_block_behind_the_sofa_by_the_wall_is_unreachable(planner):
    """The block in the 0.1 m gap between the sofa and the south wall: poses inside the unseen sofa pass the
    footprint check over unknown cells but have no docking plan; poses beyond the wall are outside the bounds."""
    grid, origin = rasterize(WORLD, RES, 0.2)
    mx, my = cell_centres(grid, origin)
    seen = grid.copy()
    seen[(mx > -1.65) & (mx < -0.95) & (my > -3.1) & (my < -0.85)] = -1   # the sofa's inside and the gap
    seen[mx > 0.0] = -1
    choice = choose_on_map(planner, burn_priors(seen, RES, origin, (0.0, 0.0, 0.0), WORLD), RES, origin,
                           (0.0, 0.0, 0.0), (-1.3, -2.96), 'pick', (-2.7, -2.0, 0.5), keep_out=KEEP_OUT,
                           dock_checks=4)
    assert not choice.approach.ok
    assert choice.approach.reason.startswith('unreachable: ')
    assert choice.dock_failures == 4


def footprint_gap(path, block_xy, block_size):
    """Smallest distance (m) from the block's circumscribed circle to the footprint driven along path (heading
    along each segment, sampled every ~2 cm); < 0: the base touches the block."""
    x0, y0, x1, y1 = load_robot().footprint
    pts = np.asarray(path, dtype=float)
    worst = math.inf
    for a, b in zip(pts[:-1], pts[1:]):
        yaw = math.atan2(b[1] - a[1], b[0] - a[0])
        c, s = math.cos(yaw), math.sin(yaw)
        for t in np.linspace(0.0, 1.0, max(2, int(math.dist(a, b) / 0.02) + 1)):
            x, y = a + t * (b - a)
            px = c * (block_xy[0] - x) + s * (block_xy[1] - y)
            py = -s * (block_xy[0] - x) + c * (block_xy[1] - y)
            worst = min(worst, math.hypot(max(x0 - px, 0.0, px - x1), max(y0 - py, 0.0, py - y1)))
    return worst - block_size / math.sqrt(2)


@pytest.mark.parametrize('block, robot', [((1.07, -0.41), (2.25, -0.64)), ((1.01, -0.19), (2.21, -0.11)),
                                          ((1.07, -0.13), (2.25, -0.35))])
def test_the_seen_block_as_an_obstacle_keeps_the_drive_to_its_approach_off_it(planner, block, robot):
    """The block lies below the lidar: given as an obstacle polygon (what task_node publishes on keep_out while it
    drives to the pick approach), the chosen pose has a docking plan on the planner's costmap with that keep-out,
    and the base passes the block with its footprint clearance. Without it, the first case's path runs over it."""
    grid, origin = rasterize(WORLD, RES, 0.2)
    grid = burn_priors(grid, RES, origin, (0.0, 0.0, 0.0), WORLD)
    size = WORLD.block.size
    h = size / 2
    square = [(block[0] - h, block[1] - h), (block[0] + h, block[1] - h), (block[0] + h, block[1] + h),
              (block[0] - h, block[1] + h)]
    gaps = []
    for obstacles in ([], [square]):
        choice = choose_on_map(planner, grid, RES, origin, (0.0, 0.0, 0.0), block, 'pick', robot + (0.0,),
                               keep_out=KEEP_OUT, keep_out_margin_m=0.12, obstacles=obstacles)
        assert choice.approach.ok, choice.approach.reason
        pose = choice.approach.pose
        costmap = Costmap(grid, RES, origin, CostmapParams(), obstacles)
        plan = plan_docking(costmap, robot, pose[:2], final_yaw=pose[2], robot=load_robot())
        gaps.append(footprint_gap(plan.path, block, size))
    assert gaps[1] >= 0.03
    if block == (1.07, -0.41):
        assert gaps[0] < 0.0
