# SPDX-License-Identifier: BSD-3-Clause
"""Success is judged from ground truth: on the table top, at rest, within the drop-off tolerance."""
import pathlib

import pytest

from alandr.sim.world import load_world
from alandr.task.evaluation import judge_delivery

WORLD = load_world(pathlib.Path(__file__).resolve().parents[2] / 'worlds' / 'scene1.yaml')
ON_TABLE_Z = WORLD.table.top + WORLD.block.size / 2


def test_block_on_the_dropoff_point_at_rest_succeeds():
    verdict = judge_delivery(WORLD, (WORLD.dropoff.x, WORLD.dropoff.y, ON_TABLE_Z), 0.0)
    assert verdict.success and verdict.distance_m == pytest.approx(0.0)


def test_block_just_inside_and_just_outside_the_tolerance():
    tol = WORLD.dropoff.tolerance
    inside = judge_delivery(WORLD, (WORLD.dropoff.x + 0.99 * tol, WORLD.dropoff.y, ON_TABLE_Z), 0.0)
    outside = judge_delivery(WORLD, (WORLD.dropoff.x, WORLD.dropoff.y - 1.01 * tol, ON_TABLE_Z), 0.0)
    assert inside.success
    assert not outside.success and 'from the drop-off point' in outside.reason


@pytest.mark.parametrize('xyz, speed, words', [
    ((2.8, -1.85, WORLD.block.size / 2), 0.0, 'not on the table top'),          # on the floor under the point
    ((2.8, -1.85, ON_TABLE_Z + 0.2), 0.0, 'not on the table top'),              # still held above the table
    ((0.5, 0.0, ON_TABLE_Z), 0.0, 'not on the table top'),                      # at table height, elsewhere
    ((2.8, -1.85, ON_TABLE_Z), 0.2, 'not at rest'),                             # sliding
])
def test_failures_name_why(xyz, speed, words):
    verdict = judge_delivery(WORLD, xyz, speed)
    assert not verdict.success and words in verdict.reason
