# SPDX-License-Identifier: BSD-3-Clause
"""alandr.control.driven_path: which poses the driven path keeps."""
import math

from alandr.control.driven_path import DrivenPath


def test_keeps_a_pose_per_step_or_turn():
    path = DrivenPath(min_step_m=0.05, min_turn_rad=0.2, jump_m=0.5)
    for i in range(101):                      # 1 m in 1 cm samples: a pose every 5 cm (6 when rounding says 4.99)
        path.add(i * 0.01, 0.0, 0.0)
    gaps = [b[0] - a[0] for a, b in zip(path.poses, list(path.poses)[1:])]
    assert path.poses[0] == (0.0, 0.0, 0.0) and 17 <= len(path.poses) <= 21
    assert all(0.05 - 1e-9 <= g <= 0.06 + 1e-9 for g in gaps), gaps
    x = path.poses[-1][0]
    assert not path.add(x, 0.0, 0.1)          # turning less than min_turn_rad on the spot
    assert path.add(x, 0.0, 0.25)
    assert path.add(x, 0.0, -math.pi + 0.01) and not path.add(x, 0.0, math.pi - 0.01)   # wraps at +-pi


def test_a_jump_starts_a_new_path_and_old_poses_go():
    path = DrivenPath(min_step_m=0.05, jump_m=0.5, max_poses=10)
    for i in range(30):
        path.add(i * 0.1, 0.0, 0.0)
    assert len(path.poses) == 10 and path.poses[0][0] == 2.0
    path.add(10.0, 5.0, 0.0)                  # teleported (a trial's reset)
    assert list(path.poses) == [(10.0, 5.0, 0.0)]
