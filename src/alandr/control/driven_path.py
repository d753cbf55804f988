# SPDX-License-Identifier: BSD-3-Clause
"""The path the robot has driven, as rviz shows it (follower_node publishes it on `driven_path`).

A pose is kept when the robot has moved ``min_step_m`` or turned ``min_turn_rad`` since the last kept one. A jump
of more than ``jump_m`` between two samples (a teleport, a relocalisation, a new trial) starts a new path, and the
oldest poses go once there are more than ``max_poses``.

>>> path = DrivenPath(min_step_m=0.05, min_turn_rad=0.2, jump_m=0.5)
>>> [path.add(x, 0.0, 0.0) for x in (0.0, 0.01, 0.06, 0.2)]
[True, False, True, True]
>>> path.add(2.0, 0.0, 0.0), len(path.poses)
(True, 1)
"""
import collections
import dataclasses
import math


@dataclasses.dataclass
class DrivenPath:
    min_step_m: float = 0.05
    min_turn_rad: float = 0.2
    jump_m: float = 0.5
    max_poses: int = 20000

    def __post_init__(self):
        self.poses = collections.deque(maxlen=self.max_poses)

    def add(self, x, y, yaw):
        """Append (x, y, yaw) if it is far enough from the last pose; True when the path changed."""
        if self.poses:
            lx, ly, lyaw = self.poses[-1]
            step = math.hypot(x - lx, y - ly)
            if step > self.jump_m:
                self.poses.clear()
            elif step < self.min_step_m and abs(math.remainder(yaw - lyaw, 2 * math.pi)) < self.min_turn_rad:
                return False
        self.poses.append((x, y, yaw))
        return True
