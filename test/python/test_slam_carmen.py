# SPDX-License-Identifier: BSD-3-Clause
"""carmen_to_bag's reader: the same chained odometry as the C++ reader on test/data/carmen_tiny.log."""
import math
import os

import pytest

from alandr.tools import carmen_to_bag

DATA = os.path.join(os.path.dirname(__file__), '..', 'data', 'carmen_tiny.log')


def test_chained_odometry_does_not_leak_corrected_pose():
    with open(DATA) as f:
        log = carmen_to_bag.read_carmen(f)
    scans = log.scans
    assert len(scans) == 3
    assert log.offset == pytest.approx(0.1)
    assert log.backsteps == 1
    assert log.skipped_total == 2  # one malformed ODOM and one truncated FLASER, as in carmen_test.cpp
    expected = [(0.5, 0.0, 0.0), (1.5, 0.0, 0.0), (1.5, 0.0, math.pi / 2)]
    for s, e in zip(scans, expected):
        assert s['odom'] == pytest.approx(e, abs=1e-9)
    assert scans[1]['reference'][:2] == pytest.approx((10.1, 21.2))


def test_beam_angles():
    a0, step = carmen_to_bag.beam_angles(180)
    assert a0 == pytest.approx(-math.pi / 2)
    assert a0 + 179 * step == pytest.approx(math.radians(89.0))
    assert carmen_to_bag.beam_angles(361)[1] == pytest.approx(math.radians(0.5))
