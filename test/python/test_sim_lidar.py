# SPDX-License-Identifier: BSD-3-Clause
"""Ray caster against analytic distances (noise off), REP-117 values, the scan plane cut, and the noise model."""
import math
import pathlib

import numpy as np
import pytest

from alandr.sim.lidar import LidarParams, RayCaster, UniformGrid, add_range_noise
from alandr.sim.world import Box, Cylinder

TOP = pathlib.Path(__file__).resolve().parents[2]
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


# ------------------------------------------------------------------------------------------------ broad phase
def _random_poses(world, count, seed):
    x0, y0, x1, y1 = world.bounds
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(x0 - 1.0, x1 + 1.0, count), rng.uniform(y0 - 1.0, y1 + 1.0, count),
                            rng.uniform(-math.pi, math.pi, count)])


def _assert_broad_phase_equals_brute_force(world, poses):
    fast = RayCaster.for_world(world, 0.19, P, broad_phase=True)
    brute = RayCaster.for_world(world, 0.19, P, broad_phase=False)
    returns = 0
    for x, y, yaw in poses:
        block = [Box(x + 0.6 * math.cos(yaw), y + 0.6 * math.sin(yaw), yaw, (0.05, 0.05, 0.25), name='block')]
        a, b = fast.cast(x, y, yaw, block), brute.cast(x, y, yaw, block)
        assert np.array_equal(a, b), (x, y, yaw, np.flatnonzero(a != b))    # to the bit, +-inf included
        returns += int(np.isfinite(a).sum())
    assert returns > 0.2 * len(poses) * P.num_ranges    # the poses see things


def test_broad_phase_gives_the_brute_force_ranges_to_the_bit_on_scene1():
    from alandr.sim.world import load_world
    world = load_world(TOP / 'worlds' / 'scene1.yaml')
    _assert_broad_phase_equals_brute_force(world, _random_poses(world, 300, 1))


def test_broad_phase_gives_the_brute_force_ranges_to_the_bit_on_a_generated_world(tmp_path):
    from alandr.sim.world import load_world
    from alandr.tools import make_world
    path = tmp_path / 'big.yaml'
    make_world.main(['--size', '100', '--obstacles', '2000', '--seed', '1', '--out', str(path)])
    world = load_world(path)
    poses = _random_poses(world, 200, 2)
    # and poses near obstacles, walls and corners, where most beams return
    near = np.array([(o.x + 0.6, o.y, 2.0) for o in world.obstacles[:100]] + [(-49.8, -49.8, 0.8), (49.7, 0.0, 3.0)])
    _assert_broad_phase_equals_brute_force(world, np.vstack([poses, near]))


def test_broad_phase_is_chosen_for_large_worlds_only():
    from alandr.sim.world import load_world
    assert not RayCaster.for_world(load_world(TOP / 'worlds' / 'scene1.yaml'), 0.19).broad_phase
    many = [Cylinder(x, y, 0.1, 1.0) for x in range(0, 40, 2) for y in range(0, 20, 2)]
    assert RayCaster([], many, 0.19).broad_phase
    assert not RayCaster([], many[:50], 0.19).broad_phase    # few: brute force is cheaper


def test_uniform_grid_returns_every_item_that_meets_the_query_and_none_far_from_it():
    rng = np.random.default_rng(4)
    lo = rng.uniform(-50.0, 50.0, (3000, 2))
    hi = lo + rng.uniform(0.0, 3.0, (3000, 2))
    grid = UniformGrid(lo, hi, 1.0)
    for _ in range(200):
        qx, qy = rng.uniform(-55.0, 55.0, 2)
        half = rng.uniform(0.0, 6.0)
        found = grid.query(qx - half, qy - half, qx + half, qy + half)
        meets = np.flatnonzero((lo[:, 0] <= qx + half) & (hi[:, 0] >= qx - half) & (lo[:, 1] <= qy + half)
                               & (hi[:, 1] >= qy - half))
        assert set(meets) <= set(found.tolist())
        assert np.array_equal(found, np.unique(found))
        # nothing whose box is more than one cell (1 m) from the query square
        gap = np.maximum(np.maximum(lo - [qx + half, qy + half], [qx - half, qy - half] - hi), 0.0).max(axis=1)
        assert np.all(gap[found] <= 1.0 + 1e-9)
