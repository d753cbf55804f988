# SPDX-License-Identifier: BSD-3-Clause
"""alandr.figures.geometry: poses, interpolation, footprints, scans on the map, localisation and tracking errors."""
import doctest
import math

import numpy as np
import pytest

from alandr.figures import geometry
from alandr.figures.geometry import (compose, footprint_polygon, interpolate, inverse, localisation_errors,
                                     path_tracking, sample_poses, scan_points, transform_track)
from alandr.robot import load_robot


def test_doctests():
    assert doctest.testmod(geometry).failed == 0


def test_compose_inverse_random_round_trips():
    rng = np.random.default_rng(7)
    for _ in range(200):
        a = tuple(rng.uniform([-5, -5, -math.pi], [5, 5, math.pi]))
        b = tuple(rng.uniform([-5, -5, -math.pi], [5, 5, math.pi]))
        c = compose(inverse(a), compose(a, b))
        assert c[0] == pytest.approx(b[0], abs=1e-9) and c[1] == pytest.approx(b[1], abs=1e-9)
        assert math.cos(c[2] - b[2]) == pytest.approx(1.0, abs=1e-12)


def test_interpolation_crosses_pi_the_short_way():
    track = [(0.0, 0.0, 0.0, math.pi - 0.1), (1.0, 1.0, 2.0, -math.pi + 0.1)]
    p = interpolate(track, [0.25, 0.5])
    assert p[0, :2] == pytest.approx([0.25, 0.5])
    assert abs(geometry.wrap(p[1, 2] - math.pi)) == pytest.approx(0.0, abs=1e-12)


def test_footprint_of_the_robot_yaml_at_a_pose():
    fp = load_robot().footprint
    poly = footprint_polygon((1.0, 2.0, math.pi / 2), fp)
    assert len(poly) == 5 and np.allclose(poly[0], poly[-1])
    # robot facing +y: x_max (front) lies at y = 2 + x_max, y_max (left) at x = 1 - y_max
    assert poly[:, 1].max() == pytest.approx(2.0 + fp[2])
    assert poly[:, 0].min() == pytest.approx(1.0 - fp[3])


def test_scan_of_a_square_room_lands_on_its_walls():
    """A robot at (0.3, -0.2, yaw 0.4) in a 4 m x 4 m room centred on the origin: every exact range (ray cast here)
    put back through the pose and the laser offset lies on a wall within 1e-9 m."""
    pose, laser = (0.3, -0.2, 0.4), (0.2, 0.0, 0.0)
    lx, ly, lyaw = compose(pose, laser)
    angles = np.linspace(-1.39626336098, 1.39626336098, 683)
    ranges = []
    for a in angles:
        dx, dy = math.cos(lyaw + a), math.sin(lyaw + a)
        t = min(((2.0 if d > 0 else -2.0) - o) / d for o, d in ((lx, dx), (ly, dy)) if abs(d) > 1e-12)
        ranges.append(t)
    ranges = np.array(ranges)
    ranges[10] = np.inf     # no return
    ranges[11] = np.nan
    ranges[12] = 0.01       # below range_min
    pts = scan_points(pose, laser, angles, ranges, 0.05, 5.0)
    assert len(pts) == 683 - 3
    on_wall = np.minimum(np.abs(np.abs(pts[:, 0]) - 2.0), np.abs(np.abs(pts[:, 1]) - 2.0))
    assert on_wall.max() < 1e-9


def test_scan_with_mismatched_lengths_is_refused():
    with pytest.raises(ValueError, match='683 ranges but 682 angles'):
        scan_points((0, 0, 0), (0, 0, 0), np.zeros(682), np.ones(683), 0.05, 5.0)


def test_localisation_error_of_a_known_offset():
    t = np.linspace(0.0, 20.0, 401)
    truth = np.column_stack([t, np.cos(t / 3), np.sin(t / 3), t / 3 + math.pi / 2])
    est = truth.copy()
    est[:, 1] += 0.03 * np.sin(t)          # up to 3 cm off along x
    est[:, 3] += math.radians(1.0)         # 1 deg off
    e = localisation_errors(est[::5], truth)  # the estimate at a lower rate, interpolated
    assert e['max_position_m'] == pytest.approx(0.03, abs=2e-3)
    assert e['max_heading_rad'] == pytest.approx(math.radians(1.0), abs=2e-4)
    assert e['samples'] == len(t)


def test_localisation_error_ignores_times_outside_the_estimate():
    truth = [(t, 0.0, 0.0, 0.0) for t in range(10)]
    e = localisation_errors([(3.0, 0.0, 0.1, 0.0), (5.0, 0.0, 0.1, 0.0)], truth)
    assert e['t'].tolist() == [3.0, 4.0, 5.0]
    assert e['mean_position_m'] == pytest.approx(0.1)


def test_path_tracking_follows_the_latest_plan_and_skips_standing_still():
    """Drive along y = 0.05 for 10 s (plan 1: the x axis), stand still 5 s, then drive up x = 2.1 (plan 2: x = 2)."""
    rows = [(0.1 * i, 0.02 * i, 0.05, 0.0) for i in range(101)]
    rows += [(10.0 + 0.1 * i, 2.0, 0.05, math.pi / 2) for i in range(1, 51)]
    rows += [(15.0 + 0.1 * i, 2.1, 0.05 + 0.02 * i, math.pi / 2 + 0.1) for i in range(1, 101)]
    plans = [(0.0, [(0, 0), (2, 0)]), (14.0, [(2, 0), (2, 3)])]
    r = path_tracking(rows, plans)
    first, second = r['t'] < 10.05, r['t'] > 15.05
    assert np.allclose(r['cross_track'][first], 0.05)
    assert np.allclose(r['cross_track'][second], 0.1)
    assert not np.any((r['t'] > 10.15) & (r['t'] < 14.95)), 'samples while standing still must be skipped'
    assert np.allclose(r['heading'][second], 0.1)
    assert r['max_cross_track_m'] == pytest.approx(0.1)
    assert r['plans'] == 2
    assert set(r['plan'][first]) == {0} and set(r['plan'][second]) == {1}


def test_path_tracking_without_plans_is_empty():
    r = path_tracking([(0, 0, 0, 0), (1, 1, 0, 0)], [])
    assert r['samples'] == 0 and r['max_cross_track_m'] == 0.0


def test_sample_poses_every_metre_keeps_first_and_last():
    track = [(float(i), 0.1 * i, 0.0, 0.0) for i in range(56)]   # 5.5 m
    s = sample_poses(track, every_m=1.0)
    assert s[0, 0] == 0.0 and s[-1, 0] == 55.0
    assert np.allclose(np.diff(s[:-1, 1]), 1.0)
    timed = sample_poses([(float(i), 0.0, 0.0, 0.0) for i in range(100)], every_m=1.0, every_s=30.0)
    assert timed[:, 0].tolist() == [0.0, 30.0, 60.0, 90.0, 99.0]


def test_transform_track_into_a_rotated_frame():
    T = (1.0, 0.0, math.pi / 2)
    out = transform_track(T, [(0.0, 1.0, 0.0, 0.0)])
    assert out[0, 1:3] == pytest.approx([1.0, 1.0])
    assert out[0, 3] == pytest.approx(math.pi / 2)


def test_bad_track_shape_is_refused():
    with pytest.raises(ValueError, match=r'\(N, 4\)'):
        geometry.as_track([(0, 1, 2)])
