# SPDX-License-Identifier: BSD-3-Clause
"""Polyline geometry shared by the planner and the path followers: length, resampling, projection.

A path is an (N, 2) float array of (x, y) points in metres.
"""
import math

import numpy as np


def as_path(points):
    """(N, 2) float array from any sequence of (x, y); raises ValueError for the wrong shape or non-finite values."""
    path = np.asarray(points, dtype=np.float64)
    if path.ndim != 2 or path.shape[1] != 2 or len(path) == 0:
        raise ValueError(f'a path must be a non-empty (N, 2) array of x, y, got shape {path.shape}')
    if not np.isfinite(path).all():
        raise ValueError('a path must contain only finite coordinates')
    return path


def path_length(points):
    """Sum of segment lengths (m).

    >>> path_length([(0, 0), (3, 4), (3, 5)])
    6.0
    """
    path = as_path(points)
    return float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0


def point_at(path, cumulative, arc):
    """The point at arc length `arc` (clamped) of an (N >= 2, 2) path whose cumulative_length is `cumulative`.

    >>> p = as_path([(0, 0), (1, 0), (1, 1)])
    >>> point_at(p, cumulative_length(p), 1.5).tolist(), point_at(p, cumulative_length(p), 9.0).tolist()
    ([1.0, 0.5], [1.0, 1.0])
    """
    i = int(min(max(0, cumulative.searchsorted(arc, side='right') - 1), len(path) - 2))
    seg = cumulative[i + 1] - cumulative[i]
    t = 0.0 if seg <= 0.0 else min(1.0, max(0.0, (arc - cumulative[i]) / seg))
    return path[i] + t * (path[i + 1] - path[i])


def resample(points, spacing):
    """Insert evenly spaced points on each segment so no two consecutive points are more than `spacing` apart.

    Every input vertex is kept (corners stay exact); consecutive duplicates are dropped.

    >>> resample([(0, 0), (1, 0)], 0.25).tolist()
    [[0.0, 0.0], [0.25, 0.0], [0.5, 0.0], [0.75, 0.0], [1.0, 0.0]]
    """
    if not spacing > 0.0:
        raise ValueError(f'resampling spacing must be > 0, got {spacing!r}')
    path = as_path(points)
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        length = math.hypot(*(b - a))
        if length < 1e-12:
            continue
        n = int(math.ceil(length / spacing - 1e-9))
        for k in range(1, n + 1):
            out.append(a + (b - a) * (k / n))
    return np.array(out)


def project(points, p, first_segment=0, last_segment=None):
    """Closest point of the polyline to p, searching segments first_segment..last_segment (inclusive).

    Returns (distance, closest (x, y), segment index, arc length from the start to the closest point,
    tangent angle of that segment in radians).

    >>> d, q, i, s, a = project([(0, 0), (2, 0), (2, 2)], (1.0, 0.5))
    >>> round(d, 6), q.tolist(), i, round(s, 6), round(a, 6)
    (0.5, [1.0, 0.0], 0, 1.0, 0.0)
    """
    path = as_path(points)
    p = np.asarray(p, dtype=np.float64)
    if len(path) == 1:
        return float(np.hypot(*(p - path[0]))), path[0].copy(), 0, 0.0, 0.0
    seg = np.diff(path, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    last = len(seg) - 1 if last_segment is None else min(last_segment, len(seg) - 1)
    first = max(0, min(first_segment, last))
    a = path[first:last + 1]
    d = seg[first:last + 1]
    ll = np.maximum(seg_len[first:last + 1] ** 2, 1e-24)
    t = np.clip(((p - a) * d).sum(axis=1) / ll, 0.0, 1.0)
    q = a + d * t[:, None]
    dist = np.hypot(q[:, 0] - p[0], q[:, 1] - p[1])
    k = int(np.argmin(dist))
    i = first + k
    arc = cum[i] + t[k] * seg_len[i]
    tangent = math.atan2(seg[i, 1], seg[i, 0])
    return float(dist[k]), q[k], i, float(arc), tangent


def distance_to_polyline(points, p):
    """Distance (m) from p to the nearest point of the whole polyline (the tracking log's position error)."""
    return project(points, p)[0]


def cumulative_length(points):
    """Arc length (m) from the first point to each point."""
    path = as_path(points)
    if len(path) == 1:
        return np.zeros(1)
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])


def wrap_angle(a):
    """Angle wrapped to [-pi, pi).

    >>> round(wrap_angle(3 * math.pi / 2), 6)
    -1.570796
    """
    return (a + math.pi) % (2.0 * math.pi) - math.pi
