# SPDX-License-Identifier: BSD-3-Clause
"""Ray caster against analytic distances (noise off), REP-117 values, the scan plane cut, and the noise model."""
import math

import numpy as np
import pytest

from alandr.sim.lidar import LidarParams, RayCaster, add_range_noise
from alandr.sim.world import Box, Cylinder

TOL = 1e-6
P = LidarParams(noise_std=0.0)
ANGLES = P.angles()


def test_report_scan_geometry():
    assert P.num_ranges == 683 and ANGLES.shape == (683,)
    assert ANGLES[0] == pytest.approx(-1.39626336098, abs=1e-12)
    assert np.allclose(np.diff(ANGLES), 0.00409061554819)
    assert ANGLES[-1] <= P.angle_max


def test_axis_aligned_box_face():
    """Near face at x = 2 (box centre 2.5, 1 m wide): range = 2 / cos(a) where the beam meets the face."""
    caster = RayCaster([Box(2.5, 0.0, 0.0, (1.0, 1.0, 1.0))], [], 0.19, P)
    r = caster.cast(0.0, 0.0, 0.0)
    on_face = np.abs(2.0 * np.tan(ANGLES)) < 0.5 - 1e-9
    assert on_face.sum() > 50
    assert np.allclose(r[on_face], 2.0 / np.cos(ANGLES[on_face]), atol=TOL, rtol=0)
    assert np.all(np.isinf(r[~on_face]) | (r[~on_face] > 2.0))


def test_rotated_box_diamond():
    """A 45-degree box (diamond) with vertices (cx +- h sqrt2, 0): upper near face x - y = cx - h sqrt2."""
    cx, h = 3.0, 0.5
    caster = RayCaster([Box(cx, 0.0, math.pi / 4, (2 * h, 2 * h, 1.0))], [], 0.19, P)
    r = caster.cast(0.0, 0.0, 0.0)
    c = cx - h * math.sqrt(2.0)
    checked = 0
    for i, a in enumerate(ANGLES):
        t = c / (math.cos(a) - math.sin(a)) if a >= 0 else c / (math.cos(a) + math.sin(a))
        if t > 0 and abs(t * math.sin(a)) < h * math.sqrt(2.0) - 1e-9:   # the hit lies on the face (|y| < h sqrt2)
            assert r[i] == pytest.approx(t, abs=TOL), i
            checked += 1
        else:
            assert np.isposinf(r[i]), i
    assert checked > 100


def test_sensor_pose_and_yaw_are_applied():
    """The same face seen from (1, 1) looking along +y: face y = 3 -> range 2 / cos(a)."""
    caster = RayCaster([Box(1.0, 3.5, 0.0, (1.0, 1.0, 1.0))], [], 0.19, P)
    r = caster.cast(1.0, 1.0, math.pi / 2)
    on_face = np.abs(2.0 * np.tan(ANGLES)) < 0.5 - 1e-9
    assert np.allclose(r[on_face], 2.0 / np.cos(ANGLES[on_face]), atol=TOL, rtol=0)


def test_cylinder():
    """Circle of radius R at distance D: a beam at angle a hits at D cos a - sqrt(R^2 - D^2 sin^2 a)."""
    D, R = 2.0, 0.3
    caster = RayCaster([], [Cylinder(D, 0.0, R, 0.8)], 0.19, P)
    r = caster.cast(0.0, 0.0, 0.0)
    hits = np.abs(D * np.sin(ANGLES)) < R - 1e-6
    expected = D * np.cos(ANGLES[hits]) - np.sqrt(R * R - (D * np.sin(ANGLES[hits])) ** 2)
    assert hits.sum() > 10
    assert np.allclose(r[hits], expected, atol=TOL, rtol=0)
    assert np.all(np.isposinf(r[~hits]))
    assert r[np.argmin(np.abs(ANGLES))] == pytest.approx(D - R, abs=1e-3)


def test_table_side_and_scan_plane_cut():
    """A 0.35 m table crosses the 0.19 m plane (seen); a 0.15 m one does not (no return)."""
    table = Box(2.0, 0.0, 0.0, (0.8, 0.6, 0.35), name='table')
    r = RayCaster([table], [], 0.19, P).cast(0.0, 0.0, 0.0)
    on_side = np.abs(1.6 * np.tan(ANGLES)) < 0.3 - 1e-9
    assert np.allclose(r[on_side], 1.6 / np.cos(ANGLES[on_side]), atol=TOL, rtol=0)
    low = Box(2.0, 0.0, 0.0, (0.8, 0.6, 0.15))
    assert np.all(np.isposinf(RayCaster([low], [], 0.19, P).cast(0.0, 0.0, 0.0)))
    overhang = Cylinder(2.0, 0.0, 0.3, 0.5, z=0.25)
    assert np.all(np.isposinf(RayCaster([], [overhang], 0.19, P).cast(0.0, 0.0, 0.0)))


def test_block_seen_only_when_the_plane_is_below_its_top():
    """A 0.05 m block on the floor, its near face 1 m ahead and rotated by 0.2 rad, as a dynamic box."""
    block = Box(1.025, 0.0, 0.0, (0.05, 0.05, 0.05), name='block')
    low = RayCaster([], [], 0.03, P)
    r = low.cast(0.0, 0.0, 0.0, dynamic_boxes=[block])
    on_face = np.abs(1.0 * np.tan(ANGLES)) < 0.025 - 1e-9
    assert on_face.sum() >= 10
    assert np.allclose(r[on_face], 1.0 / np.cos(ANGLES[on_face]), atol=TOL, rtol=0)
    assert np.all(np.isposinf(r[~on_face]) | (r[~on_face] > 1.0))
    high = RayCaster([], [], 0.19, P)
    assert np.all(np.isposinf(high.cast(0.0, 0.0, 0.0, dynamic_boxes=[block])))


def test_no_return_is_positive_infinity_and_too_close_negative():
    """REP-117: nothing within range_max -> +inf; a return closer than range_min -> -inf."""
    far = RayCaster([Box(6.0, 0.0, 0.0, (1.0, 1.0, 1.0))], [], 0.19, P)
    assert np.all(np.isposinf(far.cast(0.0, 0.0, 0.0)))
    empty = RayCaster([], [], 0.19, P)
    assert np.all(np.isposinf(empty.cast(0.0, 0.0, 0.0)))
    near = RayCaster([Box(0.53, 0.0, 0.0, (1.0, 4.0, 1.0))], [], 0.19, P)
    r = near.cast(0.0, 0.0, 0.0)
    assert np.all(np.isneginf(r[np.abs(ANGLES) < 0.5]))


def test_first_hit_wins_and_inside_room_every_beam_returns():
    """Inside a closed room (four wall boxes) every beam returns, and a box in front shadows the wall."""
    walls = [Box(0.0, -2.05, 0.0, (4.2, 0.1, 0.6)), Box(0.0, 2.05, 0.0, (4.2, 0.1, 0.6)),
             Box(-2.05, 0.0, 0.0, (0.1, 4.2, 0.6)), Box(2.05, 0.0, 0.0, (0.1, 4.2, 0.6))]
    caster = RayCaster(walls + [Box(1.0, 0.0, 0.0, (0.2, 0.2, 1.0))], [], 0.19, P)
    r = caster.cast(0.0, 0.0, 0.0)
    assert np.all(np.isfinite(r))
    assert r[np.argmin(np.abs(ANGLES))] == pytest.approx(0.9 / math.cos(ANGLES[np.argmin(np.abs(ANGLES))]), abs=TOL)
    # beam at +60 deg meets the north wall face y = 2 (x = 2 / tan 60 = 1.15 < 2)
    i = int(np.argmin(np.abs(ANGLES - math.pi / 3)))
    assert r[i] == pytest.approx(2.0 / math.sin(ANGLES[i]), abs=TOL)


def test_noise_is_gaussian_seeded_and_keeps_infinities():
    exact = np.full(20000, 2.0)
    exact[:10] = np.inf
    exact[10:20] = -np.inf
    a = add_range_noise(exact, np.random.default_rng(5), 0.01, 0.05, 5.0)
    b = add_range_noise(exact, np.random.default_rng(5), 0.01, 0.05, 5.0)
    assert np.array_equal(a, b)
    assert np.all(np.isposinf(a[:10])) and np.all(np.isneginf(a[10:20]))
    err = a[20:] - 2.0
    assert abs(err.mean()) < 0.0005 and err.std() == pytest.approx(0.01, rel=0.05)
    assert np.array_equal(add_range_noise(exact, np.random.default_rng(5), 0.0, 0.05, 5.0), exact)
