# SPDX-License-Identifier: BSD-3-Clause
"""map_server map files in Python (ROS-free): save as map_saver does, load as map_server does, crop, check.

The same rules as the C++ ``alandr::maps`` code (include/alandr/maps/map_file.h), which follows ROS 1 map_saver /
map_server: saving writes 254 for cells 0..``free`` (default 25), 0 for cells >= ``occupied`` (default 65) and 205
otherwise (unknown -1 included), a P5 PGM whose first row is the map's top row (largest y), and the YAML map_saver
writes plus ``mode: trinary``. Loading gives a pixel v the occupancy p = (255 - v) / 255 (v / 255 with ``negate``)
and, in mode trinary, 100 when p > occupied_thresh, 0 when p < free_thresh, else -1. Grids are numpy int8 arrays
with row 0 at the bottom (nav_msgs/OccupancyGrid order): ``grid[row, column]``, row = y index.

Example:
    >>> import tempfile, os
    >>> grid = np.full((4, 6), -1, dtype=np.int8); grid[1, 1:5] = 0; grid[2, 2] = 100
    >>> path = save_map(grid, 0.05, (1.0, 2.0, 0.0), os.path.join(tempfile.mkdtemp(), 'room'))
    >>> os.path.basename(path)
    'room.yaml'
    >>> m = load_map(path)
    >>> m.resolution, m.origin, int(m.grid[2, 2]), int(m.grid[1, 1]), int(m.grid[0, 0])
    (0.05, (1.0, 2.0, 0.0), 100, 0, -1)
    >>> cropped, origin = crop_to_known(grid, 0.05, (1.0, 2.0, 0.0), margin_cells=0)
    >>> cropped.shape, tuple(round(v, 3) for v in origin)
    ((2, 4), (1.05, 2.05, 0.0))
"""
import dataclasses
import math
import pathlib

import numpy as np

UNKNOWN, FREE, OCCUPIED = -1, 0, 100
_REQUIRED = ('image', 'resolution', 'origin', 'negate', 'occupied_thresh', 'free_thresh')


class MapFileError(ValueError):
    """A missing, truncated or inconsistent map file; the message names the file and the field."""


@dataclasses.dataclass
class MapFile:
    """A loaded map: cells (int8, row 0 at the bottom), m per cell, origin (x, y, yaw) of cell (0, 0)'s corner."""
    grid: np.ndarray
    resolution: float
    origin: tuple
    yaml_path: str
    image_path: str


def map_to_image(grid, occupied=65, free=25):
    """Cells -> map_saver pixels (uint8, row 0 = the map's top row)."""
    a = np.asarray(grid, dtype=np.int16)
    if a.ndim != 2 or a.size == 0:
        raise ValueError(f'grid must be a non-empty 2-D array, got shape {a.shape}')
    if not 0 <= free < occupied <= 100:
        raise ValueError(f'need 0 <= free < occupied <= 100, got free {free}, occupied {occupied}')
    pixels = np.full(a.shape, 205, dtype=np.uint8)
    pixels[(a >= 0) & (a <= free)] = 254
    pixels[a >= occupied] = 0
    return np.flipud(pixels)


def save_map(grid, resolution, origin, base, occupied=65, free=25, creator='alandr map_saver'):
    """Writes BASE.pgm and BASE.yaml as ``map_saver -f BASE`` does; returns the YAML path (pathlib.Path).

    grid: cells (row 0 at the bottom); resolution: m per cell; origin: (x, y[, yaw]) of cell (0, 0)'s outer corner in
    the map frame (m, rad). The parent folder is created. ValueError on an empty grid or resolution <= 0."""
    if not resolution > 0.0:
        raise ValueError(f'resolution must be > 0, got {resolution}')
    ox, oy = float(origin[0]), float(origin[1])
    oyaw = float(origin[2]) if len(origin) > 2 else 0.0
    pixels = map_to_image(grid, occupied, free)
    base = pathlib.Path(base)
    base.parent.mkdir(parents=True, exist_ok=True)
    pgm = base.parent / (base.name + '.pgm')
    yaml_path = base.parent / (base.name + '.yaml')
    with open(pgm, 'wb') as f:
        header = b'P5\n# CREATOR: %s %.3f m/pix\n%d %d\n255\n'
        f.write(header % (creator.encode(), resolution, pixels.shape[1], pixels.shape[0]))
        f.write(pixels.tobytes())
    yaml_path.write_text(f'image: {pgm.name}\nresolution: {resolution:f}\norigin: [{ox:f}, {oy:f}, {oyaw:f}]\n'
                         'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n\n')
    return yaml_path


def crop_to_known(grid, resolution, origin, margin_cells=5):
    """The bounding box of the known cells (>= 0) grown by margin_cells (within the grid), and its origin.

    Returns (cropped grid, (x, y, yaw)); a grid without known cells is returned whole. The origin moves along the
    grid's own axes (a rotated origin stays rotated)."""
    a = np.asarray(grid)
    rows, cols = np.nonzero(a >= 0)
    oyaw = float(origin[2]) if len(origin) > 2 else 0.0
    if len(rows) == 0:
        return a, (float(origin[0]), float(origin[1]), oyaw)
    r0 = max(int(rows.min()) - margin_cells, 0)
    r1 = min(int(rows.max()) + margin_cells + 1, a.shape[0])
    c0 = max(int(cols.min()) - margin_cells, 0)
    c1 = min(int(cols.max()) + margin_cells + 1, a.shape[1])
    dx, dy = c0 * resolution, r0 * resolution
    c, s = math.cos(oyaw), math.sin(oyaw)
    return a[r0:r1, c0:c1], (float(origin[0]) + c * dx - s * dy, float(origin[1]) + s * dx + c * dy, oyaw)


def _parse_yaml(path):
    import yaml
    try:
        text = path.read_text()
    except OSError as e:
        raise MapFileError(f"map file '{path}': cannot read: {e.strerror}") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise MapFileError(f"map file '{path}': not YAML: {e}") from None
    if not isinstance(doc, dict):
        raise MapFileError(f"map file '{path}': expected a mapping of keys, got {type(doc).__name__}")
    for key in _REQUIRED:
        if key not in doc:
            raise MapFileError(f"map file '{path}': field '{key}': missing")

    def number(key, ok, what):
        v = doc[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not ok(v):
            raise MapFileError(f"map file '{path}': field '{key}': expected {what}, got {v!r}")
        return float(v)

    res = number('resolution', lambda v: v > 0, 'a number > 0')
    occ = number('occupied_thresh', lambda v: 0 <= v <= 1, 'a number in [0, 1]')
    free = number('free_thresh', lambda v: 0 <= v <= 1, 'a number in [0, 1]')
    if not free < occ:
        raise MapFileError(f"map file '{path}': field 'free_thresh': {free} must be below occupied_thresh {occ}")
    origin = doc['origin']
    if (not isinstance(origin, list) or len(origin) != 3
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in origin)):
        raise MapFileError(f"map file '{path}': field 'origin': expected [x, y, yaw], got {origin!r}")
    negate = doc['negate']
    if negate not in (0, 1, True, False):
        raise MapFileError(f"map file '{path}': field 'negate': expected 0 or 1, got {negate!r}")
    mode = doc.get('mode', 'trinary')
    if mode not in ('trinary', 'scale', 'raw'):
        raise MapFileError(f"map file '{path}': field 'mode': expected trinary, scale or raw, got {mode!r}")
    if not isinstance(doc['image'], str) or not doc['image']:
        raise MapFileError(f"map file '{path}': field 'image': expected a file name, got {doc['image']!r}")
    return doc['image'], res, tuple(float(v) for v in origin), bool(negate), occ, free, mode


def read_pgm(path):
    """Reads a P5 or P2 PGM (comments allowed, maxval <= 65535 rescaled to 0..255): uint8, row 0 at the top."""
    path = pathlib.Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise MapFileError(f"image file '{path}': cannot read: {e.strerror}") from None
    tokens, pos = [], 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if pos < len(data) and data[pos:pos + 1] == b'#':
            while pos < len(data) and data[pos:pos + 1] not in (b'\n', b'\r'):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace() and data[pos:pos + 1] != b'#':
            pos += 1
        if start == pos:
            raise MapFileError(f"image file '{path}': truncated header")
        tokens.append(data[start:pos])
    magic = tokens[0]
    if magic not in (b'P5', b'P2'):
        raise MapFileError(f"image file '{path}': not a PGM (magic {magic!r}, expected P5 or P2)")
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise MapFileError(f"image file '{path}': bad header {tokens[1:]!r}") from None
    if width <= 0 or height <= 0 or not 0 < maxval <= 65535:
        raise MapFileError(f"image file '{path}': bad size {width} x {height} or maxval {maxval}")
    n = width * height
    if magic == b'P5':
        pos += 1  # the single whitespace after maxval
        dtype = np.dtype('>u2') if maxval > 255 else np.dtype(np.uint8)
        body = data[pos:pos + n * dtype.itemsize]
        if len(body) < n * dtype.itemsize:
            raise MapFileError(f"image file '{path}': truncated pixel data: expected {n * dtype.itemsize} bytes, "
                               f'got {len(body)}')
        values = np.frombuffer(body, dtype=dtype).astype(np.int64)
    else:
        values = np.array([int(t) for t in data[pos:].split()[:n]], dtype=np.int64)
        if len(values) < n:
            raise MapFileError(f"image file '{path}': truncated pixel data: expected {n} values, got {len(values)}")
    if maxval != 255:
        values = (values * 255 + maxval // 2) // maxval
    return np.clip(values, 0, 255).astype(np.uint8).reshape(height, width)


def load_map(yaml_path):
    """Loads a map_server YAML + image (PGM) as map_server does (see the module comment); MapFileError names the
    file and the field on a missing, truncated or inconsistent file."""
    yaml_path = pathlib.Path(yaml_path)
    image, res, origin, negate, occ, free, mode = _parse_yaml(yaml_path)
    image_path = pathlib.Path(image) if pathlib.Path(image).is_absolute() else yaml_path.parent / image
    try:
        pixels = read_pgm(image_path)
    except MapFileError as e:
        raise MapFileError(f"map file '{yaml_path}': field 'image': {e}") from None
    v = np.flipud(pixels).astype(np.float64)
    if mode == 'raw':
        grid = v.astype(np.int16)
    else:
        p = v / 255.0 if negate else (255.0 - v) / 255.0
        grid = np.full(p.shape, UNKNOWN, dtype=np.int16)
        grid[p > occ] = OCCUPIED
        grid[p < free] = FREE
        if mode == 'scale':
            band = (p >= free) & (p <= occ)
            grid[band] = 1 + np.floor(98 * (p[band] - free) / (occ - free)).astype(np.int16)
    return MapFile(grid.astype(np.int8), res, origin, str(yaml_path), str(image_path))


def surface_distance(world, xs, ys):
    """Distance (m) from each world-frame point to the nearest wall face or obstacle outline of a world
    (alandr.sim.world.World): the outer walls on ``bounds``, every obstacle and the table (as
    test/ros/check_slam_scene1.py measures a SLAM map)."""
    from alandr.sim.world import Box, Cylinder
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    x0, y0, x1, y1 = world.bounds
    d = np.minimum.reduce([np.abs(xs - x0), np.abs(xs - x1), np.abs(ys - y0), np.abs(ys - y1)])
    for o in list(world.obstacles) + [world.table]:
        if isinstance(o, Cylinder):
            d = np.minimum(d, np.abs(np.hypot(xs - o.x, ys - o.y) - o.radius))
        elif isinstance(o, Box):
            c, s = math.cos(o.yaw), math.sin(o.yaw)
            lx = c * (xs - o.x) + s * (ys - o.y)
            ly = -s * (xs - o.x) + c * (ys - o.y)
            qx, qy = np.abs(lx) - o.size[0] / 2.0, np.abs(ly) - o.size[1] / 2.0
            outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
            inside = np.minimum(np.maximum(qx, qy), 0.0)
            d = np.minimum(d, np.abs(outside + inside))
    return d


def _inside_obstacle(world, xs, ys, depth):
    """True where a point lies inside a wall's, an obstacle's or the table's outline by more than depth (m)."""
    from alandr.sim.world import Box, Cylinder
    inside = np.zeros(np.shape(xs), dtype=bool)
    for o in world.static_boxes() + world.static_cylinders():
        if isinstance(o, Cylinder):
            inside |= np.hypot(xs - o.x, ys - o.y) < o.radius - depth
        elif isinstance(o, Box):
            c, s = math.cos(o.yaw), math.sin(o.yaw)
            lx = c * (xs - o.x) + s * (ys - o.y)
            ly = -s * (xs - o.x) + c * (ys - o.y)
            inside |= (np.abs(lx) < o.size[0] / 2.0 - depth) & (np.abs(ly) < o.size[1] / 2.0 - depth)
    return inside


@dataclasses.dataclass
class MapQuality:
    """How well a map matches its world: occupied cells on real surfaces, outer walls seen, free floor known."""
    occupied_cells: int
    surface_fraction: float      # occupied cells whose centre lies within surface_m of a real surface or inside one
    wall_fraction: float         # samples along the outer walls' inner faces with an occupied cell within wall_m
    floor_known_fraction: float  # floor points (>= clearance_m from every surface) the map says free
    free_inside_obstacles: int   # cells the map says free whose centre lies inside an obstacle by > surface_m

    def __str__(self):
        return (f'{self.occupied_cells} occupied cells, {100 * self.surface_fraction:.1f} % on a real surface, '
                f'outer walls {100 * self.wall_fraction:.1f} % seen, floor {100 * self.floor_known_fraction:.1f} % '
                f'known free, {self.free_inside_obstacles} free cells inside obstacles')


def map_quality(world, grid, resolution, origin, surface_m=0.1, wall_m=0.1, clearance_m=0.3, occupied=65, free=25):
    """Compares a map with a world file's geometry (alandr.sim.world.World); the map frame must be the world frame.

    grid: cells (row 0 at the bottom; >= occupied counts as occupied, 0..free as free), resolution: m per cell,
    origin: (x, y, yaw) of cell (0, 0)'s corner in the world frame. surface_m: how close to a surface an occupied
    cell's centre must be (0.1 m = two 5 cm cells, the SLAM rostest's rule), unless it lies inside an obstacle (a
    rasterised world is solid); wall_m: how close to a sample of an
    outer wall's inner face (every resolution metres) the nearest occupied cell centre must be for it to count as
    seen; clearance_m: floor points this far from every surface are expected known free.

    Example (the world rasterised by map_from_world is a perfect map):
        >>> from alandr.sim.world import load_world
        >>> from alandr.tools.map_from_world import rasterize
        >>> world = load_world('worlds/scene1.yaml')
        >>> grid, (ox, oy) = rasterize(world, 0.05, 0.19)
        >>> q = map_quality(world, grid, 0.05, (ox, oy, 0.0))
        >>> q.surface_fraction, q.wall_fraction, q.floor_known_fraction, q.free_inside_obstacles
        (1.0, 1.0, 1.0, 0)
    """
    import cv2
    a = np.asarray(grid, dtype=np.int16)
    ox, oy = float(origin[0]), float(origin[1])
    oyaw = float(origin[2]) if len(origin) > 2 else 0.0
    c, s = math.cos(oyaw), math.sin(oyaw)

    def to_world(rows, cols):
        mx, my = (cols + 0.5) * resolution, (rows + 0.5) * resolution
        return ox + c * mx - s * my, oy + s * mx + c * my

    def to_cell(xs, ys):
        dx, dy = xs - ox, ys - oy
        rows = np.floor((-s * dx + c * dy) / resolution).astype(int)
        return rows, np.floor((c * dx + s * dy) / resolution).astype(int)

    occ = a >= occupied
    rows, cols = np.nonzero(occ)
    wx, wy = to_world(rows, cols)
    on_surface = (surface_distance(world, wx, wy) <= surface_m + 1e-9) | _inside_obstacle(world, wx, wy, 0.0)
    surface_fraction = float(np.mean(on_surface)) if len(rows) else 0.0

    # Distance (m) from every cell centre to the nearest occupied cell centre.
    to_occupied = cv2.distanceTransform(np.where(occ, 0, 255).astype(np.uint8), cv2.DIST_L2,
                                        cv2.DIST_MASK_PRECISE).astype(np.float64) * resolution
    x0, y0, x1, y1 = world.bounds
    along_x = np.arange(x0, x1 + 1e-9, resolution)
    along_y = np.arange(y0, y1 + 1e-9, resolution)
    sx = np.concatenate([along_x, along_x, np.full(len(along_y), x0), np.full(len(along_y), x1)])
    sy = np.concatenate([np.full(len(along_x), y0), np.full(len(along_x), y1), along_y, along_y])
    r, k = to_cell(sx, sy)
    inside = (r >= 0) & (r < a.shape[0]) & (k >= 0) & (k < a.shape[1])
    # The sample's cell centre is up to half a cell diagonal from the sample itself.
    near = np.zeros(len(sx), dtype=bool)
    near[inside] = to_occupied[r[inside], k[inside]] <= wall_m + resolution * 0.7072 + 1e-9
    wall_fraction = float(np.mean(near)) if len(near) else 0.0

    fx, fy = np.meshgrid(np.arange(x0 + resolution / 2, x1, resolution), np.arange(y0 + resolution / 2, y1, resolution))
    fx, fy = fx.ravel(), fy.ravel()
    floor = (surface_distance(world, fx, fy) >= clearance_m) & ~_inside_obstacle(world, fx, fy, 0.0)
    r, k = to_cell(fx[floor], fy[floor])
    inside = (r >= 0) & (r < a.shape[0]) & (k >= 0) & (k < a.shape[1])
    values = np.full(len(r), -1, dtype=np.int16)
    values[inside] = a[r[inside], k[inside]]
    floor_known_fraction = float(np.mean((values >= 0) & (values <= free))) if len(values) else 0.0

    rows, cols = np.nonzero((a >= 0) & (a <= free))
    wx, wy = to_world(rows, cols)
    free_inside = int(np.count_nonzero(_inside_obstacle(world, wx, wy, surface_m)))
    return MapQuality(int(occ.sum()), surface_fraction, wall_fraction, floor_known_fraction, free_inside)
