# SPDX-License-Identifier: BSD-3-Clause
"""Costmap: inflation by the circumscribed radius, exponential decay, unknown space, coordinates, bad input."""
import math

import numpy as np
import pytest

from alandr.planning.costmap import Costmap, CostmapParams
from alandr.robot import load_robot


def one_obstacle(value=100):
    grid = np.zeros((41, 41), np.int8)
    grid[20, 20] = value
    return grid


def test_lethal_disc_is_the_circumscribed_radius_by_default():
    cm = Costmap(one_obstacle(), 0.05)
    radius = load_robot().circumscribed_radius
    assert cm.robot_radius == pytest.approx(radius)
    rows, cols = np.mgrid[0:41, 0:41]
    d = np.hypot(rows - 20, cols - 20) * 0.05
    assert np.array_equal(cm.lethal, d <= radius + 1e-9)


def test_cost_decays_exponentially_beyond_the_radius_and_vanishes_at_the_inflation_radius():
    p = CostmapParams(robot_radius_m=0.2, inflation_radius_m=0.6, cost_scaling_factor=5.0)
    cm = Costmap(one_obstacle(), 0.05, params=p)
    for cells in (5, 6, 8, 11):  # 0.25, 0.30, 0.40, 0.55 m from the obstacle along a row
        d = cells * 0.05
        assert cm.cost[20, 20 + cells] == pytest.approx(math.exp(-5.0 * (d - 0.2)), rel=1e-6)
    assert cm.cost[20, 20 + 13] == 0.0 and cm.cost[20, 20 + 4] == 1.0
    assert np.all(np.diff(cm.cost[20, 24:34]) <= 0)


def test_occupied_threshold_and_unknown_space():
    grid = np.zeros((10, 10), np.int8)
    grid[2, 2], grid[2, 7], grid[7, 7] = 64, 65, -1
    p = CostmapParams(robot_radius_m=0.0, inflation_radius_m=0.0)
    cm = Costmap(grid, 0.1, params=p)
    assert not cm.occupied[2, 2] and cm.occupied[2, 7]
    assert cm.lethal[7, 7], 'unknown is lethal by default'
    assert not cm.lethal[6, 7], 'unknown space is not inflated'
    cm2 = Costmap(grid, 0.1, params=CostmapParams(robot_radius_m=0.0, inflation_radius_m=0.0, allow_unknown=True))
    assert not cm2.lethal[7, 7]
    assert cm2.to_occupancy_values()[7, 7] == -1 and cm2.to_occupancy_values()[2, 7] == 100


def test_world_cell_conversions_at_centres_and_borders():
    cm = Costmap(np.zeros((10, 20), np.int8), 0.5, origin=(-2.0, 1.0), params=CostmapParams(robot_radius_m=0.1))
    assert cm.world_to_cell(-2.0, 1.0) == (0, 0)
    assert cm.world_to_cell(-2.0 + 0.49999, 1.0 + 0.49999) == (0, 0)
    assert cm.world_to_cell(-1.5, 1.5) == (1, 1)
    assert cm.world_to_cell(-2.0001, 1.0) == (-1, 0) and not cm.in_bounds(-1, 0)
    assert cm.world_to_cell(8.0, 6.0) == (20, 10) and not cm.in_bounds(20, 10)
    assert cm.in_bounds(19, 9)
    assert cm.cell_to_world(0, 0) == (-1.75, 1.25)
    assert cm.is_lethal_world(-3.0, 2.0), 'outside the map counts as lethal'


@pytest.mark.parametrize('grid, res, message', [
    (np.zeros((0, 5)), 0.05, 'non-empty'),
    (np.zeros(5), 0.05, '2-D'),
    (np.zeros((4, 4)), 0.0, 'resolution'),
    (np.full((4, 4), 101), 0.05, '101'),
])
def test_bad_input_is_refused_with_a_message(grid, res, message):
    with pytest.raises(ValueError, match=message):
        Costmap(grid, res, params=CostmapParams(robot_radius_m=0.1))


def test_bad_params_are_refused():
    with pytest.raises(ValueError, match='cost_scaling_factor'):
        Costmap(np.zeros((4, 4)), 0.05, params=CostmapParams(cost_scaling_factor=-1.0))


def test_components_split_by_a_wall():
    grid = np.zeros((20, 20), np.int8)
    grid[:, 10] = 100
    cm = Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.1))
    labels = cm.components()
    assert labels[5, 2] > 0 and labels[5, 17] > 0 and labels[5, 2] != labels[5, 17]
    assert labels[5, 10] == 0


def test_keep_out_polygon_cells_are_occupied_and_inflated():
    grid = np.zeros((40, 40), np.int8)  # 2 m x 2 m, free
    square = [(0.79, 0.79), (1.21, 0.79), (1.21, 1.21), (0.79, 1.21)]
    cm = Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.2), keep_out=[square])
    assert cm.occupied[20, 20] and cm.keep_out[16, 16] and cm.keep_out[23, 23]   # centres 0.825 .. 1.175 m inside
    assert cm.keep_out[15, 20] and cm.keep_out[24, 24] and not cm.keep_out[14, 20] and not cm.keep_out[20, 25]
    assert cm.keep_out.sum() == 100, 'the 8 x 8 cells inside and the ring of cells its outline crosses'
    assert cm.lethal[20, 28] and not cm.lethal[20, 29], 'inflated by the radius beyond the outline cells'
    assert not cm.without_keep_out().occupied.any()
    assert Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.2)).without_keep_out().keep_out_polygons == []


def test_thin_or_outside_keep_out_polygons():
    grid = np.zeros((20, 20), np.int8)
    sliver = [(0.31, 0.52), (0.69, 0.52), (0.69, 0.53)]  # thinner than a cell: its outline still marks the cells
    cm = Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.0), keep_out=[sliver])
    assert cm.keep_out[10, 6:14].all() and cm.keep_out.sum() == 8
    far = [(5.0, 5.0), (6.0, 5.0), (6.0, 6.0)]
    assert not Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.0), keep_out=[far]).keep_out.any()
    with pytest.raises(ValueError, match='>= 3 finite vertices'):
        Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.0), keep_out=[[(0.0, 0.0), (1.0, 1.0)]])


@pytest.mark.parametrize('allow_unknown', [False, True])
def test_a_room_in_a_mostly_unknown_map_inflates_as_the_whole_grid(allow_unknown):
    """Only the box of the known and keep-out cells grown by the inflation reach is inflated. A room in a large
    unknown map (as slam_node's), with a keep-out square in the unknown next to it, has the distances (up to the
    inflation radius), lethal cells and costs of the same map inflated whole, which two known corner cells force."""
    rng = np.random.default_rng(4)
    grid = np.full((250, 260), -1, np.int8)
    room = grid[100:150, 100:160]                  # x 5 .. 8 m, y 5 .. 7.5 m
    room[:] = 0
    room[rng.random(room.shape) < 0.03] = 100
    room[rng.random(room.shape) < 0.05] = -1
    room[:, :8] = 0                                # a free strip along the side that faces the keep-out square
    keep_out = [[(4.37, 6.02), (4.63, 6.02), (4.63, 6.28), (4.37, 6.28)]]   # 0.37 m left of the room
    p = CostmapParams(robot_radius_m=0.2, inflation_radius_m=0.6, allow_unknown=allow_unknown)
    cm = Costmap(grid, 0.05, params=p, keep_out=keep_out)
    whole = grid.copy()
    whole[0, 0] = whole[-1, -1] = 0
    ref = Costmap(whole, 0.05, params=p, keep_out=keep_out)
    assert (ref.cost != Costmap(whole, 0.05, params=p).cost)[100:150, 100:160].any(), \
        'the keep-out square raises costs in the room'
    same = np.ones(grid.shape, bool)
    same[0, 0] = same[-1, -1] = False
    for name in ('occupied', 'lethal', 'cost'):
        assert np.array_equal(getattr(cm, name)[same], getattr(ref, name)[same]), name
    near = ref.distance <= 0.6
    assert np.array_equal(cm.distance[near], ref.distance[near]) and (cm.distance[~near] > 0.6).all()


def test_search_cache_is_only_seen_whole_by_concurrent_searches():
    # planner_node plans (execute) and checks replans (the map callback) on one costmap at once; a cache published
    # before its last entry made the second search fail with KeyError: 'half_diagonal_out' (issue 14).
    import threading

    from alandr.planning.astar import astar_cells
    grid = np.zeros((300, 300), np.int8)
    grid[0:250, 150] = 100
    params = CostmapParams(robot_radius_m=0.0, inflation_radius_m=0.0)
    for _ in range(10):
        cm = Costmap(grid, 0.05, params=params)
        barrier = threading.Barrier(4)
        errors, costs = [], []

        def search():
            barrier.wait()
            try:
                costs.append(astar_cells(cm, (10, 10), (290, 10), cost_weight=1.0)[1])
            except Exception as err:  # noqa: B902 - any exception is the failure under test
                errors.append(repr(err))

        threads = [threading.Thread(target=search) for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert errors == []
        assert len(costs) == 4 and len(set(costs)) == 1
