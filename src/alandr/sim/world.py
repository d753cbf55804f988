# SPDX-License-Identifier: BSD-3-Clause
"""World files (worlds/*.yaml, the schema of DESIGN.md): loading, validation and the derived static geometry.

Metres, radians, world frame, z up. Every obstacle stands on the floor unless it has an optional ``z`` (height of
its bottom face, for overhanging geometry). The outer walls are boxes whose inner faces lie on ``bounds``, so the
free floor is exactly the bounds rectangle. The table is a solid box from the floor to its top.

Anything malformed raises ValueError with the file and the key path, e.g.
``worlds/bad.yaml: obstacles[2].size: expected 3 positive numbers, got [0.4, -1, 0.7]``.

Example:
    >>> w = load_world('worlds/scene1.yaml')
    >>> w.bounds
    (-4.0, -3.0, 4.0, 3.0)
    >>> len(w.wall_boxes())
    4
"""
import dataclasses
import math
import pathlib
from typing import List, Optional, Tuple, Union

import yaml

SHAPES = ('box', 'cylinder')


@dataclasses.dataclass(frozen=True)
class Box:
    """A box with its bottom face at height ``z``, centred at (x, y), rotated by ``yaw`` about z."""
    x: float
    y: float
    yaw: float
    size: Tuple[float, float, float]
    z: float = 0.0
    name: str = ''

    @property
    def top(self):
        return self.z + self.size[2]

    def corners(self):
        """The four floor-plan corners [(x, y)] counter-clockwise."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.size[0] / 2.0, self.size[1] / 2.0
        return [(self.x + c * px - s * py, self.y + s * px + c * py)
                for px, py in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]


@dataclasses.dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder with its bottom face at height ``z``."""
    x: float
    y: float
    radius: float
    height: float
    z: float = 0.0
    name: str = ''

    @property
    def top(self):
        return self.z + self.height


@dataclasses.dataclass(frozen=True)
class Region:
    """Uniform ranges [lo, hi] for x, y (m) and yaw (rad); lo == hi fixes the value."""
    x: Tuple[float, float]
    y: Tuple[float, float]
    yaw: Tuple[float, float]


@dataclasses.dataclass(frozen=True)
class BlockSpec:
    size: float
    mass: float
    color: Tuple[int, int, int]


@dataclasses.dataclass(frozen=True)
class Dropoff:
    x: float
    y: float
    tolerance: float


@dataclasses.dataclass(frozen=True)
class WallSpec:
    thickness: float
    height: float


Obstacle = Union[Box, Cylinder]


@dataclasses.dataclass(frozen=True)
class World:
    name: str
    bounds: Tuple[float, float, float, float]
    wall: WallSpec
    obstacles: List[Obstacle]
    table: Box
    block: BlockSpec
    robot_start: Region
    block_region: Region
    dropoff: Dropoff
    path: Optional[str] = None

    def wall_boxes(self):
        """The four outer walls as boxes outside the bounds; they overlap at the corners so the room is closed."""
        x0, y0, x1, y1 = self.bounds
        t, h = self.wall.thickness, self.wall.height
        w, d = x1 - x0 + 2 * t, y1 - y0 + 2 * t
        return [Box((x0 + x1) / 2, y0 - t / 2, 0.0, (w, t, h), name='wall_south'),
                Box((x0 + x1) / 2, y1 + t / 2, 0.0, (w, t, h), name='wall_north'),
                Box(x0 - t / 2, (y0 + y1) / 2, 0.0, (t, d, h), name='wall_west'),
                Box(x1 + t / 2, (y0 + y1) / 2, 0.0, (t, d, h), name='wall_east')]

    def static_boxes(self):
        """Walls, box obstacles and the table."""
        return self.wall_boxes() + [o for o in self.obstacles if isinstance(o, Box)] + [self.table]

    def static_cylinders(self):
        return [o for o in self.obstacles if isinstance(o, Cylinder)]


class _Reader:
    """Typed access to a YAML mapping that raises ValueError('<file>: <key>: <problem>')."""

    def __init__(self, path):
        self.path = path

    def fail(self, key, problem):
        raise ValueError(f'{self.path}: {key}: {problem}')

    def mapping(self, data, key):
        if not isinstance(data, dict):
            self.fail(key, f'expected a mapping, got {data!r}')
        return data

    def get(self, data, name, key, default=dataclasses.MISSING):
        if name not in data:
            if default is dataclasses.MISSING:
                self.fail(key, 'missing key')
            return default
        return data[name]

    def number(self, data, name, prefix, positive=False, default=dataclasses.MISSING, minimum=None):
        key = f'{prefix}{name}'
        value = self.get(data, name, key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(key, f'expected a finite number, got {value!r}')
        if positive and value <= 0:
            self.fail(key, f'expected a positive number, got {value!r}')
        if minimum is not None and value < minimum:
            self.fail(key, f'expected a number >= {minimum}, got {value!r}')
        return float(value)

    def numbers(self, data, name, prefix, count, positive=False):
        key = f'{prefix}{name}'
        value = self.get(data, name, key)
        what = f'expected {count} {"positive " if positive else ""}finite numbers, got {value!r}'
        if not isinstance(value, list) or len(value) != count:
            self.fail(key, what)
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (positive and v <= 0):
                self.fail(key, what)
        return tuple(float(v) for v in value)

    def interval(self, data, name, prefix):
        lo, hi = self.numbers(data, name, prefix, 2)
        if lo > hi:
            self.fail(f'{prefix}{name}', f'lower end {lo} is above upper end {hi}')
        return (lo, hi)


def _box(r, data, key, name=''):
    r.mapping(data, key)
    p = key + '.'
    return Box(r.number(data, 'x', p), r.number(data, 'y', p), r.number(data, 'yaw', p, default=0.0),
               r.numbers(data, 'size', p, 3, positive=True), r.number(data, 'z', p, default=0.0, minimum=0.0),
               str(data.get('name', name)))


def _obstacle(r, data, key):
    r.mapping(data, key)
    shape = r.get(data, 'shape', f'{key}.shape')
    if shape not in SHAPES:
        r.fail(f'{key}.shape', f'unknown shape {shape!r}, expected one of {", ".join(SHAPES)}')
    if shape == 'box':
        return _box(r, data, key)
    p = key + '.'
    return Cylinder(r.number(data, 'x', p), r.number(data, 'y', p), r.number(data, 'radius', p, positive=True),
                    r.number(data, 'height', p, positive=True), r.number(data, 'z', p, default=0.0, minimum=0.0),
                    str(data.get('name', '')))


def _region(r, data, key, bounds):
    r.mapping(data, key)
    p = key + '.'
    region = Region(r.interval(data, 'x', p), r.interval(data, 'y', p), r.interval(data, 'yaw', p))
    x0, y0, x1, y1 = bounds
    if region.x[0] < x0 or region.x[1] > x1:
        r.fail(f'{key}.x', f'range {list(region.x)} is not inside bounds x [{x0}, {x1}]')
    if region.y[0] < y0 or region.y[1] > y1:
        r.fail(f'{key}.y', f'range {list(region.y)} is not inside bounds y [{y0}, {y1}]')
    return region


def _inside(bounds, x, y):
    return bounds[0] < x < bounds[2] and bounds[1] < y < bounds[3]


def parse_world(data, path='<world>'):
    """Validate a world already read from YAML (a dict) and return a World; raises ValueError naming path and key."""
    r = _Reader(path)
    r.mapping(data, '(top level)')
    name = r.get(data, 'name', 'name')
    if not isinstance(name, str) or not name:
        r.fail('name', f'expected a non-empty string, got {name!r}')
    bounds = r.numbers(data, 'bounds', '', 4)
    if bounds[0] >= bounds[2] or bounds[1] >= bounds[3]:
        r.fail('bounds', f'expected xmin < xmax and ymin < ymax, got {list(bounds)}')
    wall_data = r.mapping(r.get(data, 'wall', 'wall'), 'wall')
    wall = WallSpec(r.number(wall_data, 'thickness', 'wall.', positive=True),
                    r.number(wall_data, 'height', 'wall.', positive=True))
    obstacles_data = r.get(data, 'obstacles', 'obstacles', default=[])
    if obstacles_data is None:
        obstacles_data = []
    if not isinstance(obstacles_data, list):
        r.fail('obstacles', f'expected a list, got {obstacles_data!r}')
    obstacles = []
    for i, item in enumerate(obstacles_data):
        obstacle = _obstacle(r, item, f'obstacles[{i}]')
        if not _inside(bounds, obstacle.x, obstacle.y):
            r.fail(f'obstacles[{i}]', f'centre ({obstacle.x}, {obstacle.y}) is outside bounds {list(bounds)}')
        obstacles.append(obstacle)
    table = _box(r, r.get(data, 'table', 'table'), 'table', name='table')
    if not _inside(bounds, table.x, table.y):
        r.fail('table', f'centre ({table.x}, {table.y}) is outside bounds {list(bounds)}')
    block_data = r.mapping(r.get(data, 'block', 'block'), 'block')
    color = r.numbers(block_data, 'color', 'block.', 3)
    if any(c < 0 or c > 255 or c != int(c) for c in color):
        r.fail('block.color', f'expected 3 integers in [0, 255], got {list(color)}')
    block = BlockSpec(r.number(block_data, 'size', 'block.', positive=True),
                      r.number(block_data, 'mass', 'block.', positive=True), tuple(int(c) for c in color))
    robot_start = _region(r, r.get(data, 'robot_start', 'robot_start'), 'robot_start', bounds)
    block_region = _region(r, r.get(data, 'block_region', 'block_region'), 'block_region', bounds)
    drop_data = r.mapping(r.get(data, 'dropoff', 'dropoff'), 'dropoff')
    dropoff = Dropoff(r.number(drop_data, 'x', 'dropoff.'), r.number(drop_data, 'y', 'dropoff.'),
                      r.number(drop_data, 'tolerance', 'dropoff.', positive=True))
    c, s = math.cos(-table.yaw), math.sin(-table.yaw)
    dx, dy = dropoff.x - table.x, dropoff.y - table.y
    if abs(c * dx - s * dy) > table.size[0] / 2 or abs(s * dx + c * dy) > table.size[1] / 2:
        r.fail('dropoff', f'point ({dropoff.x}, {dropoff.y}) is not on the table top')
    return World(name, bounds, wall, obstacles, table, block, robot_start, block_region, dropoff, str(path))


_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)   # libyaml: a 2000-obstacle world in 0.2 s, not 3 s
PACKAGE = pathlib.Path(__file__).resolve().parents[3]


def resolve_world_path(path):
    """An existing path as given, else the same relative path inside the package (``worlds/scene1.yaml`` works from
    any working directory, e.g. a node started by roslaunch in ~/.ros)."""
    path = pathlib.Path(path).expanduser()
    if not path.is_absolute() and not path.exists() and (PACKAGE / path).exists():
        return PACKAGE / path
    return path


def load_world(path):
    """Read and validate a world file; raises ValueError naming the file and the key that is missing or wrong."""
    path = resolve_world_path(path)
    try:
        data = yaml.load(path.read_text(), Loader=_LOADER)
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f'{path}: cannot read world file: {err}') from err
    return parse_world(data, path)
