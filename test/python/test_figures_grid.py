# SPDX-License-Identifier: BSD-3-Clause
"""alandr.figures.grid (map agreement, the map picture) on alandr.mapping.map_files.OccupancyMap: trinary values,
map_server round trip, alignment."""
import doctest

import numpy as np
import pytest

from alandr.figures import grid
from alandr.figures.grid import compare_maps, map_image
from alandr.mapping.map_files import OccupancyMap, load_map, save_map


def room(width=40, height=30, origin=(-1.0, -0.75), res=0.05):
    """A walled room: border occupied, inside free, a 4 x 4 block of unknown cells in the middle."""
    data = np.zeros((height, width), dtype=np.int16)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    data[13:17, 18:22] = -1
    return OccupancyMap(data, res, origin)


def test_doctests():
    assert doctest.testmod(grid).failed == 0


def test_trinary_thresholds_like_map_saver():
    m = OccupancyMap(np.array([[-1, 0, 25, 26, 64, 65, 100]]), 0.05, (0, 0))
    assert m.trinary().tolist() == [[-1, 0, 0, -1, -1, 100, 100]]


def test_map_image_is_north_up():
    m = OccupancyMap(np.array([[100, 0], [-1, 0]]), 0.1, (0, 0))  # row 0 = lowest y
    assert map_image(m).tolist() == [[205, 254], [0, 254]]


def test_map_server_round_trip(tmp_path):
    m = room()
    pgm, yml = save_map(m, tmp_path / 'room')
    assert pgm.read_bytes().startswith(b'P5\n')
    text = yml.read_text()
    for line in ('image: room.pgm', 'resolution: 0.05', 'origin: [-1.000000, -0.750000, 0.000000]', 'negate: 0',
                 'occupied_thresh: 0.65', 'free_thresh: 0.196', 'mode: trinary'):
        assert line in text, text
    back = load_map(yml)
    assert back.resolution == pytest.approx(0.05)
    assert back.origin == pytest.approx((-1.0, -0.75, 0.0))
    assert np.array_equal(back.data, m.trinary())


def test_load_refuses_bad_files(tmp_path):
    (tmp_path / 'a.yaml').write_text('image: a.pgm\nresolution: 0.05\n')
    with pytest.raises(ValueError, match='origin'):
        load_map(tmp_path / 'a.yaml')
    (tmp_path / 'b.yaml').write_text('image: b.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n'
                                     'occupied_thresh: 0.65\nfree_thresh: 0.196\n')
    (tmp_path / 'b.pgm').write_bytes(b'P5\n4 4\n255\n' + bytes(10))
    with pytest.raises(ValueError, match='truncated pixel data: expected 16 bytes, got 10'):
        load_map(tmp_path / 'b.yaml')
    with pytest.raises(ValueError, match='resolution'):
        OccupancyMap(np.zeros((2, 2), dtype=np.int8), -1.0, (0, 0))


def test_identical_maps_agree_fully():
    c = compare_maps(room(), room())
    assert c['agreement'] == 1.0
    assert c['reference_known_in_other'] == 1.0
    assert c['known_both'] == 40 * 30 - 16


def test_shifted_grid_compares_cells_at_the_same_place():
    """The same room in a grid grown by 10 cells to the west and 4 to the south (as SLAM's map grows)."""
    a = room()
    big = np.full((a.height + 4, a.width + 10), -1, dtype=np.int16)
    big[4:, 10:] = a.data
    b = OccupancyMap(big, 0.05, (a.origin[0] - 0.5, a.origin[1] - 0.2))
    assert a.cell_offset(b) == (-4, -10)
    c = compare_maps(a, b)
    assert c['agreement'] == 1.0 and c['known_both'] == 40 * 30 - 16
    assert c['reference_known_in_other'] == 1.0


def test_disagreement_fraction_and_unknown_cells():
    """Flip 5 % of the known cells and hide another 10 % in the other map: measured exactly."""
    rng = np.random.default_rng(42)
    a = room(60, 50)
    t = a.trinary()
    known = np.argwhere(t >= 0)
    pick = rng.permutation(len(known))
    flip, hide = known[pick[:len(known) // 20]], known[pick[len(known) // 20:len(known) // 20 + len(known) // 10]]
    b_data = t.copy()
    b_data[flip[:, 0], flip[:, 1]] = 100 - b_data[flip[:, 0], flip[:, 1]]
    b_data[hide[:, 0], hide[:, 1]] = -1
    c = compare_maps(a, OccupancyMap(b_data, a.resolution, a.origin))
    n_both = len(known) - len(hide)
    assert c['known_both'] == n_both
    assert c['agreement'] == pytest.approx(1.0 - len(flip) / n_both, abs=1e-12)
    assert c['reference_known_in_other'] == pytest.approx(n_both / len(known), abs=1e-12)


def test_misaligned_or_different_resolution_refused():
    a = room()
    with pytest.raises(ValueError, match='not aligned'):
        compare_maps(a, OccupancyMap(a.data, 0.05, (a.origin[0] + 0.02, a.origin[1])))
    with pytest.raises(ValueError, match='resolutions differ'):
        compare_maps(a, OccupancyMap(a.data, 0.1, a.origin))


def test_disjoint_maps_have_nothing_in_common():
    a = room()
    c = compare_maps(a, OccupancyMap(a.data, 0.05, (a.origin[0] + 100.0, a.origin[1])))
    assert c['known_both'] == 0 and c['agreement'] == 0.0 and c['reference_known_in_other'] == 0.0


def test_known_extent_covers_known_cells():
    m = OccupancyMap(np.full((20, 20), -1), 0.1, (0.0, 0.0))
    m.data[5:8, 2:4] = 0
    assert m.known_extent(margin_m=0.0) == pytest.approx((0.2, 0.4, 0.5, 0.8))
