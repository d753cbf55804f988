# SPDX-License-Identifier: BSD-3-Clause
"""Random placement of the robot and the block inside the world's regions, with clearance from every obstacle.

Rejection sampling: draw (x, y, yaw) uniformly from the region with the injected numpy Generator, accept when the
footprint (robot: its footprint rectangle from config/robot.yaml; block: its square) keeps at least ``margin`` from
every wall, obstacle and the table (and the block from the robot). Distances between convex polygons are 0 when they
overlap (separating-axis test), else the smallest vertex-to-edge distance; circles use centre-to-polygon distance
minus the radius.

Example:
    >>> import numpy as np
    >>> from alandr.sim.world import load_world
    >>> from alandr.robot import load_robot
    >>> w = load_world('worlds/scene1.yaml')
    >>> robot, block = place(w, np.random.default_rng(1), load_robot().footprint)
    >>> robot_clearance(w, robot, load_robot().footprint) >= 0.05
    True
"""
import dataclasses
import math

import numpy as np


@dataclasses.dataclass
class PlacementParams:
    margin: float = 0.05         # m, minimum gap between a placed footprint and any obstacle
    max_attempts: int = 2000     # draws per object before giving up


def rectangle(x, y, yaw, x0, y0, x1, y1):
    """Corners (4, 2) of the rectangle [x0, x1] x [y0, y1] given in a frame at (x, y, yaw)."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], float)
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def _point_segment_distance(p, a, b):
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def _separated(P, Q):
    """Separating-axis test for two convex polygons (vertices in order)."""
    for poly in (P, Q):
        n = len(poly)
        for i in range(n):
            e = poly[(i + 1) % n] - poly[i]
            axis = np.array([-e[1], e[0]])
            a, b = P @ axis, Q @ axis
            if a.max() < b.min() or b.max() < a.min():
                return True
    return False


def _cross2(a, b):
    """The z component of the cross product of two 2-D vectors."""
    return a[0] * b[1] - a[1] * b[0]


def _inside_convex(p, poly):
    n = len(poly)
    signs = [_cross2(poly[(i + 1) % n] - poly[i], p - poly[i]) for i in range(n)]
    return all(s >= 0 for s in signs) or all(s <= 0 for s in signs)


def polygon_distance(P, Q):
    """Smallest distance between two convex polygons; 0 when they touch or overlap."""
    if not _separated(P, Q):
        return 0.0
    best = math.inf
    for A, B in ((P, Q), (Q, P)):
        n = len(B)
        for p in A:
            for i in range(n):
                best = min(best, _point_segment_distance(p, B[i], B[(i + 1) % n]))
    return best


def circle_polygon_distance(centre, radius, P):
    centre = np.asarray(centre, float)
    if _inside_convex(centre, P):
        return 0.0
    n = len(P)
    d = min(_point_segment_distance(centre, P[i], P[(i + 1) % n]) for i in range(n))
    return max(0.0, d - radius)


_SHAPES = {}


def _static_shapes(world):
    """[(centre (2,), bounding radius, polygon or None, cylinder radius)] of a world's static geometry, cached."""
    cached = _SHAPES.get(id(world))
    if cached is None or cached[0] is not world:
        shapes = []
        for box in world.static_boxes():
            shapes.append((np.array([box.x, box.y]), math.hypot(*box.size[:2]) / 2, np.array(box.corners()), 0.0))
        for cyl in world.static_cylinders():
            shapes.append((np.array([cyl.x, cyl.y]), cyl.radius, None, cyl.radius))
        cached = _SHAPES[id(world)] = (world, shapes)
    return cached[1]


def obstacle_distance(world, polygon):
    """Smallest distance from a floor-plan polygon to the walls, obstacles and table of a world."""
    centre = polygon.mean(axis=0)
    reach = float(np.max(np.linalg.norm(polygon - centre, axis=1)))
    best = math.inf
    for c, radius, poly, cyl_radius in _static_shapes(world):
        if float(np.linalg.norm(c - centre)) - radius - reach >= best:
            continue  # bounding circles already farther apart than the best distance so far
        if poly is None:
            best = min(best, circle_polygon_distance(c, cyl_radius, polygon))
        else:
            best = min(best, polygon_distance(polygon, poly))
    return best


def robot_polygon(pose, footprint):
    return rectangle(pose[0], pose[1], pose[2], *footprint)


def block_polygon(world, pose):
    h = world.block.size / 2.0
    return rectangle(pose[0], pose[1], pose[2], -h, -h, h, h)


def robot_clearance(world, pose, footprint):
    """Distance (m) from the robot footprint at pose (x, y, yaw) to the nearest static obstacle."""
    return obstacle_distance(world, robot_polygon(pose, footprint))


def block_clearance(world, pose, robot_pose=None, footprint=None):
    """Distance (m) from the block at pose (x, y, yaw) to the nearest obstacle (and the robot when given)."""
    poly = block_polygon(world, pose)
    d = obstacle_distance(world, poly)
    if robot_pose is not None:
        d = min(d, polygon_distance(poly, robot_polygon(robot_pose, footprint)))
    return d


def _draw(region, rng):
    return (float(rng.uniform(*region.x)), float(rng.uniform(*region.y)), float(rng.uniform(*region.yaw)))


def draw_robot_pose(world, rng, footprint, params=None):
    """A robot pose (x, y, yaw) from world.robot_start with clearance; ValueError when none is found."""
    params = params or PlacementParams()
    for _ in range(params.max_attempts):
        pose = _draw(world.robot_start, rng)
        if robot_clearance(world, pose, footprint) >= params.margin:
            return pose
    raise ValueError(f'{world.path}: robot_start: no robot pose with {params.margin} m clearance in '
                     f'{params.max_attempts} draws')


def draw_block_pose(world, rng, robot_pose=None, footprint=None, params=None):
    """A block pose (x, y, yaw) from world.block_region with clearance from obstacles and the robot."""
    params = params or PlacementParams()
    for _ in range(params.max_attempts):
        pose = _draw(world.block_region, rng)
        if block_clearance(world, pose, robot_pose, footprint) >= params.margin:
            return pose
    raise ValueError(f'{world.path}: block_region: no block pose with {params.margin} m clearance in '
                     f'{params.max_attempts} draws')


def place(world, rng, footprint, params=None, robot_pose=None):
    """Draw the robot pose (unless given) then the block pose; returns ((x, y, yaw), (x, y, yaw))."""
    if robot_pose is None:
        robot_pose = draw_robot_pose(world, rng, footprint, params)
    return robot_pose, draw_block_pose(world, rng, robot_pose, footprint, params)


__all__ = ['PlacementParams', 'place', 'draw_robot_pose', 'draw_block_pose', 'robot_clearance',
           'block_clearance', 'polygon_distance', 'circle_polygon_distance', 'rectangle']
