# SPDX-License-Identifier: BSD-3-Clause
"""Where to look for a block the camera did not see at its expected point: a square grid, nearest points first.

>>> [tuple(round(v, 2) for v in p) for p in search_points((1.0, 2.0), 0.15, 1)][:3]
[(1.0, 2.0), (1.15, 2.0), (1.0, 2.15)]
>>> len(search_points((0.0, 0.0), 0.15, 2))
25
"""
import math


def search_points(centre, step_m, rings):
    """The centre, then the (2 rings + 1)^2 grid points around it (spacing step_m) by distance, then angle."""
    if step_m <= 0 or rings < 0:
        raise ValueError(f'search grid: step_m must be > 0 and rings >= 0, got {step_m}, {rings}')
    offsets = [(i, j) for i in range(-rings, rings + 1) for j in range(-rings, rings + 1)]
    offsets.sort(key=lambda o: (round(math.hypot(*o), 6), math.atan2(o[1], o[0]) % (2 * math.pi)))
    return [(centre[0] + i * step_m, centre[1] + j * step_m) for i, j in offsets]
