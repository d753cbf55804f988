# SPDX-License-Identifier: BSD-3-Clause
"""The worked examples in the planning and control docstrings are tests too."""
import doctest
import importlib

import pytest

MODULES = ['alandr.planning.costmap', 'alandr.planning.astar', 'alandr.planning.polyline', 'alandr.planning.docking',
           'alandr.control.path_controller', 'alandr.control.pd_follower', 'alandr.control.pursuit_follower',
           'alandr.control.safety', 'alandr.control.progress', 'alandr.control.tracking_log',
           'alandr.control.driven_path', 'alandr.control.speed_profile']


@pytest.mark.parametrize('name', MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0, f'{name} has no worked example'
    assert result.failed == 0, f'{result.failed} docstring example(s) of {name} failed'
