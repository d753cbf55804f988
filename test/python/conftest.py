# SPDX-License-Identifier: BSD-3-Clause
"""Tests import the package of this checkout. With a sourced workspace, `alandr` is catkin's devel-space package
(src/alandr plus the generated alandr.msg / alandr.srv); without one, src/ is put on the path (ROS-free cores)."""
import importlib.util
import pathlib
import sys

SRC = str(pathlib.Path(__file__).resolve().parents[2] / 'src')
if importlib.util.find_spec('alandr') is None and SRC not in sys.path:
    sys.path.insert(0, SRC)
