# SPDX-License-Identifier: BSD-3-Clause
"""map_from_world: rasterise a world file (worlds/*.yaml) into a map_server map (YAML + PGM), ROS-free.

    rosrun alandr map_from_world WORLD.yaml -f NAME [--resolution 0.05] [--height 0.19]

The map the lidar would see: a cell is occupied when its centre lies inside, or less than half a cell outside, the
floor plan of an obstacle, wall or table that crosses the scan plane (``--height``, default the laser's height from
config/robot.yaml), free when it lies inside the room's bounds, unknown elsewhere. The grid is aligned with the world
frame, so the map frame equals the world frame (origin = the grid's lower-left corner, yaw 0), with cell centres on
multiples of the resolution. Written as map_saver does: 0 occupied, 254 free, 205 unknown, with thresholds
0.65 / 0.196 and mode trinary. For tests and for localisation without a mapping run.

Example:
    >>> grid, origin = rasterize(load_world('worlds/scene1.yaml'), 0.05, 0.19)
    >>> grid.shape, origin
    ((133, 173), (-4.325, -3.325))
"""
import argparse
import math
import numpy as np

from alandr.mapping.map_files import OccupancyMap, save_map
from alandr.robot import load_robot
from alandr.sim.world import load_world

MARGIN = 0.2  # m of unknown border beyond the walls


def _box_distance(box, x, y):
    """Signed distance (m) of points to a box's floor plan: negative inside."""
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    dx, dy = x - box.x, y - box.y
    qx = np.abs(c * dx + s * dy) - box.size[0] / 2.0
    qy = np.abs(-s * dx + c * dy) - box.size[1] / 2.0
    return np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0)) + np.minimum(np.maximum(qx, qy), 0.0)


def rasterize(world, resolution, height):
    """Returns (grid, (origin_x, origin_y)): int8 cells, row 0 at the bottom (-1 unknown, 0 free, 100 occupied)."""
    if not resolution > 0.0:
        raise ValueError(f'resolution must be > 0, got {resolution}')
    x0, y0, x1, y1 = world.bounds
    t = world.wall.thickness
    # Cell centres on whole multiples of the resolution: surfaces on round coordinates (the walls on `bounds`) then
    # run through the centres of their cells, as in a map built from scans, instead of along cell borders, which
    # would bias a likelihood-field localiser by half a cell towards the walls it sees.
    ox = round((math.floor((x0 - t - MARGIN) / resolution + 1e-9) - 0.5) * resolution, 9)
    oy = round((math.floor((y0 - t - MARGIN) / resolution + 1e-9) - 0.5) * resolution, 9)
    width = int(math.ceil((x1 + t + MARGIN - ox) / resolution - 1e-9))
    rows = int(math.ceil((y1 + t + MARGIN - oy) / resolution - 1e-9))
    xs = ox + (np.arange(width) + 0.5) * resolution
    ys = oy + (np.arange(rows) + 0.5) * resolution
    x, y = np.meshgrid(xs, ys)
    grid = np.full((rows, width), -1, dtype=np.int8)
    grid[(x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)] = 0
    # A cell is occupied when its centre lies inside an obstacle or less than half a cell outside it: the outermost
    # occupied centres then lie within half a cell of the surface on either side, as the cells a scan's endpoints fall
    # in do (a likelihood field would otherwise see every obstacle shrunk by up to half a cell). The tolerance keeps
    # a face on a cell border on its obstacle's side.
    limit = resolution / 2.0 - 1e-3 * resolution
    distance = np.full(grid.shape, np.inf)
    for box in world.static_boxes():
        if box.z <= height <= box.top:
            distance = np.minimum(distance, _box_distance(box, x, y))
    for cyl in world.static_cylinders():
        if cyl.z <= height <= cyl.top:
            distance = np.minimum(distance, np.hypot(x - cyl.x, y - cyl.y) - cyl.radius)
    occupied = distance < limit
    grid[occupied] = 100
    return grid, (ox, oy)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('world', help='world file (worlds/*.yaml)')
    parser.add_argument('-f', dest='name', default='map', help='output base name (NAME.yaml, NAME.pgm)')
    parser.add_argument('--resolution', type=float, default=0.05, help='m per cell (default 0.05)')
    parser.add_argument('--height', type=float, default=None,
                        help='scan-plane height in m (default: the laser height from config/robot.yaml)')
    args = parser.parse_args(argv)
    height = args.height if args.height is not None else load_robot().laser_pose[2]
    world = load_world(args.world)
    grid, origin = rasterize(world, args.resolution, height)
    saved = save_map(OccupancyMap(grid, args.resolution, origin), args.name, creator='alandr map_from_world')
    print(f'map_from_world: {grid.shape[1]} x {grid.shape[0]} cells at {args.resolution} m -> {saved.yaml}')
    return 0
