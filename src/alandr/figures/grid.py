# SPDX-License-Identifier: BSD-3-Clause
"""Occupancy maps (ROS-free): the nav_msgs/OccupancyGrid layout, map_server YAML + PGM files, and map agreement.

An ``OccupancyMap`` holds ``data`` as an (height, width) int array in the nav_msgs convention: row 0 is the row of
lowest y, -1 unknown, 0..100 occupancy; ``origin`` is the (x, y) of the lower-left corner of cell (0, 0) in the map
frame (unrotated maps only), ``resolution`` the cell side in metres. Cell (row, col) has its centre at
(origin_x + (col + 0.5) res, origin_y + (row + 0.5) res).

Files follow ROS map_saver: PGM cells 254 free (value <= free), 0 occupied (value >= occupied), 205 unknown, the
image's first row is the map's top (highest y); YAML ``image resolution origin negate occupied_thresh free_thresh
mode`` (the same text as ``rosrun alandr map_saver`` writes).

Example:
    >>> import numpy as np
    >>> a = OccupancyMap(np.array([[0, 100], [-1, 0]]), 0.05, (0.0, 0.0))
    >>> b = OccupancyMap(np.array([[0, 0, 100]]), 0.05, (-0.05, 0.0))
    >>> c = compare_maps(a, b)
    >>> c['known_both'], c['agree'], round(c['agreement'], 3)
    (2, 2, 1.0)
"""
import dataclasses
import math
import pathlib
from typing import Tuple

import numpy as np

from alandr.mapping import map_files

UNKNOWN, FREE, OCCUPIED = -1, 0, 100


@dataclasses.dataclass
class OccupancyMap:
    """A grid in the nav_msgs/OccupancyGrid layout (see the module docstring)."""
    data: np.ndarray
    resolution: float
    origin: Tuple[float, float]

    def __post_init__(self):
        self.data = np.asarray(self.data, dtype=np.int16)
        if self.data.ndim != 2 or self.data.size == 0:
            raise ValueError(f'map data must be a non-empty 2-D array, got shape {self.data.shape}')
        if not (isinstance(self.resolution, (int, float)) and math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f'map resolution must be a positive number, got {self.resolution!r}')
        self.resolution = float(self.resolution)
        self.origin = (float(self.origin[0]), float(self.origin[1]))

    @property
    def height(self):
        return self.data.shape[0]

    @property
    def width(self):
        return self.data.shape[1]

    def extent(self):
        """(xmin, xmax, ymin, ymax) of the grid's outer border in the map frame (matplotlib imshow's extent)."""
        x0, y0 = self.origin
        return (x0, x0 + self.width * self.resolution, y0, y0 + self.height * self.resolution)

    def known_extent(self, margin_m=0.3):
        """(xmin, xmax, ymin, ymax) around the known cells plus margin_m; the whole grid when nothing is known."""
        rows, cols = np.nonzero(self.data >= 0)
        if len(rows) == 0:
            return self.extent()
        x0, y0 = self.origin
        r = self.resolution
        return (x0 + cols.min() * r - margin_m, x0 + (cols.max() + 1) * r + margin_m,
                y0 + rows.min() * r - margin_m, y0 + (rows.max() + 1) * r + margin_m)

    def trinary(self, occupied=65, free=25):
        """-1 / 0 / 100 array: value >= occupied -> 100, 0 <= value <= free -> 0, anything else -> -1."""
        out = np.full(self.data.shape, UNKNOWN, dtype=np.int16)
        out[(self.data >= 0) & (self.data <= free)] = FREE
        out[self.data >= occupied] = OCCUPIED
        return out

    def cell_offset(self, other):
        """(d_row, d_col) such that cell (r, c) of ``other`` has the same centre as cell (r + d_row, c + d_col) of
        this map; ValueError when the resolutions differ or the cell grids are not aligned (by more than 1 % of a
        cell)."""
        if abs(self.resolution - other.resolution) > 1e-6 * self.resolution:  # float32 in OccupancyGrid
            raise ValueError(f'map resolutions differ: {self.resolution} vs {other.resolution}')
        dc = (other.origin[0] - self.origin[0]) / self.resolution
        dr = (other.origin[1] - self.origin[1]) / self.resolution
        if abs(dc - round(dc)) > 0.01 or abs(dr - round(dr)) > 0.01:
            raise ValueError(f'map cells are not aligned: origins {self.origin} and {other.origin} differ by '
                             f'({dc:.3f}, {dr:.3f}) cells')
        return int(round(dr)), int(round(dc))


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
    """The map_server picture as uint8 (first row = highest y): 254 free, 0 occupied, 205 unknown."""
    return map_files.map_to_image(grid.data)


def save_map_server(grid, stem):
    """Write STEM.pgm and STEM.yaml as ROS map_saver does (alandr.mapping.map_files.save_map); returns the paths."""
    yml = map_files.save_map(grid.data, grid.resolution, grid.origin, stem, creator='alandr.figures.grid')
    return yml.parent / (pathlib.Path(stem).name + '.pgm'), yml


def load_map_server(yaml_path):
    """Read a map_server YAML + PGM into an OccupancyMap (alandr.mapping.map_files.load_map: map_server's rules);
    MapFileError (a ValueError) names the file and the field."""
    m = map_files.load_map(yaml_path)
    return OccupancyMap(m.grid, m.resolution, m.origin[:2])
