# SPDX-License-Identifier: BSD-3-Clause
"""plot_tracking: turn a follower tracking CSV into PNG plots like the report's Figures 17-20.

    rosrun alandr plot_tracking TRACK.csv [--out TRACK.png] [--title TEXT] [--separate]

Panels: (a) x and y against time, desired (the closest path point) dashed and actual solid; (b) the 2-D path;
(c) position error (distance to the path) against time; (d) orientation error against time. One PNG with the four
panels (default: the CSV's name with .png), and with --separate also TRACK_xy.png, TRACK_path.png,
TRACK_position_error.png and TRACK_orientation_error.png. Prints the files written and the mean and max position
error. Exits non-zero with a message for a missing or malformed CSV.
"""
import argparse
import pathlib
import sys

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)
import numpy as np  # noqa: E402

from alandr.control.tracking_log import read_csv  # noqa: E402


def _xy(ax, d):
    ax.plot(d['time'], d['desired_x'], 'b--', label='x desired')
    ax.plot(d['time'], d['actual_x'], 'b-', label='x actual')
    ax.plot(d['time'], d['desired_y'], 'r--', label='y desired')
    ax.plot(d['time'], d['actual_y'], 'r-', label='y actual')
    ax.set_xlabel('time (s)')
    ax.set_ylabel('position (m)')
    ax.set_title('x and y path')
    ax.legend(fontsize='small')


def _path(ax, d):
    ax.plot(d['desired_x'], d['desired_y'], 'k--', label='desired')
    ax.plot(d['actual_x'], d['actual_y'], 'g-', label='actual')
    ax.plot(d['actual_x'][:1], d['actual_y'][:1], 'go', label='start')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_title('2-D path')
    ax.legend(fontsize='small')


def _position(ax, d):
    ax.plot(d['time'], d['position_error'], 'm-')
    ax.set_xlabel('time (s)')
    ax.set_ylabel('position error (m)')
    ax.set_title('position error (distance to the path)')


def _orientation(ax, d):
    ax.plot(d['time'], np.degrees(d['orientation_error']), 'c-')
    ax.set_xlabel('time (s)')
    ax.set_ylabel('orientation error (deg)')
    ax.set_title('orientation error')


PANELS = (('xy', _xy), ('path', _path), ('position_error', _position), ('orientation_error', _orientation))


def plot(csv_path, out=None, title=None, separate=False):
    """Write the PNG(s); returns the list of files written."""
    csv_path = pathlib.Path(csv_path)
    data = read_csv(csv_path)
    if len(data['time']) == 0:
        raise ValueError(f'{csv_path}: no rows')
    out = pathlib.Path(out) if out else csv_path.with_suffix('.png')
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    for ax, (_, draw) in zip(axes.ravel(), PANELS):
        draw(ax, data)
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or csv_path.stem)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    written = [out]
    if separate:
        for name, draw in PANELS:
            fig, ax = plt.subplots(figsize=(6, 4.5))
            draw(ax, data)
            ax.grid(True, alpha=0.3)
            fig.tight_layout()
            path = out.with_name(f'{out.stem}_{name}.png')
            fig.savefig(path, dpi=90)
            plt.close(fig)
            written.append(path)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('csv', help='tracking CSV written by follower_node (~log_dir)')
    parser.add_argument('--out', help='PNG file (default: the CSV name with .png)')
    parser.add_argument('--title', help='figure title')
    parser.add_argument('--separate', action='store_true', help='also one PNG per panel')
    args = parser.parse_args(argv)
    try:
        written = plot(args.csv, args.out, args.title, args.separate)
        data = read_csv(args.csv)
    except (OSError, ValueError) as err:
        print(f'plot_tracking: {err}', file=sys.stderr)
        return 1
    for path in written:
        print(f'wrote {path}')
    err = data['position_error']
    print(f'position error: mean {np.mean(err):.4f} m, max {np.max(err):.4f} m over {len(err)} samples')
    return 0


if __name__ == '__main__':
    sys.exit(main())
