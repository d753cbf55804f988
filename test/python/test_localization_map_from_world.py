# SPDX-License-Identifier: BSD-3-Clause
"""map_from_world: the rasterised scene1 map and the committed fixture test/data/scene1_world_map.* it must equal."""
import pathlib

import numpy as np

from alandr.mapping.map_files import read_pgm
from alandr.sim.world import load_world
from alandr.tools import map_from_world

TOP = pathlib.Path(__file__).resolve().parents[2]


def _cell(origin, resolution, x, y):
    return int((y - origin[1]) / resolution), int((x - origin[0]) / resolution)


def test_scene1_walls_obstacles_and_free_floor():
    world = load_world(str(TOP / 'worlds' / 'scene1.yaml'))
    grid, origin = map_from_world.rasterize(world, 0.05, 0.19)
    assert grid.shape == (133, 173)
    assert origin == (-4.325, -3.325)
    assert grid[_cell(origin, 0.05, 0.0, -3.05)] == 100, 'south wall'
    assert grid[_cell(origin, 0.05, 0.0, -3.0)] == 100, 'the wall surface runs through cell centres'
    assert grid[_cell(origin, 0.05, 0.0, -2.95)] == 0
    assert grid[_cell(origin, 0.05, 0.0, -3.1)] == 100, 'both faces of a wall'
    assert grid[_cell(origin, 0.05, -1.7, -2.0)] == 100, 'the sofa west face (x = -1.7)'
    assert grid[_cell(origin, 0.05, -1.75, -2.0)] == 0
    assert grid[_cell(origin, 0.05, -3.95 - 0.1, 0.0)] == 100, 'west wall'
    assert grid[_cell(origin, 0.05, -2.7, -2.0)] == 0, 'start pose'
    assert grid[_cell(origin, 0.05, 2.8, -2.0)] == 100, 'table (0.35 m high, cut by the 0.19 m scan plane)'
    assert grid[_cell(origin, 0.05, -1.5, 0.5)] == 100, 'plant cylinder'
    assert grid[_cell(origin, 0.05, -4.25, 0.0)] == -1, 'outside the walls'
    # A box lower than the scan plane is invisible.
    assert map_from_world.rasterize(world, 0.05, 0.9)[0][_cell(origin, 0.05, 2.8, -2.0)] == 0


def test_written_files_follow_map_saver_and_the_fixture_is_current(tmp_path, capsys):
    world = load_world(str(TOP / 'worlds' / 'scene1.yaml'))
    grid, origin = map_from_world.rasterize(world, 0.05, 0.19)
    assert map_from_world.main([str(TOP / 'worlds' / 'scene1.yaml'), '-f', str(tmp_path / 'scene1'),
                                '--height', '0.19']) == 0
    assert capsys.readouterr().out == f'map_from_world: 173 x 133 cells at 0.05 m -> {tmp_path / "scene1.yaml"}\n'
    text = (tmp_path / 'scene1.yaml').read_text()
    assert text.startswith('image: scene1.pgm\nresolution: 0.050000\norigin: [-4.325000, -3.325000, 0.000000]\n')
    pixels = read_pgm(tmp_path / 'scene1.pgm')
    assert pixels.shape == grid.shape
    # Image row 0 is the map's top row.
    assert np.array_equal(np.flipud(pixels) == 0, grid == 100)
    assert np.array_equal(np.flipud(pixels) == 254, grid == 0)
    fixture = read_pgm(TOP / 'test' / 'data' / 'scene1_world_map.pgm')
    assert (tmp_path / 'scene1.pgm').read_bytes() == (TOP / 'test' / 'data' / 'scene1_world_map.pgm').read_bytes()
    assert np.array_equal(fixture, pixels), 'regenerate: scripts/map_from_world worlds/scene1.yaml ' \
                                            '-f test/data/scene1_world_map'
    expected_yaml = text.replace('scene1.pgm', 'scene1_world_map.pgm')
    assert (TOP / 'test' / 'data' / 'scene1_world_map.yaml').read_text() == expected_yaml
