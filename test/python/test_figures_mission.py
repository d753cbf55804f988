# SPDX-License-Identifier: BSD-3-Clause
"""alandr.figures.mission and draw: a synthetic delivery (map of scene1 from the world file, plans, tracks, block)
summarised and drawn into PNGs without a display; the drawn scan lies on the map's walls."""
import doctest
import math

import matplotlib.image as mpimg
import numpy as np
import pytest

from alandr.figures import draw, mission
from alandr.figures.geometry import compose, inverse, scan_points, transform_points, transform_track
from alandr.mapping.map_files import OccupancyMap, load_map
from alandr.figures.mission import MissionData, Scan, dropoff_in_map, render, summarize, world_outlines
from alandr.robot import load_robot
from alandr.sim.world import PACKAGE, load_world

WORLD = PACKAGE / 'worlds' / 'scene1.yaml'
MAP = PACKAGE / 'test' / 'data' / 'scene1_world_map.yaml'


def synthetic_run(T_world_map=(0.0, 0.0, 0.0)):
    """Drive from the start to the block and to the table on two straight plans; the estimate 1 cm off."""
    world = load_world(WORLD)
    legs = [((-2.7, -2.0), (-2.7, -0.3)), ((-2.7, -0.3), (0.4, -0.3))]
    rows, t = [], 0.0
    for (x0, y0), (x1, y1) in legs:
        n = 60
        yaw = math.atan2(y1 - y0, x1 - x0)
        for k in range(n + 1):
            rows.append((t, x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n, yaw))
            t += 0.2
    truth_world = np.array(rows)
    T_map_world = inverse(T_world_map)
    truth_map = transform_track(T_map_world, truth_world)
    estimate = truth_map + [0.0, 0.0, 0.01, 0.0]
    plans = [(0.0, [legs[0][0], legs[0][1]]), (12.2, [legs[1][0], legs[1][1]])]
    plans = [(ts, transform_points(T_map_world, p)) for ts, p in plans]
    block = np.array([[0.0, 0.6, -0.2, 0.3], [t, 2.85, -1.8, 0.0]])
    return world, MissionData(map=load_map(MAP), plans=plans, truth=truth_world, estimate=estimate,
                              estimate_source='SLAM', block=block, start_pose=(-2.7, -2.0, math.pi / 2),
                              T_world_map=T_world_map, task_states=[(0.0, 'Initialise'), (t, 'Done')],
                              collisions=0, start_time=0.0, end_time=t)


def test_doctests():
    assert doctest.testmod(mission).failed == 0


def test_summary_of_a_synthetic_run():
    world, data = synthetic_run()
    s = summarize(data, (world.dropoff.x, world.dropoff.y, world.dropoff.tolerance))
    assert s['path_length_m'] == pytest.approx(1.7 + 3.1, abs=1e-9)
    assert s['localisation']['max_position_m'] == pytest.approx(0.01, abs=1e-9)
    assert s['tracking']['max_cross_track_m'] == pytest.approx(0.0, abs=1e-9)
    assert s['tracking']['plans'] == 2
    assert s['block_error_m'] == pytest.approx(math.hypot(2.85 - 2.8, -1.8 + 1.85), abs=1e-9)
    assert s['within_tolerance'] is True
    assert s['final_state'] == 'Done' and s['collisions'] == 0


def test_world_frame_items_follow_a_rotated_map_frame():
    """With map rotated and shifted against world, the drop-off in map is T_map_world applied to the world point,
    and the ground truth in map lies on the plans (which are given in map) exactly."""
    T_world_map = (0.5, -0.3, 0.4)
    world, data = synthetic_run(T_world_map)
    d = dropoff_in_map(world, data.T_map_world)
    back = compose(T_world_map, (d[0], d[1], 0.0))
    assert back[:2] == pytest.approx((world.dropoff.x, world.dropoff.y), abs=1e-12)
    s = summarize(data, (world.dropoff.x, world.dropoff.y, world.dropoff.tolerance))
    assert s['tracking']['max_cross_track_m'] == pytest.approx(0.0, abs=1e-9)
    assert len(world_outlines(world)) == 1 + len(world.obstacles)


def test_render_writes_nonblank_pngs(tmp_path):
    world, data = synthetic_run()
    lp = load_robot().laser_pose
    data.laser_in_base = (lp[0], lp[1], lp[3])
    data.last_scan = Scan(data.end_time - 1.0, np.linspace(-1.0, 1.0, 50), np.full(50, 2.0), 0.05, 5.0)
    files, summary = render(data, tmp_path, world=world, footprint=load_robot().footprint)
    names = sorted(p.split('/')[-1] for p in files)
    assert names == ['localisation.png', 'map.png', 'mission.png', 'scan.png', 'tracking.png']
    for f in files:
        img = mpimg.imread(f)
        assert img.shape[0] > 300 and img.shape[1] > 300
        assert np.ptp(img[..., :3]) > 0.5, f'{f} is blank'
    assert summary['within_tolerance'] is True


def test_render_without_map_or_scan_draws_what_there_is(tmp_path):
    world, data = synthetic_run()
    data.map = None
    data.estimate = np.zeros((0, 4))
    files, _ = render(data, tmp_path, world=world, footprint=load_robot().footprint)
    assert sorted(p.split('/')[-1] for p in files) == ['mission.png', 'tracking.png']


def test_drawn_scan_of_the_world_map_lies_on_its_occupied_cells(tmp_path):
    """The report's Figure 15 without the offset: a scan ray-cast in the world map from the estimated pose, drawn
    at that pose, puts >= 95 % of its end points within one cell of an occupied cell of the map."""
    grid = load_map(MAP)
    occ = grid.trinary() == 100
    pose, laser = (-2.0, -0.5, 0.3), (0.2, 0.0, 0.0)
    lx, ly, lyaw = compose(pose, laser)
    angles = np.linspace(-1.39626336098, 1.39626336098, 683)
    ranges = []
    for a in angles:      # march along each ray in 1 cm steps until an occupied cell
        r = 0.05
        while r < 5.0:
            col = int((lx + r * math.cos(lyaw + a) - grid.origin[0]) / grid.resolution)
            row = int((ly + r * math.sin(lyaw + a) - grid.origin[1]) / grid.resolution)
            if 0 <= row < grid.height and 0 <= col < grid.width and occ[row, col]:
                break
            r += 0.01
        ranges.append(r if r < 5.0 else math.inf)
    pts = scan_points(pose, laser, angles, np.array(ranges), 0.05, 5.0)
    near = 0
    for x, y in pts:
        col = int((x - grid.origin[0]) / grid.resolution)
        row = int((y - grid.origin[1]) / grid.resolution)
        near += bool(occ[max(0, row - 1):row + 2, max(0, col - 1):col + 2].any())
    assert near >= 0.95 * len(pts)
    path = draw.draw_scan(tmp_path / 'scan.png', grid, pts, pose, load_robot().footprint)
    assert mpimg.imread(path).shape[0] > 300


def test_occupancy_map_from_message_layout():
    data = np.arange(6).reshape(2, 3)
    m = OccupancyMap(data, 0.05, (1.0, 2.0))
    assert m.extent() == pytest.approx((1.0, 1.15, 2.0, 2.1))
