# SPDX-License-Identifier: BSD-3-Clause
"""alandr.mapping.map_files (the map type, map_server files as the C++ reader reads them, the map_saver-format
writer) and the committed maps/scene1 map."""
import doctest
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from alandr.mapping import map_files
from alandr.mapping.map_files import MapFileError, OccupancyMap, crop_to_known, load_map, map_quality, save_map
from alandr.sim.world import load_world
from alandr.tools.map_from_world import rasterize

TOP = pathlib.Path(__file__).resolve().parents[2]
DATA = TOP / 'test' / 'data'


def test_docstring_examples(monkeypatch):
    monkeypatch.chdir(TOP)
    failures, tried = doctest.testmod(map_files, raise_on_error=False)
    assert tried >= 10 and failures == 0


def test_round_trip_thresholds_as_map_saver_and_map_server(tmp_path):
    rng = np.random.default_rng(42)
    grid = rng.integers(-1, 101, size=(37, 53)).astype(np.int8)
    path = save_map(OccupancyMap(grid, 0.05, (-1.25, 2.5, 0.0)), tmp_path / 'sub' / 'room').yaml
    assert path == tmp_path / 'sub' / 'room.yaml'
    assert path.read_text() == ('image: room.pgm\nresolution: 0.050000\norigin: [-1.250000, 2.500000, 0.000000]\n'
                                'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n\n')
    data = (tmp_path / 'sub' / 'room.pgm').read_bytes()
    assert data.startswith(b'P5\n# CREATOR: alandr map_saver 0.050 m/pix\n53 37\n255\n')
    pixels = np.frombuffer(data[-53 * 37:], dtype=np.uint8).reshape(37, 53)
    # map_saver: 0..25 -> 254, >= 65 -> 0, else (unknown included) 205; the image's first row is the map's top row.
    expected = np.where((grid >= 0) & (grid <= 25), 254, np.where(grid >= 65, 0, 205))
    assert np.array_equal(pixels, np.flipud(expected))
    m = load_map(path)
    assert m.resolution == 0.05 and m.origin == (-1.25, 2.5, 0.0)
    assert m.data.dtype == np.int8 and m.data.shape == grid.shape
    # map_server trinary: 254 -> p = 0.004 < 0.196 free, 0 -> p = 1 > 0.65 occupied, 205 -> p = 0.196 unknown.
    assert np.array_equal(m.data, np.where((grid >= 0) & (grid <= 25), 0, np.where(grid >= 65, 100, -1)))
    # Other thresholds (map_saver --occ / --free) and a rotated origin.
    path = save_map(OccupancyMap(grid, 0.1, (1.0, 2.0, 0.5)), tmp_path / 'b', occupied=90, free=10).yaml
    m = load_map(path)
    assert m.origin == (1.0, 2.0, 0.5)
    assert np.array_equal(m.data, np.where((grid >= 0) & (grid <= 10), 0, np.where(grid >= 90, 100, -1)))


def test_loads_the_map_server_fixtures_as_the_cpp_loader():
    # The same expectations as test/cpp/map_file_test.cpp expectTenByTen (P5, and P2 with comments and quotes).
    for name in ('ten_by_ten.yaml', 'ten_by_ten_ascii.yaml'):
        m = load_map(DATA / name)
        assert m.data.shape == (10, 10) and m.resolution == pytest.approx(0.1)
        assert m.origin == (-0.5, -0.5, 0.0)
        g = m.data  # g[row = y, column = x]
        assert (g[0, :] == 100).all() and (g[9, :] == 100).all() and (g[:, 0] == 100).all() and (g[:, 9] == 100).all()
        assert g[5, 5] == 0 and g[7, 6] == -1 and g[6, 7] == -1 and g[5, 6] == 0
        assert g[3, 3] == 100 and g[6, 3] == 0


@pytest.mark.parametrize('text, field', [
    ('resolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n', 'image'),
    ('image: a.pgm\nresolution: -1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n',
     'resolution'),
    ('image: a.pgm\nresolution: 0.05\norigin: [0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n',
     'origin'),
    ('image: a.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.2\nfree_thresh: 0.3\n',
     'free_thresh'),
    ('image: a.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 2\noccupied_thresh: 0.65\nfree_thresh: 0.196\n',
     'negate'),
    ('image: a.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n'
     'mode: fancy\n', 'mode'),
    ('image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\n'
     'free_thresh: 0.196\n', 'image'),
])
def test_bad_files_name_the_file_and_the_field(tmp_path, text, field):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(MapFileError) as err:
        load_map(path)
    assert str(path) in str(err.value) and f"field '{field}'" in str(err.value)


def test_truncated_image_and_missing_yaml(tmp_path):
    save_map(OccupancyMap(np.zeros((10, 10), dtype=np.int8), 0.05, (0, 0)), tmp_path / 'm')
    pgm = tmp_path / 'm.pgm'
    pgm.write_bytes(pgm.read_bytes()[:-7])
    with pytest.raises(MapFileError, match=r"field 'image': image file '.*m\.pgm': truncated pixel data: "
                                           r'expected 100 bytes, got 93'):
        load_map(tmp_path / 'm.yaml')
    with pytest.raises(MapFileError, match=r"map file '.*nothing\.yaml': cannot open: No such file or directory"):
        load_map(tmp_path / 'nothing.yaml')
    with pytest.raises(ValueError, match='non-empty'):
        OccupancyMap(np.zeros((0, 4), dtype=np.int8), 0.05, (0, 0))
    with pytest.raises(ValueError, match='resolution'):
        OccupancyMap(np.zeros((2, 2), dtype=np.int8), 0.0, (0, 0))


def test_crop_keeps_every_known_cell_at_its_place():
    grid = np.full((50, 60), -1, dtype=np.int8)
    grid[10:20, 30:45] = 0
    grid[25, 5] = 100
    for yaw in (0.0, 0.7):
        cropped, origin = crop_to_known(grid, 0.1, (2.0, -1.0, yaw), margin_cells=3)
        assert cropped.shape == (25 + 3 - 7 + 1, 44 + 3 - 2 + 1)
        assert np.count_nonzero(cropped >= 0) == np.count_nonzero(grid >= 0)
        # Cell (row 25, column 5) of the whole grid is cell (25 - 7, 5 - 2) of the crop: same centre in the frame.
        c, s = math.cos(yaw), math.sin(yaw)

        def centre(o, r, k):
            return (o[0] + c * (k + 0.5) * 0.1 - s * (r + 0.5) * 0.1, o[1] + s * (k + 0.5) * 0.1 + c * (r + 0.5) * 0.1)

        assert cropped[18, 3] == 100
        assert centre(origin, 18, 3) == pytest.approx(centre((2.0, -1.0), 25, 5))
        assert origin[2] == yaw
    # The margin stops at the grid's border; an unknown grid stays whole.
    assert crop_to_known(grid, 0.1, (0, 0), margin_cells=40)[0].shape == grid.shape
    assert crop_to_known(np.full((3, 4), -1, dtype=np.int8), 0.1, (1, 2))[0].shape == (3, 4)


def test_map_quality_tells_a_shifted_or_incomplete_map():
    world = load_world(str(TOP / 'worlds' / 'scene1.yaml'))
    grid, (ox, oy) = rasterize(world, 0.05, 0.19)
    good = map_quality(world, grid, 0.05, (ox, oy, 0.0))
    assert (good.surface_fraction, good.wall_fraction, good.floor_known_fraction) == (1.0, 1.0, 1.0)
    shifted = map_quality(world, grid, 0.05, (ox + 0.3, oy, 0.0))
    assert shifted.surface_fraction < 0.7 and shifted.wall_fraction < 0.7 and shifted.free_inside_obstacles > 50
    no_north_wall = grid.copy()
    no_north_wall[-10:, :] = -1
    q = map_quality(world, no_north_wall, 0.05, (ox, oy, 0.0))
    assert q.surface_fraction == 1.0 and 0.6 < q.wall_fraction < 0.8 and q.floor_known_fraction == 1.0
    half = grid.copy()
    half[:, grid.shape[1] // 2:] = -1
    assert 0.4 < map_quality(world, half, 0.05, (ox, oy, 0.0)).floor_known_fraction < 0.6


def test_committed_scene1_map_is_a_good_map_of_the_world():
    """maps/scene1.{yaml,pgm}, written by `roslaunch alandr mapping.launch` (the 19 m route in scene1, map = world):
    walls and obstacles where the world has them, the floor known, the start pose free."""
    world = load_world(str(TOP / 'worlds' / 'scene1.yaml'))
    m = load_map(TOP / 'maps' / 'scene1.yaml')
    assert m.resolution == pytest.approx(0.05) and m.origin[2] == 0.0
    assert m.data.size * 1 < 100_000, 'keep the committed map small (cropped to the known cells)'
    q = map_quality(world, m.data, m.resolution, m.origin)
    assert q.surface_fraction >= 0.95, q
    assert q.wall_fraction >= 0.9, q
    assert q.floor_known_fraction >= 0.95, q
    assert q.free_inside_obstacles == 0, q

    def cell(x, y):
        return m.data[int((y - m.origin[1]) / m.resolution), int((x - m.origin[0]) / m.resolution)]

    assert cell(-2.7, -2.0) == 0, 'start pose'
    assert cell(2.8, -1.85) != 0, 'the drop-off point lies on the table, not on free floor'
    assert cell(0.6, -0.2) == 0, 'block region'


def _shared_cases():
    """test/data/map_cases/cases.txt: (file, verdict) rows, the same table test/cpp/map_file_test.cpp checks."""
    rows = [line.split('\t') for line in (DATA / 'map_cases' / 'cases.txt').read_text().splitlines()
            if line and not line.startswith('#')]
    assert len(rows) >= 45 and all(len(r) == 2 for r in rows)
    return rows


@pytest.mark.parametrize('name, expected', _shared_cases())
def test_shared_cases_as_the_cpp_loader(name, expected):
    """Every YAML float spelling accepted, resolution within [1e-4, 100], at most 2^28 cells, the same messages."""
    folder = str(DATA / 'map_cases')
    if expected.startswith('ok '):
        width, height, resolution, total = expected.split()[1:]
        m = load_map(f'{folder}/{name}')
        assert (m.width, m.height, int(m.data.astype(np.int64).sum())) == (int(width), int(height), int(total))
        assert m.resolution == float(resolution)
    else:
        with pytest.raises(MapFileError) as err:
            load_map(f'{folder}/{name}')
        assert str(err.value) == expected.replace('{dir}', folder)


def test_a_header_claiming_more_pixels_than_the_file_holds_allocates_nothing():
    """Loads each lying PGM in a fresh interpreter and reads its peak memory (getrusage maxrss) against a baseline."""
    script = ("import resource, sys\nfrom alandr.mapping.map_files import MapFileError, load_map, read_pgm\n"
              "read_pgm(sys.argv[1] + '/../ten_by_ten.pgm')\n"
              "base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
              "for name in sys.argv[2:]:\n"
              "    try:\n        load_map(f'{sys.argv[1]}/{name}.yaml')\n        sys.exit(name + ' loaded')\n"
              "    except MapFileError:\n        pass\n"
              "print((resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) / 1024)\n")
    names = ['pgm_999999999', 'pgm_30000', 'pgm_p2_30000', 'pgm_at_limit_truncated', 'pgm_p2_at_limit_truncated']
    out = subprocess.run([sys.executable, '-c', script, str(DATA / 'map_cases')] + names, check=True,
                         stdout=subprocess.PIPE, text=True).stdout
    assert float(out) < 16.0, f'peak memory grew by {out.strip()} MB'


def test_the_map_type_is_strict():
    m = OccupancyMap(np.array([[0, 100], [-1, 0]], dtype=np.int16), 0.05, (1.0, 2.0))
    assert m.data.dtype == np.int8 and m.origin == (1.0, 2.0, 0.0) and (m.width, m.height) == (2, 1 + 1)
    for bad, match in [((np.zeros((2, 2)), 0.05, (0, 0)), 'int8'),
                       ((np.array([[300]]), 0.05, (0, 0)), 'int8'),
                       ((np.zeros(4, dtype=np.int8), 0.05, (0, 0)), '2-D'),
                       ((np.zeros((2, 2), dtype=np.int8), 1e-9, (0, 0)), 'resolution'),
                       ((np.zeros((2, 2), dtype=np.int8), 1e9, (0, 0)), 'resolution'),
                       ((np.zeros((2, 2), dtype=np.int8), 0.05, (0, float('nan'))), 'origin'),
                       ((np.zeros((2, 2), dtype=np.int8), 0.05, (0,)), 'origin')]:
        with pytest.raises(ValueError, match=match):
            OccupancyMap(*bad)
    with pytest.raises(ValueError, match='unrotated'):
        OccupancyMap(np.zeros((2, 2), dtype=np.int8), 0.05, (0, 0, 0.5)).extent()
