# SPDX-License-Identifier: BSD-3-Clause
"""Tests import the package of this checkout. With a sourced workspace, `alandr` is catkin's devel-space package
(src/alandr plus the generated alandr.msg / alandr.srv); without one, src/ is put on the path (ROS-free cores)."""
import importlib.util
import os
import pathlib
import sys

import pytest

TOP = pathlib.Path(__file__).resolve().parents[2]
SRC = str(TOP / 'src')
if importlib.util.find_spec('alandr') is None and SRC not in sys.path:
    sys.path.insert(0, SRC)


@pytest.fixture
def package_binary():
    """find(name): the path of one of this package's C++ executables (slam_bench, localizer_bench, ...), from the
    sourced workspace or this checkout's .ws/; the test fails naming where it looked when it is not built."""
    def find(name):
        dirs = [os.path.join(p, 'lib', 'alandr') for p in os.environ.get('CMAKE_PREFIX_PATH', '').split(':') if p]
        dirs.append(str(TOP / '.ws' / 'devel' / 'lib' / 'alandr'))
        for d in dirs:
            if os.access(os.path.join(d, name), os.X_OK):
                return os.path.join(d, name)
        pytest.fail(f'{name} is not built (make build): looked in {dirs}')
    return find
