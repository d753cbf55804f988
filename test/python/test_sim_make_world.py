# SPDX-License-Identifier: BSD-3-Clause
"""make_world: a valid world file, the same for the same arguments, obstacles clear of the regions and the table."""
import math

import numpy as np
import pytest

from alandr.robot import load_robot
from alandr.sim.placement import place, robot_pose_problem
from alandr.sim.world import Box, load_world
from alandr.tools import make_world


def generate(tmp_path, *args):
    path = tmp_path / 'world.yaml'
    make_world.main(list(args) + ['--out', str(path)])
    return path


def test_world_has_the_obstacles_and_loads(tmp_path, capsys):
    path = generate(tmp_path, '--size', '40', '--obstacles', '300', '--seed', '3')
    world = load_world(path)
    assert world.bounds == (-20.0, -20.0, 20.0, 20.0) and len(world.obstacles) == 300
    assert {type(o).__name__ for o in world.obstacles} == {'Box', 'Cylinder'}
    assert len({o.name for o in world.obstacles}) == 300
    assert str(path) in capsys.readouterr().out.splitlines()[-1]
    robot, block = place(world, np.random.default_rng(0), load_robot().footprint)
    assert robot_pose_problem(world, robot, load_robot().footprint) is None


def test_same_arguments_same_file_other_seed_other_file(tmp_path):
    a = generate(tmp_path, '--size', '30', '--obstacles', '100', '--seed', '5').read_text()
    b = generate(tmp_path, '--size', '30', '--obstacles', '100', '--seed', '5').read_text()
    c = generate(tmp_path, '--size', '30', '--obstacles', '100', '--seed', '6').read_text()
    assert a == b and a != c


def test_obstacles_keep_clear_of_the_regions_the_table_and_each_other(tmp_path):
    world = load_world(generate(tmp_path, '--size', '30', '--obstacles', '400', '--seed', '2', '--clearance', '1.5'))

    def reach(o):
        return math.hypot(*o.size[:2]) / 2 if isinstance(o, Box) else o.radius

    t = world.table
    rects = [(world.robot_start.x, world.robot_start.y), (world.block_region.x, world.block_region.y),
             ((t.x - t.size[0] / 2, t.x + t.size[0] / 2), (t.y - t.size[1] / 2, t.y + t.size[1] / 2))]
    for o in world.obstacles:
        for (x0, x1), (y0, y1) in rects:
            gap = math.hypot(max(x0 - o.x, o.x - x1, 0.0), max(y0 - o.y, o.y - y1, 0.0)) - reach(o)
            assert gap >= 1.5 - 1e-3, o
        assert world.bounds[0] <= o.x - reach(o) - 1e-3 and o.x + reach(o) <= world.bounds[2] + 1e-3
    centres = np.array([(o.x, o.y) for o in world.obstacles])
    radii = np.array([reach(o) for o in world.obstacles])
    d = np.hypot(*(centres[:, None, :] - centres[None, :, :]).transpose(2, 0, 1)) - radii[:, None] - radii[None, :]
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 0.3 - 2e-3


@pytest.mark.parametrize('args,text', [(['--size', '8'], '--size'), (['--obstacles', '-1'], '--obstacles'),
                                       (['--size', '12', '--obstacles', '5000'], 'fit')])
def test_bad_arguments_exit_1_with_a_message(tmp_path, capsys, args, text):
    with pytest.raises(SystemExit) as done:
        make_world.main(args + ['--out', str(tmp_path / 'x.yaml')])
    assert done.value.code == 1
    assert text in capsys.readouterr().err
    assert not (tmp_path / 'x.yaml').exists()
