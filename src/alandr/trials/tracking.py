# SPDX-License-Identifier: BSD-3-Clause
"""Tracking error of one trial: the driven ground-truth path against each path the follower was given.

A trial drives several paths (a follow_path goal each: the mapping turn, viewpoints, the approach to the block, the
one to the drop-off, replans). Each is a segment: its path (world frame, (N, 2)), the task state when it started
and the ground-truth poses sampled while it ran. The error of a sample is the distance from the true position to
the segment's path polyline (alandr.control.tracking_log.TrackingLog); the orientation error is the true heading
minus the path's direction there. The legs of the report's Figures 17-20 are "to_block" (the paths driven before
the grasp, from the first turn of Initialise on) and "to_dropoff" (after it); see TASK_STATES.
"""
import csv
import math

import numpy as np

from alandr.control.tracking_log import TrackingLog

TO_BLOCK, TO_DROPOFF, OTHER = 'to_block', 'to_dropoff', 'other'
# The task states of alandr.task.delivery in mission order, each with the leg its drives belong to. The ones that
# move the base: Initialise (the mapping turn), SurveyBlock (drives between survey stops outside the block region),
# SearchBlock (base poses around the region), TravelToBlock, ReorientAtBlock, TravelToDropoff, ReorientAtDropoff;
# Grasp, LocateBlock and Release only move the arm. A state missing here would leave its drives out of the figures.
TASK_STATES = (('Initialise', TO_BLOCK), ('SurveyBlock', TO_BLOCK), ('SearchBlock', TO_BLOCK),
               ('TravelToBlock', TO_BLOCK), ('ReorientAtBlock', TO_BLOCK), ('Grasp', TO_BLOCK),
               ('LocateBlock', TO_BLOCK), ('TravelToDropoff', TO_DROPOFF), ('ReorientAtDropoff', TO_DROPOFF),
               ('Release', TO_DROPOFF))
_STATE_LEGS = dict(TASK_STATES)
STILL_SPEED_MPS = 0.02       # slower than this between two samples: the base stands (or turns on the spot)
TURN_RATE_RADPS = 0.05       # a standing base turning faster than this turns in place
CSV_COLUMNS = ('segment', 'leg', 'state', 'time', 'desired_x', 'desired_y', 'actual_x', 'actual_y', 'actual_yaw',
               'position_error', 'orientation_error')


def leg_of_state(state):
    """Which leg of the delivery a task state belongs to.

    >>> leg_of_state('TravelToBlock'), leg_of_state('TravelToDropoff'), leg_of_state('Done')
    ('to_block', 'to_dropoff', 'other')
    """
    return _STATE_LEGS.get(state, OTHER)


class TrialTracking:
    """Segments of one trial.

    >>> t = TrialTracking()
    >>> t.start([(0.0, 0.0), (2.0, 0.0)], 'TravelToBlock', time=0.0)
    >>> t.add(1.0, (1.0, 0.1, 0.0)); t.add(2.0, (1.5, -0.2, 0.0)); t.stop()
    >>> s = t.summary(); round(s['mean_m'], 3), round(s['max_m'], 3), s['samples']
    (0.15, 0.2, 2)
    """

    def __init__(self):
        self.segments = []       # dicts: path (N, 2) array, state, leg, start time, log (TrackingLog)
        self.active = None

    def start(self, path_xy, state, time):
        """A new followed path (world frame); ends the running segment. A path with no points is ignored."""
        self.stop()
        path = np.asarray(path_xy, dtype=float).reshape(-1, 2)
        if len(path) == 0:
            return
        self.active = {'path': path, 'state': state, 'leg': leg_of_state(state), 'time': float(time),
                       'log': TrackingLog(path)}
        self.segments.append(self.active)

    def add(self, time, pose):
        """A ground-truth pose (x, y, yaw) in world at sim time `time`; ignored while no path is being followed."""
        if self.active is not None:
            self.active['log'].add(time, pose)

    def stop(self):
        self.active = None

    def _errors(self, leg=None):
        return np.array([row['position_error'] for s in self.segments if leg is None or s['leg'] == leg
                         for row in s['log'].rows])

    def summary(self, leg=None):
        """{'mean_m', 'max_m', 'samples'} over every sample (of one leg); NaN without samples."""
        err = self._errors(leg)
        if len(err) == 0:
            return {'mean_m': math.nan, 'max_m': math.nan, 'samples': 0}
        return {'mean_m': float(err.mean()), 'max_m': float(err.max()), 'samples': int(len(err))}

    def motion(self):
        """How the base moved while it followed a path: {'following_s', 'still_fraction', 'turning_fraction',
        'mean_speed_mps'}, time-weighted over consecutive samples of each segment. A step slower than STILL_SPEED_MPS
        is standing still (still_fraction); turning_fraction is the part of that time spent turning in place (faster
        than TURN_RATE_RADPS). mean_speed_mps = distance / following_s. NaN fractions and speed without two samples.

        >>> t = TrialTracking()
        >>> t.start([(0.0, 0.0), (2.0, 0.0)], 'TravelToBlock', time=0.0)
        >>> for k, pose in enumerate([(0, 0, 0), (0, 0, 0.5), (0.2, 0, 0.5), (0.4, 0, 0.5), (0.4, 0, 0.5)]):
        ...     t.add(float(k), pose)
        >>> m = t.motion(); m['following_s'], m['still_fraction'], m['turning_fraction'], round(m['mean_speed_mps'], 3)
        (4.0, 0.5, 0.25, 0.1)
        """
        total = still = turning = distance = 0.0
        for segment in self.segments:
            rows = segment['log'].rows
            for a, b in zip(rows, rows[1:]):
                dt = b['time'] - a['time']
                if dt <= 0.0:
                    continue
                step = math.hypot(b['actual_x'] - a['actual_x'], b['actual_y'] - a['actual_y'])
                total += dt
                distance += step
                if step < STILL_SPEED_MPS * dt:
                    still += dt
                    turn = abs(math.remainder(b['actual_yaw'] - a['actual_yaw'], 2.0 * math.pi))
                    turning += dt if turn > TURN_RATE_RADPS * dt else 0.0
        if total <= 0.0:
            return {'following_s': 0.0, 'still_fraction': math.nan, 'turning_fraction': math.nan,
                    'mean_speed_mps': math.nan}
        return {'following_s': total, 'still_fraction': still / total, 'turning_fraction': turning / total,
                'mean_speed_mps': distance / total}

    def leg_summaries(self):
        return {leg: self.summary(leg) for leg in (TO_BLOCK, TO_DROPOFF, OTHER) if self.summary(leg)['samples']}

    def rows(self):
        for k, s in enumerate(self.segments):
            for row in s['log'].rows:
                yield {'segment': k, 'leg': s['leg'], 'state': s['state'],
                       **{c: row[c] for c in CSV_COLUMNS[3:]}}

    def write_csv(self, file_path):
        with open(file_path, 'w', newline='') as f:
            writer = csv.DictWriter(f, fieldnames=CSV_COLUMNS)
            writer.writeheader()
            for row in self.rows():
                writer.writerow({k: (f'{v:.5f}' if isinstance(v, float) else v) for k, v in row.items()})

    def write_paths(self, file_path):
        """The followed paths as CSV rows: segment, leg, state, start time, x, y (one row per path point)."""
        with open(file_path, 'w', newline='') as f:
            writer = csv.writer(f)
            writer.writerow(('segment', 'leg', 'state', 'time', 'x', 'y'))
            for k, s in enumerate(self.segments):
                for x, y in s['path']:
                    writer.writerow((k, s['leg'], s['state'], f'{s["time"]:.3f}', f'{x:.4f}', f'{y:.4f}'))


def read_tracking_csv(file_path):
    """Columns of a trial tracking CSV: dict of numpy arrays ('leg', 'state' as lists); ValueError names the file."""
    with open(file_path, newline='') as f:
        reader = csv.DictReader(f)
        missing = [c for c in CSV_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f'{file_path}: not a trial tracking CSV, missing column(s) {", ".join(missing)}')
        rows = list(reader)
    out = {}
    for c in CSV_COLUMNS:
        if c in ('leg', 'state'):
            out[c] = [r[c] for r in rows]
        else:
            try:
                out[c] = np.array([float(r[c]) for r in rows])
            except ValueError as err:
                raise ValueError(f'{file_path}: column {c}: {err}') from err
    return out
