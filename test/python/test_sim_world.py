# SPDX-License-Identifier: BSD-3-Clause
"""World loader: scene1 loads; malformed files are refused with a ValueError naming the file and the key."""
import copy
import pathlib

import pytest
import yaml

from alandr.sim.world import Box, Cylinder, load_world

TOP = pathlib.Path(__file__).resolve().parents[2]
SCENE1 = TOP / 'worlds' / 'scene1.yaml'


def scene1_data():
    return yaml.safe_load(SCENE1.read_text())


def test_scene1_loads_with_the_design_numbers():
    w = load_world(SCENE1)
    assert w.name == 'scene1'
    assert w.bounds == (-4.0, -3.0, 4.0, 3.0)
    assert w.table.size == (0.8, 0.6, 0.35)
    assert w.robot_start.x == (-3.2, -2.2) and w.block_region.y == (-0.6, 0.2)
    assert any(isinstance(o, Box) for o in w.obstacles) and any(isinstance(o, Cylinder) for o in w.obstacles)
    assert len(w.static_boxes()) == 4 + sum(isinstance(o, Box) for o in w.obstacles) + 1


def test_walls_enclose_the_bounds_exactly():
    w = load_world(SCENE1)
    south, north, west, east = w.wall_boxes()
    assert south.y + south.size[1] / 2 == pytest.approx(-3.0)
    assert north.y - north.size[1] / 2 == pytest.approx(3.0)
    assert west.x + west.size[0] / 2 == pytest.approx(-4.0)
    assert east.x - east.size[0] / 2 == pytest.approx(4.0)


def test_design_example_is_accepted(tmp_path):
    """The exact example of DESIGN.md (no names, no extra keys) loads."""
    text = """
name: scene1
bounds: [-4.0, -3.0, 4.0, 3.0]
wall: {thickness: 0.1, height: 0.6}
obstacles:
  - {shape: box, x: 1.0, y: 1.2, yaw: 0.3, size: [0.8, 0.4, 0.7]}
  - {shape: cylinder, x: -1.5, y: 0.5, radius: 0.2, height: 0.8}
table: {x: 2.8, y: -2.0, yaw: 0.0, size: [0.8, 0.6, 0.35]}
block: {size: 0.05, mass: 0.05, color: [0, 200, 0]}
robot_start: {x: [-3.2, -2.2], y: [-2.4, -1.6], yaw: [-3.14159, 3.14159]}
block_region: {x: [0.0, 1.2], y: [-0.6, 0.2], yaw: [-0.785, 0.785]}
dropoff: {x: 2.8, y: -1.85, tolerance: 0.15}
"""
    path = tmp_path / 'design.yaml'
    path.write_text(text)
    w = load_world(path)
    assert len(w.obstacles) == 2 and w.dropoff.tolerance == 0.15


def _set(data, keys, value):
    for k in keys[:-1]:
        data = data[k]
    data[keys[-1]] = value


def _delete(data, keys):
    for k in keys[:-1]:
        data = data[k]
    del data[keys[-1]]


MALFORMED = [
    # (description, edit, text that must appear in the message)
    ('missing top-level key', lambda d: _delete(d, ['table']), 'table: missing key'),
    ('missing nested key', lambda d: _delete(d, ['wall', 'thickness']), 'wall.thickness: missing key'),
    ('wrong type', lambda d: _set(d, ['bounds'], 'big'), 'bounds'),
    ('xmin >= xmax', lambda d: _set(d, ['bounds'], [4.0, -3.0, -4.0, 3.0]), 'bounds'),
    ('unknown shape', lambda d: _set(d, ['obstacles', 0, 'shape'], 'sphere'), 'obstacles[0].shape'),
    ('negative size', lambda d: _set(d, ['obstacles', 0, 'size'], [0.8, -2.1, 0.7]), 'obstacles[0].size'),
    ('negative radius', lambda d: _set(d, ['obstacles', 1, 'radius'], -0.2), 'obstacles[1].radius'),
    ('non-finite number', lambda d: _set(d, ['table', 'x'], float('nan')), 'table.x'),
    ('region outside bounds', lambda d: _set(d, ['robot_start', 'x'], [-4.5, -2.2]), 'robot_start.x'),
    ('reversed range', lambda d: _set(d, ['block_region', 'y'], [0.2, -0.6]), 'block_region.y'),
    ('boolean as number', lambda d: _set(d, ['block', 'mass'], True), 'block.mass'),
    ('bad colour', lambda d: _set(d, ['block', 'color'], [0, 300, 0]), 'block.color'),
    ('dropoff off the table', lambda d: _set(d, ['dropoff', 'x'], 0.0), 'dropoff'),
    ('obstacle list is a mapping', lambda d: _set(d, ['obstacles'], {'a': 1}), 'obstacles'),
    ('obstacle outside bounds', lambda d: _set(d, ['obstacles', 1, 'x'], 9.0), 'obstacles[1]'),
]


@pytest.mark.parametrize('description,edit,key', MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_world_is_refused_naming_file_and_key(tmp_path, description, edit, key):
    data = copy.deepcopy(scene1_data())
    edit(data)
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError) as err:
        load_world(path)
    message = str(err.value)
    assert str(path) in message, message
    assert key in message, message


def test_unreadable_and_non_mapping_files_are_refused(tmp_path):
    with pytest.raises(ValueError, match='missing.yaml'):
        load_world(tmp_path / 'missing.yaml')
    bad = tmp_path / 'syntax.yaml'
    bad.write_text('name: [unclosed\n')
    with pytest.raises(ValueError, match='syntax.yaml'):
        load_world(bad)
    listy = tmp_path / 'list.yaml'
    listy.write_text('- 1\n- 2\n')
    with pytest.raises(ValueError, match='list.yaml.*mapping'):
        load_world(listy)


@pytest.mark.parametrize('path', sorted((TOP / 'worlds').glob('*.yaml')), ids=lambda p: p.name)
def test_every_shipped_world_loads_and_places(path):
    import numpy as np
    from alandr.robot import load_robot
    from alandr.sim.placement import place
    w = load_world(path)
    robot, block = place(w, np.random.default_rng(0), load_robot().footprint)
    assert w.robot_start.x[0] <= robot[0] <= w.robot_start.x[1]
    assert w.block_region.x[0] <= block[0] <= w.block_region.x[1]


def test_relative_world_path_falls_back_to_the_package(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert load_world('worlds/scene1.yaml').name == 'scene1'
    with pytest.raises(ValueError, match='nowhere.yaml'):
        load_world('worlds/nowhere.yaml')
