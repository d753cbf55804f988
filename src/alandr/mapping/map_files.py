# SPDX-License-Identifier: BSD-3-Clause
"""Occupancy maps and map_server map files in Python (ROS-free): the one map type, load as map_server does, save as
map_saver does, crop, check against a world.

``OccupancyMap`` holds ``data`` as an (height, width) int8 array in the nav_msgs/OccupancyGrid convention: row 0 is
the row of lowest y, -1 (``UNKNOWN``) unknown, 0 (``FREE``) .. 100 (``OCCUPIED``) occupancy; ``origin`` is the pose
(x, y, yaw) of cell (0, 0)'s outer corner in the map frame, ``resolution`` the cell side in metres. Cell (row, col)
of an unrotated map has its centre at (origin_x + (col + 0.5) res, origin_y + (row + 0.5) res).

Files follow the C++ ``alandr::maps`` code (include/alandr/maps/map_file.h) that map_server, map_saver and the
localiser use, with the same rules and the same messages (test/data/map_cases/cases.txt lists the files both accept
or refuse): the YAML is flat ``key: value`` lines (``image resolution origin negate occupied_thresh free_thresh
[mode]``, unknown keys ignored, a duplicated or indented key refused); numbers are decimals in any YAML float
spelling (1e-9, 1.0e-2, .5, +0.05, 5E-2, quoted or not; no hex, '_', .inf or .nan); resolution lies in
[MIN_RESOLUTION, MAX_RESOLUTION]; the image is a P5 or P2 PGM of at most MAX_MAP_CELLS pixels, checked against the
file's length before anything is allocated. Loading gives a pixel v the occupancy p = (255 - v) / 255 (v / 255 with
``negate``) and, in mode trinary, 100 when p > occupied_thresh, 0 when p < free_thresh, else -1. Saving writes 254 for
cells 0..``free`` (default 25), 0 for cells >= ``occupied`` (default 65) and 205 otherwise (unknown -1 included), a
P5 PGM whose first row is the map's top row (largest y), and the YAML map_saver writes plus ``mode: trinary``.

Example:
    >>> import tempfile, os
    >>> grid = np.full((4, 6), -1, dtype=np.int8); grid[1, 1:5] = 0; grid[2, 2] = 100
    >>> saved = save_map(OccupancyMap(grid, 0.05, (1.0, 2.0)), os.path.join(tempfile.mkdtemp(), 'room'))
    >>> os.path.basename(saved.yaml), os.path.basename(saved.pgm)
    ('room.yaml', 'room.pgm')
    >>> m = load_map(saved.yaml)
    >>> m.resolution, m.origin, int(m.data[2, 2]), int(m.data[1, 1]), int(m.data[0, 0])
    (0.05, (1.0, 2.0, 0.0), 100, 0, -1)
    >>> m.extent(), m.known_extent(margin_m=0.0)
    ((1.0, 1.3, 2.0, 2.2), (1.05, 1.25, 2.05, 2.15))
    >>> cropped, origin = crop_to_known(grid, 0.05, (1.0, 2.0, 0.0), margin_cells=0)
    >>> cropped.shape, tuple(round(v, 3) for v in origin)
    ((2, 4), (1.05, 2.05, 0.0))
"""
import dataclasses
import math
import os
import pathlib
import re
from typing import NamedTuple, Tuple

import numpy as np

UNKNOWN, FREE, OCCUPIED = -1, 0, 100
MIN_RESOLUTION, MAX_RESOLUTION = 1e-4, 100.0  # m per cell, as map_file.h (the reasons are there)
MAX_MAP_CELLS = 1 << 28  # 16384 x 16384; as map_file.h: one OccupancyGrid well below roscpp's 1 GB message limit
_NUMBER = re.compile(r'[-+]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][-+]?[0-9]+)?')
_SPACE = ' \t\n\r\f\v'  # C isspace, as the C++ reader


class MapFileError(ValueError):
    """A missing, truncated or inconsistent map file; the message names the file, the field and the value."""


@dataclasses.dataclass
class OccupancyMap:
    """A grid in the nav_msgs/OccupancyGrid layout (see the module docstring). ValueError on data that is not a
    non-empty 2-D array of int8 values (at most MAX_MAP_CELLS), a resolution outside [MIN_RESOLUTION,
    MAX_RESOLUTION] or a non-finite origin; origin (x, y) means yaw 0."""
    data: np.ndarray
    resolution: float
    origin: Tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        a = np.asarray(self.data)
        if a.ndim != 2 or a.size == 0 or a.size > MAX_MAP_CELLS:
            raise ValueError(f'map data must be a non-empty 2-D array of at most {MAX_MAP_CELLS} cells, got shape '
                             f'{a.shape}')
        if a.dtype != np.int8:
            if not np.issubdtype(a.dtype, np.integer) or a.min() < -128 or a.max() > 127:
                raise ValueError(f'map data must be int8 cell values (-1 unknown, 0..100), got {a.dtype} values '
                                 f'{a.min()}..{a.max()}')
            a = a.astype(np.int8)
        self.data = a
        r = self.resolution
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not MIN_RESOLUTION <= r <= MAX_RESOLUTION:
            raise ValueError(f'map resolution must be a number in [{MIN_RESOLUTION}, {MAX_RESOLUTION:g}] m per cell, '
                             f'got {r!r}')
        self.resolution = float(r)
        o = tuple(float(v) for v in self.origin)
        if len(o) not in (2, 3) or not all(math.isfinite(v) for v in o):
            raise ValueError(f'map origin must be finite (x, y[, yaw]), got {self.origin!r}')
        self.origin = o if len(o) == 3 else o + (0.0,)

    @property
    def height(self):
        return self.data.shape[0]

    @property
    def width(self):
        return self.data.shape[1]

    def _unrotated(self, what):
        if self.origin[2] != 0.0:
            raise ValueError(f'{what} needs an unrotated map, origin yaw is {self.origin[2]}')

    def extent(self):
        """(xmin, xmax, ymin, ymax) of the grid's outer border in the map frame (matplotlib imshow's extent)."""
        self._unrotated('extent')
        x0, y0 = self.origin[:2]
        return (x0, x0 + self.width * self.resolution, y0, y0 + self.height * self.resolution)

    def known_extent(self, margin_m=0.3):
        """(xmin, xmax, ymin, ymax) around the known cells plus margin_m; the whole grid when nothing is known."""
        box = known_box(self.data)
        if box is None:
            return self.extent()
        self._unrotated('known_extent')
        x0, y0 = self.origin[:2]
        r = self.resolution
        r0, r1, c0, c1 = box[0], box[1] + 1, box[2], box[3] + 1
        return (x0 + c0 * r - margin_m, x0 + c1 * r + margin_m, y0 + r0 * r - margin_m, y0 + r1 * r + margin_m)

    def trinary(self, occupied=65, free=25):
        """-1 / 0 / 100 array: value >= occupied -> 100, 0 <= value <= free -> 0, anything else -> -1."""
        out = np.full(self.data.shape, UNKNOWN, dtype=np.int16)
        out[(self.data >= 0) & (self.data <= free)] = FREE
        out[self.data >= occupied] = OCCUPIED
        return out

    def cell_offset(self, other):
        """(d_row, d_col) such that cell (r, c) of ``other`` has the same centre as cell (r + d_row, c + d_col) of
        this map; ValueError when the resolutions differ, a map is rotated or the cell grids are not aligned (by more
        than 1 % of a cell)."""
        if abs(self.resolution - other.resolution) > 1e-6 * self.resolution:  # float32 in OccupancyGrid
            raise ValueError(f'map resolutions differ: {self.resolution} vs {other.resolution}')
        self._unrotated('cell_offset')
        other._unrotated('cell_offset')
        dc = (other.origin[0] - self.origin[0]) / self.resolution
        dr = (other.origin[1] - self.origin[1]) / self.resolution
        if abs(dc - round(dc)) > 0.01 or abs(dr - round(dr)) > 0.01:
            raise ValueError(f'map cells are not aligned: origins {self.origin[:2]} and {other.origin[:2]} differ by '
                             f'({dc:.3f}, {dr:.3f}) cells')
        return int(round(dr)), int(round(dc))


class SavedMap(NamedTuple):
    """The two files save_map wrote."""
    pgm: pathlib.Path
    yaml: pathlib.Path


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


def save_map(occupancy_map, base, occupied=65, free=25, creator='alandr map_saver'):
    """Writes BASE.pgm and BASE.yaml of an OccupancyMap as ``map_saver -f BASE --occ OCCUPIED --free FREE`` does;
    returns the paths (SavedMap). The parent folder is created; OSError when a file cannot be written."""
    m = occupancy_map
    pixels = map_to_image(m.data, occupied, free)
    base = pathlib.Path(base)
    base.parent.mkdir(parents=True, exist_ok=True)
    saved = SavedMap(base.parent / (base.name + '.pgm'), base.parent / (base.name + '.yaml'))
    with open(saved.pgm, 'wb') as f:
        header = b'P5\n# CREATOR: %s %.3f m/pix\n%d %d\n255\n'
        f.write(header % (creator.encode(), m.resolution, pixels.shape[1], pixels.shape[0]))
        f.write(pixels.tobytes())
    ox, oy, oyaw = m.origin
    saved.yaml.write_text(f'image: {saved.pgm.name}\nresolution: {m.resolution:f}\n'
                          f'origin: [{ox:f}, {oy:f}, {oyaw:f}]\n'
                          'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n\n')
    return saved


def known_box(grid):
    """(row0, row1, col0, col1), the first and last rows and columns holding a known cell (>= 0), or None.

    >>> g = np.full((4, 5), -1, np.int8); g[1, 2] = g[2, 3] = 0
    >>> known_box(g), known_box(np.full((2, 2), -1))
    ((1, 2, 2, 3), None)
    """
    return mask_box(np.asarray(grid) >= 0)


def mask_box(mask):
    """(row0, row1, col0, col1), the first and last rows and columns of a 2-D boolean mask holding a True, or
    None."""
    rows, cols = mask.any(axis=1), mask.any(axis=0)
    if not rows.any():
        return None
    return (int(rows.argmax()), len(rows) - 1 - int(rows[::-1].argmax()),
            int(cols.argmax()), len(cols) - 1 - int(cols[::-1].argmax()))


def crop_to_known(grid, resolution, origin, margin_cells=5):
    """The bounding box of the known cells (>= 0) grown by margin_cells (within the grid), and its origin.

    Returns (cropped grid, (x, y, yaw)); a grid without known cells is returned whole. The origin moves along the
    grid's own axes (a rotated origin stays rotated)."""
    a = np.asarray(grid)
    box = known_box(a)
    oyaw = float(origin[2]) if len(origin) > 2 else 0.0
    if box is None:
        return a, (float(origin[0]), float(origin[1]), oyaw)
    r0 = max(box[0] - margin_cells, 0)
    r1 = min(box[1] + margin_cells + 1, a.shape[0])
    c0 = max(box[2] - margin_cells, 0)
    c1 = min(box[3] + margin_cells + 1, a.shape[1])
    dx, dy = c0 * resolution, r0 * resolution
    c, s = math.cos(oyaw), math.sin(oyaw)
    return a[r0:r1, c0:c1], (float(origin[0]) + c * dx - s * dy, float(origin[1]) + s * dx + c * dy, oyaw)


# The YAML and PGM readers below are line-for-line ports of src/core/maps/map_file.cpp (same rules, same messages).

def _strip_comment(line):
    """Drops a trailing '# comment' that is not inside quotes (YAML needs whitespace before '#')."""
    quote = ''
    for i, c in enumerate(line):
        if quote:
            if c == quote:
                quote = ''
        elif c in '\'"':
            quote = c
        elif c == '#' and (i == 0 or line[i - 1] in _SPACE):
            return line[:i]
    return line


def _unquote(v):
    return v[1:-1] if len(v) >= 2 and v[0] in '\'"' and v[-1] == v[0] else v


def _number(text):
    """A finite decimal in any YAML float spelling, or None."""
    t = text.strip(_SPACE)
    if not _NUMBER.fullmatch(t):
        return None
    v = float(t)
    return v if math.isfinite(v) else None


def parse_map_yaml(text, source):
    """map_server YAML text -> (image path resolved against source's folder, resolution, origin (x, y, yaw), negate,
    occupied_thresh, free_thresh, mode); MapFileError as map_file.h's parseMapYaml."""
    def fail(what):
        raise MapFileError(f"map file '{source}': {what}")

    kv = {}
    for line_no, raw in enumerate(text.split('\n'), 1):
        line = _strip_comment(raw).strip(_SPACE)
        if not line or line in ('---', '...'):
            continue
        if raw[0] in _SPACE:
            fail(f"line {line_no}: nested or indented entries are not part of the map_server format: '{line}'")
        colon = line.find(':')
        if colon <= 0:
            fail(f"line {line_no}: expected 'key: value', got '{line}'")
        key, value = _unquote(line[:colon].strip(_SPACE)), line[colon + 1:].strip(_SPACE)
        if key in kv:
            fail(f"field '{key}': appears twice (line {line_no})")
        kv[key] = value

    def get(key):
        if key not in kv:
            fail(f"missing field '{key}'")
        return kv[key]

    def number(key):
        v = _number(_unquote(get(key)))
        if v is None:
            fail(f"field '{key}': expected a number, got '{kv[key]}'")
        return v

    image = _unquote(get('image'))
    if not image:
        fail("field 'image': is empty")
    image_path = image if image.startswith('/') else os.path.join(os.path.dirname(source), image)
    res = number('resolution')
    if not MIN_RESOLUTION <= res <= MAX_RESOLUTION:
        fail(f"field 'resolution': expected a number in [0.0001, 100] (m per cell), got '{kv['resolution']}'")
    v = get('origin')
    if len(v) < 2 or v[0] != '[' or v[-1] != ']':
        fail(f"field 'origin': expected [x, y, yaw], got '{v}'")
    items = v[1:-1].split(',')
    origin = [_number(item) for item in (items[:-1] if items[-1] == '' else items)]  # as std::getline splits
    if None in origin:
        fail(f"field 'origin': expected [x, y, yaw] numbers, got '{v}'")
    if len(origin) != 3:
        fail(f"field 'origin': expected 3 numbers [x, y, yaw], got {len(origin)} in '{v}'")
    negate = {'0': False, 'false': False, 'False': False, '1': True, 'true': True, 'True': True}.get(
        _unquote(get('negate')))
    if negate is None:
        fail(f"field 'negate': expected 0 or 1, got '{kv['negate']}'")
    occ, free = number('occupied_thresh'), number('free_thresh')
    for key, t in (('occupied_thresh', occ), ('free_thresh', free)):
        if not 0.0 <= t <= 1.0:
            fail(f"field '{key}': expected a value in [0, 1], got '{kv[key]}'")
    if free >= occ:
        fail(f"field 'free_thresh': must be below occupied_thresh ({kv['free_thresh']} >= {kv['occupied_thresh']})")
    mode = _unquote(kv.get('mode', 'trinary'))
    if mode not in ('trinary', 'scale', 'raw'):
        fail(f"field 'mode': expected trinary, scale or raw, got '{kv['mode']}'")
    return image_path, res, tuple(origin), negate, occ, free, mode


def _read(path, kind):
    try:
        with open(path, 'rb') as f:
            return f.read()
    except OSError as e:
        raise MapFileError(f"{kind} file '{path}': cannot open: {e.strerror}") from None


def read_pgm(path):
    """Reads a P5 or P2 PGM (comments allowed in the header, maxval <= 65535 rescaled to 0..255): uint8, row 0 at the
    top. MapFileError as map_file.h's readPgm; a header claiming more pixels than the file holds is refused before
    the pixels are allocated."""
    data = _read(path, 'image')

    def fail(what):
        raise MapFileError(f"image file '{path}': {what}")

    if data[:1] != b'P' or data[1:2] not in (b'5', b'2'):
        fail(f"not a PGM (expected magic P5 or P2, got '{data[:2].decode('latin-1')}')")
    token = re.compile(rb'(?:\s|#[^\r\n]*)*([^\s#]*)')
    pos, values = 2, []
    for what in ('width', 'height', 'maxval'):
        m = token.match(data, pos)
        pos, t = m.end(), m.group(1).decode('latin-1')
        if not t:
            fail(f'truncated header, missing {what}')
        if not t.isdigit() or not t.isascii():
            fail(f"{what} is not a number: '{t}'")
        if len(t) > 9:
            fail(f"{what} too large: '{t}'")
        values.append(int(t))
    width, height, maxval = values
    if width <= 0 or height <= 0:
        fail(f'empty image ({width} x {height})')
    if not 0 < maxval <= 65535:
        fail(f'maxval {maxval} outside 1..65535')
    n = width * height
    if n > MAX_MAP_CELLS:
        fail(f'{width} x {height} = {n} cells, more than the limit of {MAX_MAP_CELLS} (2^28)')
    if data[1:2] == b'5':
        if pos >= len(data) or data[pos:pos + 1] not in b' \t\n\r\f\v':
            fail('truncated: no pixel data after the header')
        pos += 1
        dtype = np.dtype('>u2') if maxval > 255 else np.dtype(np.uint8)
        if len(data) - pos < n * dtype.itemsize:
            fail(f'truncated pixel data: expected {n * dtype.itemsize} bytes, got {len(data) - pos}')
        values = np.frombuffer(data, dtype=dtype, count=n, offset=pos)
        bad = np.flatnonzero(values > maxval)
        if len(bad):
            fail(f'pixel {bad[0]} value {values[bad[0]]} exceeds maxval {maxval}')
    else:
        tokens = re.sub(rb'#[^\r\n]*', b'', data[pos:]).split()[:n]  # as long as the file, not the header's claim
        first_bad = len(tokens)  # values are checked in file order, as the C++ reader does
        if not re.fullmatch(rb'(?:[0-9]{1,6} )*', b' '.join(tokens) + b' '):
            first_bad = next(i for i, t in enumerate(tokens) if len(t) > 6 or not t.isdigit())
        values = np.array(tokens[:first_bad], dtype=np.int64)
        over = np.flatnonzero(values > maxval)
        if len(over):
            fail(f'pixel {over[0]} value {tokens[over[0]].decode()} exceeds maxval {maxval}')
        if first_bad < len(tokens):
            fail(f"pixel {first_bad} value '{tokens[first_bad].decode('latin-1')}' is not a number in 0..{maxval}")
        if len(tokens) < n:
            fail(f'truncated pixel data: expected {n} values, got {len(tokens)}')
    if maxval != 255:
        values = (values.astype(np.int64) * 255 + maxval // 2) // maxval
    return values.astype(np.uint8).reshape(height, width)


def _cell_values(negate, occ, free, mode):
    """The cell value of each pixel value 0..255 (int8), by map_server's rules as map_file.cpp's imageToMap."""
    v = np.arange(256)
    if negate:
        v = 255 - v
    if mode == 'raw':
        return v.astype(np.uint8).view(np.int8)
    p = (255.0 - v) / 255.0
    out = np.full(256, UNKNOWN, dtype=np.int8)
    if mode == 'scale':
        band = (p >= free) & (p <= occ)
        out[band] = (1 + 98 * (p[band] - free) / (occ - free)).astype(np.int8)
    out[p > occ] = OCCUPIED
    out[p < free] = FREE
    return out


def load_map(yaml_path):
    """Loads a map_server YAML + image (PGM) as map_server does (see the module comment) into an OccupancyMap;
    MapFileError names the file, the field and the value on a missing, truncated or inconsistent file."""
    source = os.fspath(yaml_path)
    text = _read(source, 'map').decode('utf-8', 'surrogateescape')
    image_path, res, origin, negate, occ, free, mode = parse_map_yaml(text, source)
    try:
        pixels = read_pgm(image_path)
    except MapFileError as e:
        raise MapFileError(f"map file '{source}': field 'image': {e}") from None
    return OccupancyMap(_cell_values(negate, occ, free, mode)[np.flipud(pixels)], res, origin)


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
