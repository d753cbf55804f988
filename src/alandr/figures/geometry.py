# SPDX-License-Identifier: BSD-3-Clause
"""2-D geometry of a recorded run (ROS-free): poses, tracks, footprints, scans and error measures.

A pose is (x, y, yaw) in metres and radians; ``T_a_b`` is the pose of frame b in frame a, so
``compose(T_a_b, T_b_c) = T_a_c``. A track is an (N, 4) array of rows (t, x, y, yaw), t in seconds, sorted by t.

Example: the laser 0.2 m ahead of a robot at (1, 2) facing +y sees a return 1 m straight ahead at (1, 3.2).
    >>> pts = scan_points((1.0, 2.0, math.pi / 2), (0.2, 0.0, 0.0), [0.0], [1.0], 0.05, 5.0)
    >>> np.round(pts, 6).tolist()
    [[1.0, 3.2]]
"""
import math

import numpy as np

from alandr.planning.polyline import project


def wrap(a):
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def yaw_from_quaternion(q):
    """Yaw (rad) of a unit quaternion with fields x, y, z, w (a geometry_msgs/Quaternion): its rotation about z.

    >>> from types import SimpleNamespace
    >>> round(yaw_from_quaternion(SimpleNamespace(x=0.0, y=0.0, z=math.sin(0.35), w=math.cos(0.35))), 6)
    0.7
    """
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def compose(a, b):
    """T_a_c from T_a_b = a and T_b_c = b.

    >>> [round(v, 6) for v in compose((1.0, 0.0, math.pi / 2), (1.0, 0.0, 0.0))]
    [1.0, 1.0, 1.570796]
    """
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], float(wrap(a[2] + b[2])))


def inverse(a):
    """T_b_a from T_a_b.

    >>> [round(v, 6) + 0.0 for v in compose((1.0, 2.0, 0.5), inverse((1.0, 2.0, 0.5)))]
    [0.0, 0.0, 0.0]
    """
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], float(wrap(-a[2])))


def transform_points(T, points):
    """Points (N, 2) given in frame b, expressed in frame a (T = T_a_b)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    c, s = math.cos(T[2]), math.sin(T[2])
    return np.column_stack([T[0] + c * p[:, 0] - s * p[:, 1], T[1] + s * p[:, 0] + c * p[:, 1]])


def transform_track(T, track):
    """A track (t, x, y, yaw) of poses in frame b, expressed in frame a (T = T_a_b)."""
    tr = as_track(track)
    out = tr.copy()
    out[:, 1:3] = transform_points(T, tr[:, 1:3])
    out[:, 3] = wrap(tr[:, 3] + T[2])
    return out


def as_track(track):
    """(N, 4) float array sorted by time; ValueError for another shape or non-finite values."""
    tr = np.asarray(track, dtype=float)
    if tr.size == 0:
        return np.zeros((0, 4))
    if tr.ndim != 2 or tr.shape[1] != 4:
        raise ValueError(f'a track must be an (N, 4) array of t, x, y, yaw, got shape {tr.shape}')
    if not np.isfinite(tr).all():
        raise ValueError('a track must contain only finite values')
    return tr[np.argsort(tr[:, 0], kind='stable')]


def interpolate(track, times):
    """Poses (len(times), 3) linearly interpolated in time (yaw along the shorter way); NaN outside the track's time
    span (no extrapolation).

    >>> interpolate([(0, 0, 0, 3.0), (1, 1, 0, -3.0)], [0.5, 2.0]).round(4).tolist()
    [[0.5, 0.0, -3.1416], [nan, nan, nan]]
    """
    tr = as_track(track)
    times = np.asarray(times, dtype=float).reshape(-1)
    out = np.full((len(times), 3), np.nan)
    if len(tr) == 0:
        return out
    inside = (times >= tr[0, 0]) & (times <= tr[-1, 0])
    t = times[inside]
    yaw = np.unwrap(tr[:, 3])
    out[inside, 0] = np.interp(t, tr[:, 0], tr[:, 1])
    out[inside, 1] = np.interp(t, tr[:, 0], tr[:, 2])
    out[inside, 2] = wrap(np.interp(t, tr[:, 0], yaw))
    return out


def path_length(track):
    """Length (m) of a track's x, y polyline."""
    tr = as_track(track)
    return float(np.hypot(*np.diff(tr[:, 1:3], axis=0).T).sum()) if len(tr) > 1 else 0.0


def footprint_polygon(pose, footprint):
    """The footprint rectangle [x_min, y_min, x_max, y_max] (base_link) placed at pose: a closed (5, 2) polygon.

    >>> footprint_polygon((0, 0, math.pi), (-1, -0.5, 2, 0.5)).round(6).tolist()[:2]
    [[1.0, 0.5], [-2.0, 0.5]]
    """
    x0, y0, x1, y1 = footprint
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
    return transform_points(pose, corners)


def sample_poses(track, every_m=1.0, every_s=None):
    """Rows of the track (t, x, y, yaw) at intervals: the first, then each one after every_m of travel (or, when
    every_s is given, also every_s seconds), and the last.

    >>> sample_poses([(0, 0, 0, 0), (1, 0.6, 0, 0), (2, 1.2, 0, 0), (3, 1.3, 0, 0)], every_m=1.0)[:, 0].tolist()
    [0.0, 2.0, 3.0]
    """
    tr = as_track(track)
    if len(tr) == 0:
        return tr
    keep = [0]
    dist = 0.0
    last_t = tr[0, 0]
    for i in range(1, len(tr)):
        dist += math.hypot(tr[i, 1] - tr[i - 1, 1], tr[i, 2] - tr[i - 1, 2])
        if dist >= every_m or (every_s is not None and tr[i, 0] - last_t >= every_s):
            keep.append(i)
            dist, last_t = 0.0, tr[i, 0]
    if keep[-1] != len(tr) - 1:
        keep.append(len(tr) - 1)
    return tr[keep]


def scan_points(base_pose, laser_in_base, angles, ranges, range_min, range_max):
    """End points (K, 2) of the valid returns (finite, range_min <= r < range_max) in the frame of base_pose."""
    a = np.asarray(angles, dtype=float)
    r = np.asarray(ranges, dtype=float)
    if a.shape != r.shape:
        raise ValueError(f'scan has {r.size} ranges but {a.size} angles')
    ok = np.isfinite(r) & (r >= range_min) & (r < range_max)
    local = np.column_stack([r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])])
    return transform_points(compose(base_pose, laser_in_base), local)


def localisation_errors(estimate, truth):
    """Error of an estimated track against the true one at the true track's times within the estimate's span.

    Returns a dict of arrays: ``t``, ``position`` (m), ``heading`` (rad, estimate - truth, wrapped), and the
    summary ``mean_position_m``, ``max_position_m``, ``rmse_position_m``, ``max_heading_rad`` (0 with no overlap).
    Both tracks must be in the same frame.
    """
    tr = as_track(truth)
    est = interpolate(estimate, tr[:, 0]) if len(tr) else np.zeros((0, 3))
    ok = np.isfinite(est[:, 0])
    t = tr[ok, 0]
    pos = np.hypot(est[ok, 0] - tr[ok, 1], est[ok, 1] - tr[ok, 2])
    head = wrap(est[ok, 2] - tr[ok, 3])
    n = len(t)
    return {'t': t, 'position': pos, 'heading': head, 'samples': n,
            'mean_position_m': float(pos.mean()) if n else 0.0,
            'max_position_m': float(pos.max()) if n else 0.0,
            'rmse_position_m': float(math.sqrt(np.mean(pos ** 2))) if n else 0.0,
            'max_heading_rad': float(np.abs(head).max()) if n else 0.0}


def path_tracking(track, plans, min_speed=0.02):
    """Cross-track and heading errors of a driven track against the plans it followed.

    plans: [(t_received, (K, 2) points)], same frame as the track. Each sample of the track from the first plan on is
    compared with the latest plan received at or before it, while the robot moves (speed over the neighbouring
    samples >= min_speed m/s; a robot turning in place, docking slowly or standing at an arm goal says nothing about
    path following). Returns a dict of arrays: ``t``, ``actual`` (x, y, yaw), ``desired`` (closest plan point
    x, y), ``cross_track`` (m, distance to the plan polyline), ``heading`` (rad, yaw - tangent of the closest
    segment), ``plan`` (index into plans); and ``mean_cross_track_m``, ``max_cross_track_m``, ``samples``,
    ``plans``.

    >>> r = path_tracking([(0, 0, 0.1, 0), (1, 1, 0.1, 0), (2, 2, 0.3, 0)], [(0.0, [(0, 0), (3, 0)])])
    >>> r['cross_track'].round(3).tolist(), round(r['max_cross_track_m'], 3)
    ([0.1, 0.1, 0.3], 0.3)
    """
    tr = as_track(track)
    plans = sorted([(float(t), np.asarray(p, dtype=float).reshape(-1, 2)) for t, p in plans if len(p) > 0],
                   key=lambda tp: tp[0])
    empty = {'t': np.zeros(0), 'actual': np.zeros((0, 3)), 'desired': np.zeros((0, 2)),
             'cross_track': np.zeros(0), 'heading': np.zeros(0), 'plan': np.zeros(0, int),
             'mean_cross_track_m': 0.0, 'max_cross_track_m': 0.0, 'samples': 0, 'plans': len(plans)}
    if len(tr) < 2 or not plans:
        return empty
    dt = np.gradient(tr[:, 0])
    speed = np.hypot(np.gradient(tr[:, 1]), np.gradient(tr[:, 2])) / np.maximum(dt, 1e-9)
    plan_times = np.array([t for t, _ in plans])
    idx = np.searchsorted(plan_times, tr[:, 0], side='right') - 1
    rows = np.nonzero((idx >= 0) & (speed >= min_speed))[0]
    if len(rows) == 0:
        return empty
    desired, cross, heading = [], [], []
    for i in rows:
        d, q, _, _, tangent = project(plans[idx[i]][1], tr[i, 1:3])
        desired.append(q)
        cross.append(d)
        heading.append(float(wrap(tr[i, 3] - tangent)) if len(plans[idx[i]][1]) > 1 else 0.0)
    cross = np.array(cross)
    return {'t': tr[rows, 0], 'actual': tr[rows, 1:4], 'desired': np.array(desired), 'cross_track': cross,
            'heading': np.array(heading), 'plan': idx[rows], 'mean_cross_track_m': float(cross.mean()),
            'max_cross_track_m': float(cross.max()), 'samples': int(len(rows)), 'plans': len(plans)}
