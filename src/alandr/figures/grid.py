# SPDX-License-Identifier: BSD-3-Clause
"""Map agreement and the map picture for figures (ROS-free), on alandr.mapping.map_files.OccupancyMap (the map type,
its files and its constants live there).

Example:
    >>> import numpy as np
    >>> a = OccupancyMap(np.array([[0, 100], [-1, 0]]), 0.05, (0.0, 0.0))
    >>> b = OccupancyMap(np.array([[0, 0, 100]]), 0.05, (-0.05, 0.0))
    >>> c = compare_maps(a, b)
    >>> c['known_both'], c['agree'], round(c['agreement'], 3)
    (2, 2, 1.0)
"""
import numpy as np

from alandr.mapping.map_files import OCCUPIED, OccupancyMap, map_to_image  # noqa: F401 (OccupancyMap: doctest)


def overlap(a, b):
    """The common area of two aligned maps as two equally shaped trinary arrays (a's cells, b's cells)."""
    dr, dc = a.cell_offset(b)
    ta, tb = a.trinary(), b.trinary()
    r0, r1 = max(0, dr), min(a.height, dr + b.height)
    c0, c1 = max(0, dc), min(a.width, dc + b.width)
    if r0 >= r1 or c0 >= c1:
        return np.zeros((0, 0), np.int16), np.zeros((0, 0), np.int16)
    return ta[r0:r1, c0:c1], tb[r0 - dr:r1 - dr, c0 - dc:c1 - dc]


def compare_maps(reference, other):
    """Cell-by-cell agreement of two aligned maps (trinary: free / occupied / unknown).

    Returns a dict: ``known_reference`` (known cells of the reference), ``known_other``, ``known_both`` (known in
    both, over the common area), ``agree`` (of those, same free/occupied state), ``agreement`` (agree /
    known_both, 0 when none), ``reference_known_in_other`` (fraction of the reference's known cells that the other
    map knows too; cells of the reference outside the other grid count as unknown there), ``occupied_agreement``
    (fraction of the reference's occupied cells, known in both, that the other map calls occupied).
    """
    ta, tb = overlap(reference, other)
    known_ref = int((reference.trinary() >= 0).sum())
    known_both = (ta >= 0) & (tb >= 0)
    agree = known_both & (ta == tb)
    occ_both = known_both & (ta == OCCUPIED)
    n_both = int(known_both.sum())
    return {'known_reference': known_ref,
            'known_other': int((other.trinary() >= 0).sum()),
            'known_both': n_both,
            'agree': int(agree.sum()),
            'agreement': float(agree.sum()) / n_both if n_both else 0.0,
            'reference_known_in_other': float(n_both) / known_ref if known_ref else 0.0,
            'occupied_agreement': float((occ_both & (tb == OCCUPIED)).sum()) / max(1, int(occ_both.sum()))}


def map_image(grid):
    """The map_server picture of an OccupancyMap as uint8 (first row = highest y): 254 free, 0 occupied, 205
    unknown."""
    return map_to_image(grid.data)
