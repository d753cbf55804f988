# SPDX-License-Identifier: BSD-3-Clause
"""Tests import the package from this checkout (src/), whether or not a workspace is sourced."""
import pathlib
import sys

SRC = str(pathlib.Path(__file__).resolve().parents[2] / 'src')
if SRC not in sys.path:
    sys.path.insert(0, SRC)
