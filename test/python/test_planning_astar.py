# SPDX-License-Identifier: BSD-3-Clause
"""A* planner on hand-made grids: optimality against a reference Dijkstra, clearance, spacing, errors."""
import heapq
import math

import numpy as np
import pytest

from alandr.planning import astar, polyline
from alandr.planning.astar import PlannerParams, PlanningError
from alandr.planning.costmap import Costmap, CostmapParams

RES = 0.05
RADIUS = 0.2
PARAMS = CostmapParams(robot_radius_m=RADIUS, inflation_radius_m=0.6, cost_scaling_factor=5.0)


def reference_dijkstra(costmap, start, goal, cost_weight):
    """Plain Dijkstra over 8-connected non-lethal cells (diagonals need both side cells free) with the planner's
    edge cost; returns (cost, length in cells)."""
    h, w = costmap.lethal.shape
    dist = {start: 0.0}
    length = {start: 0.0}
    heap = [(0.0, start)]
    done = set()
    while heap:
        d, (c, r) = heapq.heappop(heap)
        if (c, r) in done:
            continue
        done.add((c, r))
        if (c, r) == goal:
            return d, length[goal]
        for dc in (-1, 0, 1):
            for dr in (-1, 0, 1):
                if dc == dr == 0:
                    continue
                nc, nr = c + dc, r + dr
                if not (0 <= nc < w and 0 <= nr < h) or costmap.lethal[nr, nc]:
                    continue
                if dc and dr and (costmap.lethal[r, nc] or costmap.lethal[nr, c]):
                    continue  # no corner cutting
                step = math.hypot(dc, dr)
                nd = d + step * (1.0 + cost_weight * 0.5 * (costmap.cost[r, c] + costmap.cost[nr, nc]))
                if nd < dist.get((nc, nr), math.inf):
                    dist[(nc, nr)] = nd
                    length[(nc, nr)] = length[(c, r)] + step
                    heapq.heappush(heap, (nd, (nc, nr)))
    return math.inf, math.inf


def walled(h, w):
    grid = np.zeros((h, w), np.int8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 100
    return grid


def grid_wall_with_gap():
    grid = walled(60, 80)
    grid[:, 40] = 100
    grid[42:54, 40] = 0  # a 0.6 m gap near the top
    return grid, (0.5, 0.5), (3.5, 0.5)


def grid_u_trap():
    grid = walled(80, 80)
    grid[20:60, 25] = 100
    grid[20, 25:55] = 100
    grid[60, 25:55] = 100  # a U open to the right; the start sits inside it
    return grid, (1.8, 2.0), (0.5, 2.0)


def grid_random(seed):
    rng = np.random.default_rng(seed)
    grid = walled(70, 70)
    for _ in range(14):
        x, y = rng.integers(3, 60, 2)
        grid[y:y + rng.integers(2, 12), x:x + rng.integers(2, 12)] = 100
    cm = Costmap(grid, RES, params=PARAMS)
    free = np.argwhere(~cm.lethal & (cm.components() == np.bincount(cm.components()[~cm.lethal]).argmax()))
    a, b = free[rng.choice(len(free), 2, replace=False)]
    return grid, cm.cell_to_world(a[1], a[0]), cm.cell_to_world(b[1], b[0])


GRIDS = [grid_wall_with_gap, grid_u_trap] + [lambda s=s: grid_random(s) for s in range(6)]


def dense_samples(path, step=0.01):
    return polyline.resample(path, step)


@pytest.mark.parametrize('make', GRIDS)
@pytest.mark.parametrize('cost_weight', [0.0, 3.0])
def test_astar_cost_matches_reference_dijkstra(make, cost_weight):
    grid, start, goal = make()
    cm = Costmap(grid, RES, params=PARAMS)
    s, g = cm.world_to_cell(*start), cm.world_to_cell(*goal)
    ref_cost, ref_length = reference_dijkstra(cm, s, g, cost_weight)
    assert math.isfinite(ref_cost)
    cells, cost, _ = astar.astar_cells(cm, s, g, cost_weight)
    assert cost == pytest.approx(ref_cost, rel=1e-9), 'A* must be optimal (admissible, consistent heuristic)'
    steps = np.hypot(*np.diff(cells, axis=0).T)
    assert np.all(np.isclose(steps, 1.0) | np.isclose(steps, math.sqrt(2))), 'cells must be 8-connected'
    if cost_weight == 0.0:
        assert steps.sum() <= 1.02 * ref_length, f'length {steps.sum():.2f} vs optimum {ref_length:.2f} cells'


@pytest.mark.parametrize('make', GRIDS)
def test_final_path_length_within_two_percent_of_optimum(make):
    grid, start, goal = make()
    cm = Costmap(grid, RES, params=PARAMS)
    _, ref_cells = reference_dijkstra(cm, cm.world_to_cell(*start), cm.world_to_cell(*goal), 0.0)
    # The optimum between the cell centres, plus the offsets of the exact start and goal from them.
    slack = math.hypot(*(np.array(start) - cm.cell_to_world(*cm.world_to_cell(*start)))) + math.hypot(
        *(np.array(goal) - cm.cell_to_world(*cm.world_to_cell(*goal))))
    optimum = ref_cells * RES
    result = astar.plan(cm, start, goal, PlannerParams(cost_weight=0.0))
    euclid = math.hypot(goal[0] - start[0], goal[1] - start[1])
    assert result.length <= 1.02 * optimum + slack, f'{result.length:.3f} m vs Dijkstra optimum {optimum:.3f} m'
    assert result.length >= euclid - 1e-9


@pytest.mark.parametrize('make', GRIDS)
@pytest.mark.parametrize('cost_weight', [0.0, 3.0])
def test_path_never_enters_lethal_cells_and_keeps_spacing(make, cost_weight):
    grid, start, goal = make()
    cm = Costmap(grid, RES, params=PARAMS)
    result = astar.plan(cm, start, goal, PlannerParams(cost_weight=cost_weight))
    assert not cm.lethal[tuple(result.cells[:, ::-1].T)].any()
    for x, y in dense_samples(result.path):
        assert not cm.is_lethal_world(x, y), f'({x:.3f}, {y:.3f}) is lethal'
        assert cm.clearance_world(x, y) > RADIUS
    gaps = np.hypot(*np.diff(result.path, axis=0).T)
    assert gaps.max() <= 0.25 + 1e-9
    assert np.allclose(result.path[0], start) and np.allclose(result.path[-1], goal)


@pytest.mark.parametrize('make', GRIDS)
def test_simplification_keeps_the_clearance_of_the_astar_path(make):
    grid, start, goal = make()
    cm = Costmap(grid, RES, params=PARAMS)
    raw = astar.plan(cm, start, goal, PlannerParams(simplify=False))
    simple = astar.plan(cm, start, goal, PlannerParams(simplify=True))
    raw_clear = min(cm.clearance_world(x, y) for x, y in dense_samples(raw.path))
    simple_clear = min(cm.clearance_world(x, y) for x, y in dense_samples(simple.path))
    assert simple_clear >= raw_clear - 1e-9, f'shortcut got closer: {simple_clear:.3f} < {raw_clear:.3f} m'
    assert simple.length <= raw.length + 1e-9
    # and the cost term is respected: no point of the simplified path is costlier than the costliest raw point
    assert max(cm.cost[cm.world_to_cell(x, y)[::-1]] for x, y in dense_samples(simple.path)) <= max(
        cm.cost[cm.world_to_cell(x, y)[::-1]] for x, y in dense_samples(raw.path)) + 1e-9


def test_cost_term_keeps_the_path_away_from_walls():
    grid = walled(60, 100)
    grid[20:40, 30:70] = 100  # a block in the middle; going round it above or below
    cm = Costmap(grid, RES, params=PARAMS)
    near = astar.plan(cm, (0.5, 1.5), (4.5, 1.5), PlannerParams(cost_weight=0.0))
    far = astar.plan(cm, (0.5, 1.5), (4.5, 1.5), PlannerParams(cost_weight=5.0))
    mean_clear = [np.mean([cm.clearance_world(x, y) for x, y in dense_samples(r.path)]) for r in (near, far)]
    assert mean_clear[1] > mean_clear[0] + 0.03


def test_goal_in_wall_is_refused_with_the_reason():
    grid, start, _ = grid_wall_with_gap()
    cm = Costmap(grid, RES, params=PARAMS)
    with pytest.raises(PlanningError) as err:
        astar.plan(cm, start, (2.02, 1.0))
    assert err.value.reason == 'goal_in_obstacle' and 'occupied' in str(err.value)
    with pytest.raises(PlanningError) as err:  # free cell, but within the robot radius of the wall
        astar.plan(cm, start, (1.90, 1.0))
    assert err.value.reason == 'goal_in_obstacle' and 'robot radius' in str(err.value)


def test_unreachable_goal_is_refused_with_the_reason():
    grid = walled(60, 80)
    grid[:, 40] = 100  # no gap
    cm = Costmap(grid, RES, params=PARAMS)
    with pytest.raises(PlanningError) as err:
        astar.plan(cm, (0.5, 0.5), (3.5, 0.5))
    assert err.value.reason == 'unreachable' and 'not connected' in str(err.value)


def test_other_failures_name_their_reason():
    grid, start, goal = grid_wall_with_gap()
    grid = grid.copy()
    grid[5:15, 60:70] = -1
    cm = Costmap(grid, RES, params=PARAMS)
    cases = [((start, (3.25, 0.5)), 'goal_in_unknown'), ((start, (9.0, 0.5)), 'goal_outside_map'),
             ((start, (-1.0, 0.5)), 'goal_outside_map'), (((-1.0, 0.5), goal), 'start_outside_map'),
             (((0.02, 0.5), goal), 'start_in_obstacle'), (((math.nan, 0.5), goal), 'invalid_request')]
    for (s, g), reason in cases:
        with pytest.raises(PlanningError) as err:
            astar.plan(cm, s, g)
        assert err.value.reason == reason, (s, g, str(err.value))


def test_allow_unknown_plans_through_unknown_space():
    grid = walled(40, 80)
    grid[1:-1, 38:42] = -1  # an unknown band across the room
    for allow, ok in ((False, False), (True, True)):
        cm = Costmap(grid, RES, params=CostmapParams(robot_radius_m=RADIUS, allow_unknown=allow))
        if ok:
            assert astar.plan(cm, (0.5, 1.0), (3.5, 1.0)).length > 2.9
        else:
            with pytest.raises(PlanningError) as err:
                astar.plan(cm, (0.5, 1.0), (3.5, 1.0))
            assert err.value.reason == 'unreachable'


def test_goal_tolerance_uses_the_nearest_reachable_free_cell():
    grid, start, _ = grid_wall_with_gap()
    cm = Costmap(grid, RES, params=PARAMS)
    goal = (1.95, 1.0)  # inflated zone on the start's side of the wall
    result = astar.plan(cm, start, goal, PlannerParams(goal_tolerance_m=0.3))
    assert result.goal_adjusted
    gx, gy = result.goal
    assert math.hypot(gx - goal[0], gy - goal[1]) <= 0.3 + 1e-9
    assert gx < 2.0, 'the adjusted goal must be on the reachable side'
    assert not cm.is_lethal_world(gx, gy)
    assert math.hypot(gx - goal[0], gy - goal[1]) <= 0.05 + (1.95 - (2.0 - RADIUS - RES))  # nearest free cell
    with pytest.raises(PlanningError) as err:
        astar.plan(cm, start, (2.02, 1.0), PlannerParams(goal_tolerance_m=0.05))
    assert err.value.reason == 'goal_in_obstacle' and 'tolerance' in str(err.value)
    grid2 = walled(60, 80)
    grid2[:, 40] = 100
    cm2 = Costmap(grid2, RES, params=PARAMS)
    result = astar.plan(cm2, (0.5, 0.5), (2.3, 0.5), PlannerParams(goal_tolerance_m=0.6))  # other side: unreachable
    assert result.goal[0] < 2.0 and result.goal_adjusted


def test_start_inside_the_inflated_zone_escapes_without_getting_closer():
    grid = walled(60, 80)
    grid[:, 40] = 100
    cm = Costmap(grid, RES, params=PARAMS)
    start = (1.88, 1.5)  # 0.125 m from the wall face: inside the 0.2 m radius
    assert cm.is_lethal_world(*start)
    result = astar.plan(cm, start, (0.5, 0.5))
    assert result.start_escape
    clear = [cm.clearance_world(x, y) for x, y in dense_samples(result.path)]
    start_clear = cm.clearance_world(*start)
    assert min(clear) >= start_clear - RES / 2 - 1e-9
    k = next(i for i, c in enumerate(clear) if c > RADIUS)
    assert all(c > RADIUS for c in clear[k:]), 'once out of the inflated zone the path stays out'


def test_path_blocked_detects_newly_occupied_cells():
    grid = walled(40, 80)
    cm = Costmap(grid, RES, params=PARAMS)
    result = astar.plan(cm, (0.5, 1.0), (3.5, 1.0))
    assert astar.path_blocked(cm, result.path) is None
    grid2 = grid.copy()
    grid2[15:25, 40] = 100  # a new obstacle on the path at x = 2.0
    cm2 = Costmap(grid2, RES, params=PARAMS)
    i = astar.path_blocked(cm2, result.path, old_costmap=cm)
    assert i is not None and result.path[i][0] < 2.0 <= result.path[i + 1][0] + RADIUS + RES
    assert astar.path_blocked(cm2, result.path, first_index=len(result.path) - 2, old_costmap=cm) is None
    # cells lethal on the old map already (an escape or docking stretch) do not count
    start = (0.2, 1.0)
    assert cm.is_lethal_world(*start)
    assert astar.path_blocked(cm, np.array([start, (0.5, 1.0)]), old_costmap=cm) is None
    assert astar.path_blocked(cm, np.array([start, (0.5, 1.0)])) == 0


@pytest.mark.parametrize('allow_unknown', [False, True])
def test_a_slam_sized_map_is_searched_around_its_known_cells_with_the_same_result(allow_unknown):
    """A room inside a map mostly unknown around it (hector's 512 x 512 grid): A* searches the known cells grown by
    search_margin_m, and finds the same cells at the same cost as over the whole map."""
    rng = np.random.default_rng(3)
    room, _, _ = grid_random(3)
    grid = np.pad(room, 150, constant_values=-1)
    params = CostmapParams(robot_radius_m=RADIUS, inflation_radius_m=0.6, cost_scaling_factor=5.0,
                           allow_unknown=allow_unknown)
    cm = Costmap(grid, RES, (-7.5, -7.5), params)
    free = np.argwhere(~cm.lethal[150:-150, 150:-150]) + 150
    planned = 0
    for _ in range(12):
        (ra, ca), (rb, cb) = free[rng.choice(len(free), 2, replace=False)]
        start, goal = cm.cell_to_world(ca, ra), cm.cell_to_world(cb, rb)
        try:
            whole = astar.plan(cm, start, goal, PlannerParams(search_margin_m=-1.0))
        except PlanningError as err:
            with pytest.raises(PlanningError, match=err.reason):
                astar.plan(cm, start, goal)
            continue
        windowed = astar.plan(cm, start, goal)
        assert windowed.cost == pytest.approx(whole.cost, rel=1e-9)
        assert np.array_equal(windowed.cells, whole.cells)
        # the shortcuts sample the segments on the view's cell borders, whose origin differs in the last bits
        assert polyline.path_length(windowed.path) == pytest.approx(polyline.path_length(whole.path), rel=1e-6)
        assert not cm.lethal[tuple(windowed.cells[:, ::-1].T)].any()
        planned += 1
    assert planned >= 8
    view = cm.search_window([start, goal], 1.0)
    assert view.width < cm.width / 2 and cm.search_window([start, goal], 1.0) is view, 'one view per window'


def test_a_path_that_leaves_the_search_window_is_found_on_the_whole_map():
    """The only way round the wall passes farther from the known cells than the margin: the window has no path,
    the whole map has."""
    known = walled(40, 60)
    known[0, :] = known[-1, :] = 0           # open ends: beyond them the map is unknown
    known[:, 30] = 100                       # a wall across the whole known part
    grid = np.pad(known, 30, constant_values=-1)
    cm = Costmap(grid, RES, params=CostmapParams(robot_radius_m=RADIUS, inflation_radius_m=0.6,
                                                 cost_scaling_factor=5.0, allow_unknown=True))
    start, goal = (1.5 + 0.75, 1.5 + 1.0), (1.5 + 2.25, 1.5 + 1.0)
    with pytest.raises(PlanningError, match='unreachable'):
        astar.plan(cm.search_window([start, goal], 0.1), start, goal)
    result = astar.plan(cm, start, goal, PlannerParams(search_margin_m=0.1))
    assert result.path[:, 1].max() > 1.5 + 2.0 + RADIUS or result.path[:, 1].min() < 1.5 - RADIUS
