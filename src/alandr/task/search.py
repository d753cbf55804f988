# SPDX-License-Identifier: BSD-3-Clause
"""Where to look for a block the camera did not see at its expected point: a square grid, nearest points first.

>>> [tuple(round(v, 2) for v in p) for p in search_points((1.0, 2.0), 0.15, 1)][:3]
[(1.0, 2.0), (1.15, 2.0), (1.0, 2.15)]
>>> len(search_points((0.0, 0.0), 0.15, 2))
25
"""
import math

import numpy as np


def search_points(centre, step_m, rings):
    """The centre, then the (2 rings + 1)^2 grid points around it (spacing step_m) by distance, then angle."""
    if step_m <= 0 or rings < 0:
        raise ValueError(f'search grid: step_m must be > 0 and rings >= 0, got {step_m}, {rings}')
    offsets = [(i, j) for i in range(-rings, rings + 1) for j in range(-rings, rings + 1)]
    offsets.sort(key=lambda o: (round(math.hypot(*o), 6), math.atan2(o[1], o[0]) % (2 * math.pi)))
    return [(centre[0] + i * step_m, centre[1] + j * step_m) for i, j in offsets]


def search_centres(region, cover_m, robot_xy, looked=(), near_m=0.0):
    """Centres cover_m apart over region ((x0, x1), (y0, y1)), nearest robot_xy first, minus those within near_m of a
    point in `looked` (already looked at).

    >>> centres = search_centres(((0.0, 0.9), (0.0, 0.3)), 0.3, (1.0, 0.0), looked=[(0.16, 0.14)], near_m=0.075)
    >>> [tuple(round(v, 2) for v in c) for c in centres]
    [(0.75, 0.15), (0.45, 0.15)]
    """
    (x0, x1), (y0, y1) = region
    centres = [(float(x), float(y)) for x in np.arange(x0 + cover_m / 2, x1, cover_m)
               for y in np.arange(y0 + cover_m / 2, y1, cover_m)
               if not any(math.hypot(x - a, y - b) < near_m for a, b in looked)]
    return sorted(centres, key=lambda c: math.hypot(c[0] - robot_xy[0], c[1] - robot_xy[1]))
