# SPDX-License-Identifier: BSD-3-Clause
"""config/planner.yaml and config/follower.yaml repeat the cores' defaults exactly (one source of defaults)."""
import dataclasses
import pathlib

import pytest
import yaml

from alandr.control.path_controller import FollowerParams
from alandr.planning.astar import PlannerParams
from alandr.planning.costmap import CostmapParams
from alandr.planning.docking import DockingParams

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config'


def defaults(obj, prefix=''):
    return {prefix + f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if getattr(obj, f.name) is not None}


def node_defaults(module, cls):
    """Defaults of a node's parameter dataclass, read from its source (the node imports rospy)."""
    import ast
    src = (CONFIG.parent / 'src' / 'alandr' / 'nodes' / f'{module}.py').read_text()
    for node in ast.walk(ast.parse(src)):
        if isinstance(node, ast.ClassDef) and node.name == cls:
            return {s.target.id: ast.literal_eval(s.value) for s in node.body if isinstance(s, ast.AnnAssign)}
    raise AssertionError(f'{cls} not found in {module}.py')


@pytest.mark.parametrize('name, expected', [
    ('planner.yaml', lambda: {**defaults(CostmapParams()), **defaults(PlannerParams()),
                              **defaults(DockingParams(), 'docking_'),
                              **node_defaults('planner_node', 'PlannerNodeParams')}),
    ('follower.yaml', lambda: {**defaults(FollowerParams()), **node_defaults('follower_node', 'FollowerNodeParams')}),
])
def test_config_equals_the_defaults(name, expected):
    data = yaml.safe_load((CONFIG / name).read_text())
    want = expected()
    assert set(data) == set(want), f'{name}: keys differ: {set(data) ^ set(want)}'
    for key, value in want.items():
        assert data[key] == pytest.approx(value) if isinstance(value, float) else data[key] == value, key
