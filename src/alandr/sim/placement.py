# SPDX-License-Identifier: BSD-3-Clause
"""Random placement of the robot and the block inside the world's regions, with clearance from every obstacle.

Rejection sampling: draw (x, y, yaw) uniformly from the region with the injected numpy Generator, accept when the
footprint (robot: its footprint rectangle from config/robot.yaml; block: its square) keeps at least ``margin`` from
every wall, obstacle and the table (and the block from the robot). Distances between convex polygons are 0 when they
overlap (separating-axis test), else the smallest vertex-to-edge distance; circles use centre-to-polygon distance
minus the radius.

Before the first draw, a region is checked on a raster of the free floor: the cells whose centres lie at least
``margin`` from every obstacle, eroded by the footprint (shrunk by the raster's and the yaw samples' step, so that
the check never refuses a region that has a free pose) at yaws sampled across the region's yaw range. When no cell in
the region survives for any yaw, the region is refused at once with the message the draws would give after
max_attempts (``<file>: robot_start: no robot pose with 0.05 m clearance ...``).

``robot_pose_problem`` says what is wrong with a given robot pose (outside the room, or which obstacle the footprint
overlaps or touches), for start poses and teleports.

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

import cv2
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
    """(centres (K, 2), bounding radii (K,), [(name, polygon or None, cylinder radius)]) of a world's static
    geometry (walls, obstacles, table), cached per world. Unnamed obstacles are named obstacles[i]."""
    cached = _SHAPES.get(id(world))
    if cached is None or cached[0] is not world:
        named = [(b.name, b) for b in world.wall_boxes()]
        named += [(o.name or f'obstacles[{i}]', o) for i, o in enumerate(world.obstacles)]
        named.append((world.table.name or 'table', world.table))
        shapes, centres, radii = [], [], []
        for name, o in named:
            centres.append((o.x, o.y))
            if hasattr(o, 'radius'):
                radii.append(o.radius)
                shapes.append((name, None, o.radius))
            else:
                radii.append(math.hypot(*o.size[:2]) / 2)
                shapes.append((name, np.array(o.corners()), 0.0))
        cached = _SHAPES[id(world)] = (world, (np.array(centres, float).reshape(-1, 2), np.array(radii), shapes))
    return cached[1]


def _distances(world, polygon, limit=None):
    """[(distance, name)] from a floor-plan polygon to the static shapes whose bounding circles come within
    ``limit`` of it (None: within the smallest distance found so far), nearest bounding circle first."""
    centres, radii, shapes = _static_shapes(world)
    centre = polygon.mean(axis=0)
    reach = float(np.max(np.linalg.norm(polygon - centre, axis=1)))
    bound = np.linalg.norm(centres - centre, axis=1) - radii - reach   # a lower bound of each distance
    found, best = [], math.inf if limit is None else limit
    for i in np.argsort(bound, kind='stable'):
        if bound[i] > best:
            break
        name, poly, cyl_radius = shapes[i]
        if poly is None:
            d = circle_polygon_distance(centres[i], cyl_radius, polygon)
        else:
            d = polygon_distance(polygon, poly)
        found.append((d, name))
        if limit is None:
            best = min(best, d)
    return found


def obstacle_distance(world, polygon):
    """Smallest distance from a floor-plan polygon to the walls, obstacles and table of a world."""
    return min((d for d, _ in _distances(world, polygon)), default=math.inf)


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


def _fmt(pose):
    return '(%.3f, %.3f, %.3f)' % tuple(pose)


def robot_pose_problem(world, pose, footprint):
    """None when the robot footprint at pose (x, y, yaw) lies in the room clear of every wall, obstacle and the
    table; else a message naming the pose and what is wrong (not finite, outside the room, or what it overlaps)."""
    if not all(math.isfinite(v) for v in pose):
        return f'pose ({pose[0]}, {pose[1]}, {pose[2]}) is not finite'
    x0, y0, x1, y1 = world.bounds
    if not (x0 < pose[0] < x1 and y0 < pose[1] < y1):
        return f'pose {_fmt(pose)} is outside the room (bounds [{x0}, {y0}, {x1}, {y1}])'
    hit = sorted(name for d, name in _distances(world, robot_polygon(pose, footprint), limit=0.0) if d <= 0.0)
    if hit:
        return f'pose {_fmt(pose)} puts the robot footprint into {" and ".join(hit)}'
    return None


def _occupied(world, xs, ys, margin):
    """uint8 raster (len(ys), len(xs)): 1 where the point (xs[j], ys[i]) is less than margin from a static shape."""
    out = np.zeros((len(ys), len(xs)), np.uint8)
    centres, radii, shapes = _static_shapes(world)
    for (cx, cy), radius, (_, poly, cyl_radius) in zip(centres, radii, shapes):
        j0, j1 = np.searchsorted(xs, [cx - radius - margin, cx + radius + margin], side='right')
        i0, i1 = np.searchsorted(ys, [cy - radius - margin, cy + radius + margin], side='right')
        if j0 == j1 or i0 == i1:
            continue
        dx, dy = np.meshgrid(xs[j0:j1] - cx, ys[i0:i1] - cy)
        if poly is None:
            d = np.hypot(dx, dy) - cyl_radius
        else:
            ex, ey = poly[1] - poly[0], poly[3] - poly[0]        # the box's x and y edges
            lx, ly = np.linalg.norm(ex), np.linalg.norm(ey)
            qx = np.abs((dx * ex[0] + dy * ex[1]) / lx) - lx / 2.0
            qy = np.abs((dx * ey[0] + dy * ey[1]) / ly) - ly / 2.0
            d = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0)) + np.minimum(np.maximum(qx, qy), 0.0)
        out[i0:i1, j0:j1] |= d < margin - 1e-9
    return out


_FREE = {}
MAX_RASTER_CELLS = 1500    # per side: the raster's step grows with regions wider than 15 m


def region_has_free_pose(world, region, rect, margin, resolution=0.01, yaw_step=0.1):
    """False only when no pose in region gives the rectangle rect (x0, y0, x1, y1 in the object's frame) margin m of
    clearance from the static geometry: see the module docstring. Cached per world, region, rect and margin."""
    key = (id(world), region, tuple(rect), margin, resolution, yaw_step)
    cached = _FREE.get(key)
    if cached is not None and cached[0] is world:
        return cached[1]
    rx0, ry0, rx1, ry1 = (float(v) for v in rect)
    reach = max(math.hypot(px, py) for px in (rx0, rx1) for py in (ry0, ry1))
    res = max(resolution, (max(region.x[1] - region.x[0], region.y[1] - region.y[0]) + 2 * reach) / MAX_RASTER_CELLS)
    lo, hi = region.yaw
    count = 1 if hi == lo else int(math.ceil(min(hi - lo, 2 * math.pi) / yaw_step))
    dyaw = min(hi - lo, 2 * math.pi) / count
    yaws = lo + (np.arange(count) + 0.5) * dyaw if hi > lo else np.array([lo])
    shrink = res / math.sqrt(2.0) + reach * dyaw / 2.0 + 1e-9   # a true pose is this close to a raster pose
    k = int(math.ceil(reach / res)) + 1
    xs = np.arange(math.floor((region.x[0] - reach) / res) - k, math.ceil((region.x[1] + reach) / res) + k + 1) * res
    ys = np.arange(math.floor((region.y[0] - reach) / res) - k, math.ceil((region.y[1] + reach) / res) + k + 1) * res
    occupied = _occupied(world, xs, ys, margin)
    candidates = (((ys >= region.y[0] - res / 2) & (ys <= region.y[1] + res / 2))[:, None]
                  & ((xs >= region.x[0] - res / 2) & (xs <= region.x[1] + res / 2))[None, :])
    offsets = np.arange(-k, k + 1) * res
    ox, oy = np.meshgrid(offsets, offsets)
    free = False
    for yaw in yaws:
        c, s = math.cos(yaw), math.sin(yaw)
        lx, ly = c * ox + s * oy, -s * ox + c * oy    # the offsets in the object's frame
        kernel = ((lx >= rx0 + shrink) & (lx <= rx1 - shrink) & (ly >= ry0 + shrink) & (ly <= ry1 - shrink))
        if not kernel.any():
            free = True   # the shrunk rectangle holds no cell: the raster cannot tell
            break
        hit = cv2.dilate(occupied, kernel.astype(np.uint8), borderType=cv2.BORDER_CONSTANT, borderValue=0)
        if np.any(candidates & (hit == 0)):
            free = True
            break
    _FREE[key] = (world, free)
    return free


def _no_pose(world, key, what, params, draws):
    tail = f'in {draws} draws' if draws else 'anywhere in the region (the free floor eroded by the footprint misses it)'
    return ValueError(f'{world.path}: {key}: no {what} pose with {params.margin} m clearance {tail}')


def draw_robot_pose(world, rng, footprint, params=None):
    """A robot pose (x, y, yaw) from world.robot_start with clearance; ValueError when none is found."""
    params = params or PlacementParams()
    if not region_has_free_pose(world, world.robot_start, footprint, params.margin):
        raise _no_pose(world, 'robot_start', 'robot', params, 0)
    for _ in range(params.max_attempts):
        pose = _draw(world.robot_start, rng)
        if robot_clearance(world, pose, footprint) >= params.margin:
            return pose
    raise _no_pose(world, 'robot_start', 'robot', params, params.max_attempts)


def draw_block_pose(world, rng, robot_pose=None, footprint=None, params=None):
    """A block pose (x, y, yaw) from world.block_region with clearance from obstacles and the robot."""
    params = params or PlacementParams()
    h = world.block.size / 2.0
    if not region_has_free_pose(world, world.block_region, (-h, -h, h, h), params.margin):
        raise _no_pose(world, 'block_region', 'block', params, 0)
    for _ in range(params.max_attempts):
        pose = _draw(world.block_region, rng)
        if block_clearance(world, pose, robot_pose, footprint) >= params.margin:
            return pose
    raise _no_pose(world, 'block_region', 'block', params, params.max_attempts)


def place(world, rng, footprint, params=None, robot_pose=None):
    """Draw the robot pose (unless given) then the block pose; returns ((x, y, yaw), (x, y, yaw))."""
    if robot_pose is None:
        robot_pose = draw_robot_pose(world, rng, footprint, params)
    return robot_pose, draw_block_pose(world, rng, robot_pose, footprint, params)


__all__ = ['PlacementParams', 'place', 'draw_robot_pose', 'draw_block_pose', 'robot_clearance',
           'block_clearance', 'polygon_distance', 'circle_polygon_distance', 'rectangle', 'robot_pose_problem',
           'region_has_free_pose']
