# SPDX-License-Identifier: BSD-3-Clause
"""Judge a delivery from ground truth only: the block at rest on the table top within the drop-off tolerance.

This is evaluation code: the task's own belief (its states, the suction sensor) never decides success.
"""
import dataclasses
import math

REST_SPEED = 0.01          # m/s: slower than this the block is at rest
HEIGHT_TOLERANCE = 0.01    # m: the block's bottom within this of the table top counts as lying on it


@dataclasses.dataclass(frozen=True)
class Verdict:
    success: bool
    reason: str
    distance_m: float      # horizontal distance from the block's centre to the drop-off point
    on_table: bool = False  # the block lies on the table top (over it, its bottom within HEIGHT_TOLERANCE)
    at_rest: bool = False   # slower than REST_SPEED


def judge_delivery(world, block_xyz, block_speed):
    """Verdict for a block whose centre is at block_xyz (world frame, m) moving at block_speed (m/s).

    >>> from alandr.sim.world import load_world
    >>> w = load_world('worlds/scene1.yaml')
    >>> judge_delivery(w, (2.8, -1.85, 0.375), 0.0).success
    True
    >>> v = judge_delivery(w, (2.8, -1.6, 0.025), 0.0)              # on the floor beside the table
    >>> v.success, v.on_table, v.at_rest, round(v.distance_m, 2)
    (False, False, True, 0.25)
    """
    x, y, z = block_xyz
    distance = math.hypot(x - world.dropoff.x, y - world.dropoff.y)
    table = world.table
    # The block's position in the table's frame, to ask whether it lies over the table top.
    c, s = math.cos(table.yaw), math.sin(table.yaw)
    local_x = c * (x - table.x) + s * (y - table.y)
    local_y = -s * (x - table.x) + c * (y - table.y)
    on_top = abs(local_x) <= table.size[0] / 2 and abs(local_y) <= table.size[1] / 2
    bottom = z - world.block.size / 2
    on_table = bool(on_top and abs(bottom - table.top) <= HEIGHT_TOLERANCE)
    at_rest = bool(block_speed <= REST_SPEED)
    if not on_table:
        return Verdict(False, f'block not on the table top (at {x:.3f}, {y:.3f}, {z:.3f})', distance, on_table, at_rest)
    if not at_rest:
        return Verdict(False, f'block not at rest ({block_speed:.3f} m/s)', distance, on_table, at_rest)
    if distance > world.dropoff.tolerance:
        return Verdict(False, f'block {distance:.3f} m from the drop-off point (tolerance '
                              f'{world.dropoff.tolerance:.3f} m)', distance, on_table, at_rest)
    return Verdict(True, '', distance, on_table, at_rest)
