# SPDX-License-Identifier: BSD-3-Clause
"""Desired vs actual path log of one run, written as CSV (the data of the report's Figures 17-20).

Each row: time, the desired point (the closest point of the path polyline to the robot), the actual pose, the
position error (distance to the path polyline), the orientation error (actual heading minus the path's direction
at that point, wrapped to [-pi, pi)), the current target point and the command.
"""
import csv
import math

import numpy as np

from alandr.planning import polyline

COLUMNS = ('time', 'desired_x', 'desired_y', 'actual_x', 'actual_y', 'actual_yaw', 'position_error',
           'orientation_error', 'target_x', 'target_y', 'v', 'omega', 'state')


class TrackingLog:
    """Rows of one run along `path` ((N, 2) array).

    >>> log = TrackingLog([(0.0, 0.0), (2.0, 0.0)])
    >>> log.add(0.5, (1.0, 0.1, 0.2))
    >>> row = log.rows[0]; round(row['position_error'], 3), round(row['orientation_error'], 3), row['desired_x']
    (0.1, 0.2, 1.0)
    """

    def __init__(self, path):
        self.path = polyline.as_path(path)
        self.rows = []

    def add(self, time, pose, command=None, target=None):
        x, y, yaw = (float(v) for v in pose)
        dist, q, _, _, tangent = polyline.project(self.path, (x, y))
        if len(self.path) == 1:
            tangent = yaw
        tx, ty = (target if target is not None else (math.nan, math.nan))
        self.rows.append({
            'time': float(time), 'desired_x': float(q[0]), 'desired_y': float(q[1]), 'actual_x': x, 'actual_y': y,
            'actual_yaw': yaw, 'position_error': float(dist),
            'orientation_error': polyline.wrap_angle(yaw - tangent),
            'target_x': float(tx), 'target_y': float(ty),
            'v': float(command.v) if command is not None else math.nan,
            'omega': float(command.omega) if command is not None else math.nan,
            'state': command.state if command is not None else ''})

    def summary(self):
        """Mean and max position error (m) and the run time (s)."""
        if not self.rows:
            return {'samples': 0, 'mean_position_error': math.nan, 'max_position_error': math.nan, 'duration': 0.0}
        err = np.array([r['position_error'] for r in self.rows])
        return {'samples': len(err), 'mean_position_error': float(err.mean()),
                'max_position_error': float(err.max()),
                'duration': self.rows[-1]['time'] - self.rows[0]['time']}

    def write_csv(self, file_path):
        with open(file_path, 'w', newline='') as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS)
            writer.writeheader()
            for row in self.rows:
                writer.writerow({k: (f'{v:.6f}' if isinstance(v, float) else v) for k, v in row.items()})


def read_csv(file_path):
    """Columns of a tracking CSV as a dict of numpy arrays ('state' as a list); ValueError names a missing column."""
    with open(file_path, newline='') as f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS[:8] if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f'{file_path}: not a tracking log, missing column(s) {", ".join(missing)}')
        rows = list(reader)
    out = {}
    for c in reader.fieldnames:
        if c == 'state':
            out[c] = [r[c] for r in rows]
        else:
            try:
                out[c] = np.array([float(r[c]) if r[c] not in ('', None) else math.nan for r in rows])
            except ValueError as err:
                raise ValueError(f'{file_path}: column {c}: {err}') from err
    return out
