# SPDX-License-Identifier: BSD-3-Clause
"""Everything a recorded run holds (MissionData), its summary figures and its set of PNGs (ROS-free).

Frames: the map, plans and the estimate are in ``map``; ground truth, the block and the start pose in ``world``;
``T_world_map`` (from the bag's tf, identity when SLAM starts at the known start pose) relates the two. Everything is
drawn in the map frame, as rviz shows it with the fixed frame ``map``.

Example (a robot driving 2 m along a straight plan, the block carried 1 m to the drop-off):
    >>> import numpy as np
    >>> t = np.linspace(0, 10, 101)
    >>> truth = np.column_stack([t, 0.2 * t, np.full_like(t, 0.01), np.zeros_like(t)])
    >>> d = MissionData(truth=truth, estimate=truth + [0, 0.02, 0, 0], plans=[(0.0, [(0, 0), (2, 0)])],
    ...                 block=np.array([[0, 1.0, 0, 0], [10, 2.0, 0.05, 0]]))
    >>> s = summarize(d, dropoff=(2.0, 0.0, 0.15))
    >>> round(s['path_length_m'], 3), round(s['tracking']['max_cross_track_m'], 3), round(s['block_error_m'], 3)
    (2.0, 0.01, 0.05)
"""
import dataclasses
import math
import pathlib
from typing import List, Optional, Tuple

import numpy as np

from alandr.figures import draw
from alandr.figures.geometry import (as_track, interpolate, inverse, localisation_errors, path_length,
                                     path_tracking, sample_poses, scan_points, transform_points, transform_track)
from alandr.mapping.map_files import OccupancyMap

IDENTITY = (0.0, 0.0, 0.0)


@dataclasses.dataclass
class Scan:
    """One LaserScan: stamp t (s), beam angles and ranges (laser frame), range limits (m)."""
    t: float
    angles: np.ndarray
    ranges: np.ndarray
    range_min: float
    range_max: float


@dataclasses.dataclass
class MissionData:
    """A run as recorded (see the module docstring for frames); every track an (N, 4) array of t, x, y, yaw."""
    map: Optional[OccupancyMap] = None
    plans: List[Tuple[float, np.ndarray]] = dataclasses.field(default_factory=list)
    truth: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 4)))
    estimate: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 4)))
    estimate_source: str = ''
    block: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 4)))
    start_pose: Optional[Tuple[float, float, float]] = None
    T_world_map: Tuple[float, float, float] = IDENTITY
    laser_in_base: Tuple[float, float, float] = IDENTITY
    last_scan: Optional[Scan] = None
    task_states: List[Tuple[float, str]] = dataclasses.field(default_factory=list)
    collisions: Optional[int] = None
    start_time: float = 0.0
    end_time: float = 0.0

    def __post_init__(self):
        self.truth = as_track(self.truth)
        self.estimate = as_track(self.estimate)
        self.block = as_track(self.block)
        self.plans = [(float(t), np.asarray(p, dtype=float).reshape(-1, 2)) for t, p in self.plans]

    @property
    def T_map_world(self):
        return inverse(self.T_world_map)

    def truth_in_map(self):
        return transform_track(self.T_map_world, self.truth)

    def block_in_map(self):
        return transform_track(self.T_map_world, self.block)

    def scan_pose(self):
        """base_link in map at the last scan's stamp: the estimate there (else the latest estimate before it)."""
        if self.last_scan is None or len(self.estimate) == 0:
            return None
        p = interpolate(self.estimate, [self.last_scan.t])[0]
        if not np.isfinite(p[0]):
            before = self.estimate[self.estimate[:, 0] <= self.last_scan.t]
            p = (before if len(before) else self.estimate)[-1, 1:4]
        return tuple(float(v) for v in p)


def _circle(x, y, r, n=32):
    a = np.linspace(0.0, 2.0 * math.pi, n + 1)
    return np.column_stack([x + r * np.cos(a), y + r * np.sin(a)])


def world_outlines(world, T_map_world=IDENTITY):
    """Closed polygons (map frame) of the room's inner wall faces and of every obstacle (not the table)."""
    from alandr.sim.world import Box, Cylinder
    x0, y0, x1, y1 = world.bounds
    polys = [np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)], dtype=float)]
    for o in world.obstacles:
        if isinstance(o, Box):
            c = o.corners()
            polys.append(np.array(c + c[:1], dtype=float))
        elif isinstance(o, Cylinder):
            polys.append(_circle(o.x, o.y, o.radius))
    return [transform_points(T_map_world, p) for p in polys]


def table_outline(world, T_map_world=IDENTITY):
    c = world.table.corners()
    return transform_points(T_map_world, np.array(c + c[:1], dtype=float))


def dropoff_in_map(world, T_map_world=IDENTITY):
    p = transform_points(T_map_world, [(world.dropoff.x, world.dropoff.y)])[0]
    return (float(p[0]), float(p[1]), world.dropoff.tolerance)


def state_durations(states, idle=('Idle',)):
    """Seconds spent in each task state from [(t, state)] (as /task/state publishes them; a state entered again
    adds up), and the time from the first state not in idle to the last state (the end: Done or Failed: ...).

    >>> state_durations([(1, 'Idle'), (2, 'Initialise'), (5, 'Travel'), (9, 'Grasp'), (10, 'Travel'), (12, 'Done')])
    ({'Initialise': 3.0, 'Travel': 6.0, 'Grasp': 1.0}, 10.0)
    """
    active = [(float(t), s) for t, s in states if s not in idle]
    durations = {}
    for (t0, s), (t1, _) in zip(active[:-1], active[1:]):
        durations[s] = durations.get(s, 0.0) + (t1 - t0)
    return durations, (active[-1][0] - active[0][0]) if active else 0.0


def summarize(data, dropoff=None, min_speed=0.02):
    """Figures of a run: ``duration_s``, ``path_length_m`` (ground truth), ``localisation`` (estimate vs ground
    truth, geometry.localisation_errors without the arrays), ``tracking`` (driven path = ground truth in map
    against the plans: ``mean_cross_track_m``, ``max_cross_track_m``, ``samples``, ``plans``), ``block_start`` and
    ``block_end`` (x, y in world), ``block_error_m`` (final block to the drop-off point, world; dropoff = (x, y,
    tolerance) in world), ``within_tolerance``, ``start_pose``, ``final_state``, ``collisions``,
    ``state_durations`` and ``task_elapsed_s`` (from /task/state, see state_durations)."""
    truth_map = data.truth_in_map()
    loc = localisation_errors(data.estimate, truth_map)
    trk = path_tracking(truth_map, data.plans, min_speed)
    out = {'duration_s': float(data.end_time - data.start_time),
           'path_length_m': path_length(data.truth),
           'estimate_source': data.estimate_source,
           'localisation': {k: v for k, v in loc.items() if not isinstance(v, np.ndarray)},
           'tracking': {k: v for k, v in trk.items() if not isinstance(v, np.ndarray)},
           'start_pose': list(data.start_pose) if data.start_pose is not None else None,
           'final_state': data.task_states[-1][1] if data.task_states else None,
           'collisions': data.collisions}
    out['state_durations'], out['task_elapsed_s'] = state_durations(data.task_states)
    if len(data.block):
        out['block_start'] = [float(v) for v in data.block[0, 1:4]]
        out['block_end'] = [float(v) for v in data.block[-1, 1:4]]
        if dropoff is not None:
            err = math.hypot(data.block[-1, 1] - dropoff[0], data.block[-1, 2] - dropoff[1])
            out['block_error_m'] = err
            out['within_tolerance'] = bool(err <= dropoff[2])
    return out


def render(data, out_dir, world=None, footprint=None, block_colour=(0, 200, 0), footprint_every_m=1.0,
           footprint_every_s=20.0):
    """Write the PNGs of a run into out_dir and return (list of paths, summary dict).

    mission.png: map, plans, driven paths, footprints, block, drop-off, table; scan.png: the last scan on the map at
    the estimated pose; localisation.png: estimate vs ground truth over time; tracking.png: the driven path against
    the plans over time; map.png: the last map alone. Images without data (no map, no scan, no estimate) are
    skipped. world (alandr.sim.world.World) gives the drop-off, the table, the block size and the outlines;
    footprint is [x_min, y_min, x_max, y_max] in base_link.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    T = data.T_map_world
    dropoff_map = dropoff_in_map(world, T) if world is not None else None
    dropoff_world = (world.dropoff.x, world.dropoff.y, world.dropoff.tolerance) if world is not None else None
    outlines = world_outlines(world, T) if world is not None else []
    table = table_outline(world, T) if world is not None else None
    block_size = world.block.size if world is not None else 0.05
    if world is not None:
        block_colour = world.block.color
    summary = summarize(data, dropoff_world)
    truth_map = data.truth_in_map()
    files = []
    view = None
    if data.map is not None:
        view = data.map.known_extent()
    elif world is not None:
        x0, y0, x1, y1 = world.bounds
        view = (x0 - 0.3, x1 + 0.3, y0 - 0.3, y1 + 0.3)
    driven = data.estimate if len(data.estimate) else truth_map
    poses = sample_poses(driven, footprint_every_m, footprint_every_s) if len(driven) and footprint else []
    start = None
    if data.start_pose is not None:
        start = transform_points(T, [data.start_pose[:2]])[0]
    files.append(draw.draw_mission(out / 'mission.png', data.map, data.plans, truth_map, data.estimate, poses,
                                   footprint, data.block_in_map(), block_size, block_colour, dropoff_map, table,
                                   outlines, start, view,
                                   title=f"{summary['final_state'] or 'run'}: {summary['duration_s']:.0f} s, "
                                         f"{summary['path_length_m']:.1f} m driven, {len(data.plans)} plans"))
    pose = data.scan_pose()
    if data.last_scan is not None and pose is not None:
        s = data.last_scan
        pts = scan_points(pose, data.laser_in_base, s.angles, s.ranges, s.range_min, s.range_max)
        files.append(draw.draw_scan(out / 'scan.png', data.map, pts, pose, footprint, outlines, view,
                                    title=f'last scan (t = {s.t:.1f} s) on the map at the estimated pose'))
    if len(data.estimate) and len(data.truth):
        loc = localisation_errors(data.estimate, truth_map)
        files.append(draw.draw_localisation_errors(out / 'localisation.png', loc,
                                                   title=f'{data.estimate_source or "estimate"} vs ground truth'))
    if len(data.truth) and data.plans:
        files.append(draw.draw_tracking(out / 'tracking.png', path_tracking(truth_map, data.plans)))
    if data.map is not None:
        files.append(draw.draw_map(out / 'map.png', data.map, title='last /map'))
    return files, summary


def laser_pose_from_robot(robot):
    """(x, y, yaw) of the laser in base_link from alandr.robot.RobotGeometry.laser_pose [x, y, z, yaw]."""
    lp = robot.laser_pose
    return (lp[0], lp[1], lp[3])
