# SPDX-License-Identifier: BSD-3-Clause
"""The report's Figures 17-20 for one trial, from its tracking CSV (alandr.trials.tracking), as PNGs (Agg).

  fig17: actual and desired path moving to the block    (a) x and y against time, (b) the 2-D path
  fig18: the same moving to the drop-off
  fig19: position and orientation error moving to the block   (a) position error, (b) orientation error
  fig20: the same moving to the drop-off
"Desired" is the closest point of the followed path to the true position; "actual" is ground truth. Samples of
different segments (paths) are not joined by lines.
"""
import pathlib

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)
import numpy as np  # noqa: E402

from alandr.trials.tracking import TO_BLOCK, TO_DROPOFF, read_tracking_csv  # noqa: E402

FIGURES = (('fig17', TO_BLOCK, 'path'), ('fig18', TO_DROPOFF, 'path'), ('fig19', TO_BLOCK, 'error'),
           ('fig20', TO_DROPOFF, 'error'))
_LEG_TEXT = {TO_BLOCK: 'moving to the block', TO_DROPOFF: 'moving to the drop-off'}


def _broken(data, mask, column):
    """column[mask] with NaN between segments, so that matplotlib does not join them."""
    values, segments = data[column][mask], data['segment'][mask]
    if len(values) == 0:
        return values
    breaks = np.nonzero(np.diff(segments) != 0)[0] + 1
    return np.insert(values.astype(float), breaks, np.nan)


def _path_figure(data, mask, title):
    t = _broken(data, mask, 'time')
    fig, (ax_xy, ax_path) = plt.subplots(1, 2, figsize=(12, 4.8))
    ax_xy.plot(t, _broken(data, mask, 'desired_x'), 'b--', label='x desired')
    ax_xy.plot(t, _broken(data, mask, 'actual_x'), 'b-', label='x actual')
    ax_xy.plot(t, _broken(data, mask, 'desired_y'), 'r--', label='y desired')
    ax_xy.plot(t, _broken(data, mask, 'actual_y'), 'r-', label='y actual')
    ax_xy.set_xlabel('time (s, sim)')
    ax_xy.set_ylabel('position (m, world)')
    ax_xy.set_title('(a) x and y')
    ax_xy.legend(fontsize='small')
    ax_path.plot(_broken(data, mask, 'desired_x'), _broken(data, mask, 'desired_y'), 'k--', label='desired')
    ax_path.plot(_broken(data, mask, 'actual_x'), _broken(data, mask, 'actual_y'), 'g-', label='actual')
    ax_path.plot(data['actual_x'][mask][:1], data['actual_y'][mask][:1], 'go', label='start')
    ax_path.set_xlabel('x (m)')
    ax_path.set_ylabel('y (m)')
    ax_path.set_aspect('equal', adjustable='datalim')
    ax_path.set_title('(b) 2-D path')
    ax_path.legend(fontsize='small')
    fig.suptitle(title)
    return fig, (ax_xy, ax_path)


def _error_figure(data, mask, title):
    t = _broken(data, mask, 'time')
    fig, (ax_p, ax_o) = plt.subplots(1, 2, figsize=(12, 4.8))
    ax_p.plot(t, _broken(data, mask, 'position_error'), 'm-')
    ax_p.set_xlabel('time (s, sim)')
    ax_p.set_ylabel('position error (m)')
    ax_p.set_title('(a) position error (distance to the path)')
    ax_o.plot(t, np.degrees(_broken(data, mask, 'orientation_error')), 'c-')
    ax_o.set_xlabel('time (s, sim)')
    ax_o.set_ylabel('orientation error (deg)')
    ax_o.set_title('(b) orientation error')
    fig.suptitle(title)
    return fig, (ax_p, ax_o)


def plot_trial(csv_path, out_dir, label):
    """Write <out_dir>/<label>_fig17..fig20.png from a trial tracking CSV; returns the files written (a leg without
    samples gives no figure). ValueError for a missing or malformed CSV."""
    data = read_tracking_csv(csv_path)
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if len(data['time']):
        data['time'] = data['time'] - data['time'][0]
    legs = np.array(data['leg'])
    written = []
    for name, leg, kind in FIGURES:
        mask = legs == leg
        if not mask.any():
            continue
        err = data['position_error'][mask]
        title = (f'{label}: {"actual and desired path" if kind == "path" else "position and orientation error"} '
                 f'{_LEG_TEXT[leg]} (mean {err.mean():.3f} m, max {err.max():.3f} m)')
        fig, axes = (_path_figure if kind == 'path' else _error_figure)(data, mask, title)
        for ax in axes:
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        path = out_dir / f'{label}_{name}.png'
        fig.savefig(path, dpi=80)
        plt.close(fig)
        written.append(path)
    return written
