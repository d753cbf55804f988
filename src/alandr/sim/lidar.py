# SPDX-License-Identifier: BSD-3-Clause
"""A 2-D lidar (Hokuyo URG-04LX as V-REP models it): vectorised ray casting in the horizontal scan plane.

Every piece of geometry whose vertical extent crosses the scan plane height is cut by that plane: boxes (walls,
obstacles, the table, the block) become four segments, cylinders become circles. The static cut is computed once
per (world, height); only the block is cut again per scan. A beam's range is the smallest positive ray parameter s
over all segments (solve o + s d = p + t e with 0 <= t <= 1, 2-D cross products) and circles (the smaller root of
|o + s d - c|^2 = r^2). Beam i points at angle_min + i * angle_increment in the laser frame (the report's numbers,
683 beams: the last beam is at 1.39354 rad, a hair short of angle_max, as in V-REP).

Broad phase: the static segments and circles are binned once in a uniform grid (``UniformGrid``, 1 m cells) by
their bounding boxes; a scan tests only those in the cells that meet the square of side 2 (range_max + 0.01 m) about
the laser. Anything outside that square lies more than range_max from the laser and could only have given +inf, so
the ranges are those of testing every segment and circle, to the bit: a scan's cost grows with the geometry within
range, not with the size of the world. A world with at most BROAD_PHASE_MIN static segments and circles (scene1:
43), or no wider and no deeper than that square, skips the broad phase, which would cost more than it saves there.

Range values follow REP-117: +inf = no return within range_max, -inf = a return closer than range_min.
The robot itself is never in the geometry, so it never shadows its own lidar.

Example (a 1 m x 1 m box whose near face is 2 m ahead of the laser):
    >>> from alandr.sim.world import Box
    >>> caster = RayCaster([Box(2.5, 0.0, 0.0, (1.0, 1.0, 1.0))], [], scan_height=0.19)
    >>> r = caster.cast(0.0, 0.0, 0.0)
    >>> float(r[341])  # beam 341 points at angle_min + 341 * increment = -0.00137 rad
    2.0000018...
"""
import dataclasses

import numpy as np


@dataclasses.dataclass
class LidarParams:
    """The scan geometry (DESIGN.md) and the simulated noise; the defaults are the one source of these numbers."""
    angle_min: float = -1.39626336098       # rad
    angle_max: float = 1.39626336098        # rad
    angle_increment: float = 0.00409061554819  # rad
    num_ranges: int = 683
    range_min: float = 0.05                 # m
    range_max: float = 5.0                  # m
    noise_std: float = 0.01                 # m, Gaussian range noise (0 = exact)
    rate_hz: float = 10.0                   # scans per sim second

    def angles(self):
        """Beam angles (rad) in the laser frame."""
        return self.angle_min + np.arange(self.num_ranges) * self.angle_increment


def box_segments(boxes):
    """Floor-plan edges of boxes as (start points (M, 2), edge vectors (M, 2))."""
    starts, edges = [], []
    for box in boxes:
        corners = box.corners()
        for i in range(4):
            a, b = corners[i], corners[(i + 1) % 4]
            starts.append(a)
            edges.append((b[0] - a[0], b[1] - a[1]))
    return np.array(starts, float).reshape(-1, 2), np.array(edges, float).reshape(-1, 2)


def crosses(bottom, top, height):
    """True when the vertical extent [bottom, top] contains the plane z = height."""
    return bottom <= height <= top


class UniformGrid:
    """Axis-aligned boxes (items 0..M-1, corners lo (M, 2), hi (M, 2)) binned in square cells of ``cell`` m.

    query() returns the sorted indices, without repeats, of the items whose box meets a cell that meets the query
    rectangle: every item whose box meets the rectangle, and some near it. Cost: the cells and items it returns.
    """

    def __init__(self, lo, hi, cell):
        lo, hi = np.asarray(lo, float).reshape(-1, 2), np.asarray(hi, float).reshape(-1, 2)
        self.cell = float(cell)
        self.origin = lo.min(axis=0) if len(lo) else np.zeros(2)
        i0 = np.floor((lo - self.origin) / self.cell).astype(int)
        i1 = np.floor((hi - self.origin) / self.cell).astype(int)
        self.nx, self.ny = (i1.max(axis=0) + 1) if len(lo) else (0, 0)
        cells = [(np.arange(a[1], b[1] + 1)[:, None] * self.nx + np.arange(a[0], b[0] + 1)).ravel()
                 for a, b in zip(i0, i1)]
        items = np.repeat(np.arange(len(lo)), [len(c) for c in cells])
        cells = np.concatenate(cells) if cells else np.zeros(0, int)
        order = np.argsort(cells, kind='stable')
        self._items = items[order]
        self._offsets = np.searchsorted(cells[order], np.arange(self.nx * self.ny + 1))

    def query(self, x0, y0, x1, y1):
        """Indices (sorted, unique) of the items binned in the cells that meet [x0, x1] x [y0, y1]."""
        ix0, iy0 = np.maximum(np.floor((np.array([x0, y0]) - self.origin) / self.cell).astype(int), 0)
        ix1, iy1 = np.minimum(np.floor((np.array([x1, y1]) - self.origin) / self.cell).astype(int),
                              (self.nx - 1, self.ny - 1))
        if ix0 > ix1 or iy0 > iy1:
            return np.zeros(0, int)
        rows = np.arange(iy0, iy1 + 1) * self.nx
        found = [self._items[a:b] for a, b in zip(self._offsets[rows + ix0], self._offsets[rows + ix1 + 1])]
        return np.unique(np.concatenate(found))


def cast_rays(origin, directions, starts, edges, centres, radii):
    """Distance along each unit direction from origin to the first segment or circle hit (inf when none).

    origin (2,), directions (N, 2), starts/edges (M, 2), centres (K, 2), radii (K,). Returns (N,) float.
    """
    n = directions.shape[0]
    best = np.full(n, np.inf)
    dx, dy = directions[:, 0:1], directions[:, 1:2]
    with np.errstate(divide='ignore', invalid='ignore'):
        if starts.shape[0]:
            wx, wy = starts[:, 0] - origin[0], starts[:, 1] - origin[1]
            ex, ey = edges[:, 0], edges[:, 1]
            denom = dx * ey - dy * ex                        # cross(d, e), (N, M)
            s = (wx * ey - wy * ex) / denom                  # cross(w, e) / cross(d, e)
            t = (wx * dy - wy * dx) / denom                  # cross(w, d) / cross(d, e)
            s[~((s > 0.0) & (t >= 0.0) & (t <= 1.0))] = np.inf
            best = np.minimum(best, s.min(axis=1))
        if centres.shape[0]:
            ox, oy = origin[0] - centres[:, 0], origin[1] - centres[:, 1]
            b = dx * ox + dy * oy                            # d . (o - c), (N, K)
            c = ox * ox + oy * oy - radii * radii            # |o - c|^2 - r^2, (K,)
            disc = b * b - c
            root = np.sqrt(np.maximum(disc, 0.0))
            near, far = -b - root, -b + root
            s = np.where(near > 0.0, near, far)              # the far root only when the origin is inside
            hit = (disc >= 0.0) & (s > 0.0)
            best = np.minimum(best, np.where(hit, s, np.inf).min(axis=1))
    return best


class RayCaster:
    """Casts a scan against fixed boxes and cylinders cut at scan_height, plus per-scan dynamic boxes.

    boxes: objects with .z, .top, .corners() (alandr.sim.world.Box); cylinders: objects with x, y, radius, z, top.
    """

    CELL = 1.0      # m, broad-phase grid cell
    SLACK = 0.01    # m added to range_max for the broad phase (far above the rounding of any range)
    BROAD_PHASE_MIN = 100   # static segments + circles up to which brute force is cheaper (see the module doc)

    def __init__(self, boxes, cylinders, scan_height, params=None, broad_phase=None):
        """broad_phase: True / False forces the grid on / off; None (default) uses it when the static geometry is
        wider or deeper than the broad phase's query square and has more than BROAD_PHASE_MIN segments and circles."""
        self.params = params or LidarParams()
        self.scan_height = float(scan_height)
        self._angles = self.params.angles()
        self._starts, self._edges = box_segments([b for b in boxes if crosses(b.z, b.top, self.scan_height)])
        self._inv_len2 = 1.0 / np.maximum((self._edges ** 2).sum(axis=1), 1e-300)
        cut = [c for c in cylinders if crosses(c.z, c.top, self.scan_height)]
        self._centres = np.array([(c.x, c.y) for c in cut], float).reshape(-1, 2)
        self._radii = np.array([c.radius for c in cut], float)
        ends = self._starts + self._edges
        self._segment_grid = UniformGrid(np.minimum(self._starts, ends), np.maximum(self._starts, ends), self.CELL)
        r = self._radii[:, None]
        self._circle_grid = UniformGrid(self._centres - r, self._centres + r, self.CELL)
        if broad_phase is None:
            lo = np.vstack([self._starts, ends, self._centres - r]).min(axis=0, initial=np.inf)
            hi = np.vstack([self._starts, ends, self._centres + r]).max(axis=0, initial=-np.inf)
            broad_phase = bool(np.any(hi - lo > 2.0 * (self.params.range_max + self.SLACK))
                               and len(self._starts) + len(self._radii) > self.BROAD_PHASE_MIN)
        self.broad_phase = broad_phase

    @classmethod
    def for_world(cls, world, scan_height, params=None, broad_phase=None):
        return cls(world.static_boxes(), world.static_cylinders(), scan_height, params, broad_phase)

    @property
    def num_static_segments(self):
        return self._starts.shape[0]

    def _front_faces(self, x, y, index):
        """Mask of the static segments ``index`` that can be a first hit from (x, y): facing the origin, in range.

        Box corners run counter-clockwise, so (e_y, -e_x) is an edge's outward normal; a face whose outward side does
        not contain the origin is hidden behind the face opposite it (the origin is outside every box). Segments whose
        nearest point is beyond range_max cannot return either.
        """
        starts, edges = self._starts[index], self._edges[index]
        wx, wy = x - starts[:, 0], y - starts[:, 1]
        facing = wx * edges[:, 1] - wy * edges[:, 0] > 0.0
        t = np.clip((wx * edges[:, 0] + wy * edges[:, 1]) * self._inv_len2[index], 0.0, 1.0)
        gx, gy = wx - t * edges[:, 0], wy - t * edges[:, 1]
        near = gx * gx + gy * gy <= self.params.range_max ** 2
        return facing & near

    def cast(self, x, y, yaw, dynamic_boxes=()):
        """Exact ranges (N,) from a laser at (x, y) with heading yaw (world frame), REP-117 +-inf; no noise.

        broad_phase False tests every static segment and circle (the reference the broad phase must equal).
        """
        if self.broad_phase:
            reach = self.params.range_max + self.SLACK
            segments = self._segment_grid.query(x - reach, y - reach, x + reach, y + reach)
            circles = self._circle_grid.query(x - reach, y - reach, x + reach, y + reach)
        else:
            segments = circles = slice(None)
        keep = self._front_faces(x, y, segments)
        starts, edges = self._starts[segments][keep], self._edges[segments][keep]
        dynamic = [b for b in dynamic_boxes if crosses(b.z, b.top, self.scan_height)]
        if dynamic:
            ds, de = box_segments(dynamic)
            starts, edges = np.vstack([starts, ds]), np.vstack([edges, de])
        a = yaw + self._angles
        directions = np.stack([np.cos(a), np.sin(a)], axis=1)
        ranges = cast_rays(np.array([x, y], float), directions, starts, edges, self._centres[circles],
                           self._radii[circles])
        ranges[ranges > self.params.range_max] = np.inf
        ranges[ranges < self.params.range_min] = -np.inf
        return ranges


def add_range_noise(ranges, rng, std, range_min, range_max):
    """Gaussian noise on the finite ranges, clipped to [range_min, range_max]; +-inf stay. Returns a new array."""
    out = np.array(ranges, float)
    if std <= 0.0:
        return out
    finite = np.isfinite(out)
    noise = rng.normal(0.0, std, size=out.shape)
    out[finite] = np.clip(out[finite] + noise[finite], range_min, range_max)
    return out
