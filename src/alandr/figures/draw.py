# SPDX-License-Identifier: BSD-3-Clause
"""Pictures of a run with matplotlib's Agg backend (no display), in the map frame, north up, metres.

Colours follow config/alandr.rviz: the map in map_server grey levels (white free, black occupied, grey unknown),
plans green, the driven path (estimate) blue, the scan red; ground truth is drawn black dashed, footprints orange,
the block in its world-file colour, the drop-off tolerance circle magenta, the world's obstacle outlines (for
checking that map and world coincide) thin cyan. Every function writes one PNG and returns its path.
"""
import math

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)
import numpy as np  # noqa: E402

from alandr.figures.geometry import footprint_polygon, transform_points  # noqa: E402
from alandr.figures.grid import map_image  # noqa: E402

PLAN_COLOUR = (25 / 255.0, 200 / 255.0, 0.0)
ESTIMATE_COLOUR = (0.0, 120 / 255.0, 1.0)
SCAN_COLOUR = (1.0, 0.0, 0.0)
FOOTPRINT_COLOUR = (1.0, 0.55, 0.0)
DROPOFF_COLOUR = (0.85, 0.0, 0.85)
OUTLINE_COLOUR = (0.0, 0.65, 0.75)


def _new(figsize=(12, 7.5)):
    fig, ax = plt.subplots(figsize=figsize)
    ax.set_facecolor((48 / 255.0,) * 3)
    return fig, ax


def _save(fig, path, dpi=110):
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return str(path)


def _map(ax, grid, view):
    if grid is not None:
        ax.imshow(map_image(grid), cmap='gray', vmin=0, vmax=255, extent=grid.extent(), origin='upper',
                  interpolation='nearest', zorder=0)
    if view is not None:
        ax.set_xlim(view[0], view[1])
        ax.set_ylim(view[2], view[3])
    ax.set_aspect('equal')
    ax.set_xlabel('x (m, map)')
    ax.set_ylabel('y (m, map)')


def _outlines(ax, outlines):
    for k, poly in enumerate(outlines or []):
        p = np.asarray(poly)
        ax.plot(p[:, 0], p[:, 1], '-', color=OUTLINE_COLOUR, lw=0.7, zorder=2,
                label='world geometry' if k == 0 else None)


def _square(center, size, yaw):
    h = size / 2.0
    return transform_points((center[0], center[1], yaw), [(-h, -h), (h, -h), (h, h), (-h, h), (-h, -h)])


def draw_mission(path, grid, plans=(), truth=None, estimate=None, footprint_poses=(), footprint=None,
                 block_track=None, block_size=0.05, block_colour=(0, 200, 0), dropoff=None, table=None,
                 outlines=(), start=None, view=None, title='mission'):
    """The map with every plan (green), the driven path (estimate blue, ground truth black dashed), the footprint at
    footprint_poses (orange), the block where it started and where it ended (its path while carried dotted), the
    drop-off point with its tolerance (magenta) and the table outline. All inputs in the map frame: plans [(t, (K,
    2))], tracks (N, 4) of t, x, y, yaw, dropoff (x, y, tolerance), table and outlines closed (M, 2) polygons."""
    fig, ax = _new()
    _map(ax, grid, view)
    _outlines(ax, outlines)
    for k, (_, pts) in enumerate(plans):
        p = np.asarray(pts).reshape(-1, 2)
        ax.plot(p[:, 0], p[:, 1], '-', color=PLAN_COLOUR, lw=2.0, alpha=0.8, zorder=3,
                label=f'plans ({len(plans)})' if k == 0 else None)
    for k, pose in enumerate(footprint_poses):
        poly = footprint_polygon(pose[1:4] if len(pose) == 4 else pose, footprint)
        ax.plot(poly[:, 0], poly[:, 1], '-', color=FOOTPRINT_COLOUR, lw=1.0, zorder=4,
                label='footprint' if k == 0 else None)
        nose = (poly[1] + poly[2]) / 2.0
        centre = poly[:4].mean(axis=0)
        ax.plot([centre[0], nose[0]], [centre[1], nose[1]], '-', color=FOOTPRINT_COLOUR, lw=1.0, zorder=4)
    if truth is not None and len(truth):
        ax.plot(truth[:, 1], truth[:, 2], '--', color='k', lw=1.2, zorder=5, label='driven (ground truth)')
    if estimate is not None and len(estimate):
        ax.plot(estimate[:, 1], estimate[:, 2], '-', color=ESTIMATE_COLOUR, lw=1.2, zorder=5,
                label='driven (estimate)')
    if start is not None:
        ax.plot(start[0], start[1], 'o', color=ESTIMATE_COLOUR, ms=6, zorder=6, label='start')
    if table is not None:
        t = np.asarray(table)
        ax.fill(t[:, 0], t[:, 1], facecolor=(0.6, 0.4, 0.2, 0.35), edgecolor=(0.45, 0.3, 0.1), lw=1.2, zorder=2,
                label='table')
    if dropoff is not None:
        circle = plt.Circle((dropoff[0], dropoff[1]), dropoff[2], fill=False, color=DROPOFF_COLOUR, lw=1.5, zorder=6)
        ax.add_patch(circle)
        ax.plot(dropoff[0], dropoff[1], '+', color=DROPOFF_COLOUR, ms=10, mew=2, zorder=6,
                label=f'drop-off ({dropoff[2]:.2f} m)')
    colour = tuple(c / 255.0 for c in block_colour)
    if block_track is not None and len(block_track):
        b = block_track
        ax.plot(b[:, 1], b[:, 2], ':', color=colour, lw=1.2, zorder=6)
        first, last = _square(b[0, 1:3], block_size, b[0, 3]), _square(b[-1, 1:3], block_size, b[-1, 3])
        ax.fill(first[:, 0], first[:, 1], facecolor='none', edgecolor=colour, lw=1.5, zorder=7,
                label='block at start')
        ax.fill(last[:, 0], last[:, 1], facecolor=colour, edgecolor='k', lw=0.8, zorder=7, label='block at end')
    ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.85)
    ax.set_title(title)
    return _save(fig, path)


def draw_scan(path, grid, points, pose, footprint=None, outlines=(), view=None, title='last scan on the map'):
    """The map with a scan's end points (red, map frame) drawn at the estimated pose (footprint orange): the
    report's Figure 15, where map and scan now coincide."""
    fig, ax = _new()
    _map(ax, grid, view)
    _outlines(ax, outlines)
    pts = np.asarray(points).reshape(-1, 2)
    ax.plot(pts[:, 0], pts[:, 1], 's', color=SCAN_COLOUR, ms=1.5, zorder=5, label=f'scan ({len(pts)} returns)')
    if footprint is not None and pose is not None:
        poly = footprint_polygon(pose, footprint)
        ax.plot(poly[:, 0], poly[:, 1], '-', color=FOOTPRINT_COLOUR, lw=1.5, zorder=6, label='robot (estimate)')
        ax.arrow(pose[0], pose[1], 0.3 * math.cos(pose[2]), 0.3 * math.sin(pose[2]), width=0.02,
                 color=FOOTPRINT_COLOUR, zorder=6)
    ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.85)
    ax.set_title(title)
    return _save(fig, path)


def draw_localisation_errors(path, errors, title='estimate vs ground truth'):
    """Position (cm) and heading (deg) error of the estimate over time (errors = geometry.localisation_errors)."""
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax[0].plot(errors['t'], np.asarray(errors['position']) * 100.0, 'm-', lw=1.0)
    ax[0].set_ylabel('position error (cm)')
    ax[0].set_title(f"{title}: mean {errors['mean_position_m'] * 100:.1f} cm, "
                    f"max {errors['max_position_m'] * 100:.1f} cm, "
                    f"max heading {math.degrees(errors['max_heading_rad']):.2f} deg")
    ax[1].plot(errors['t'], np.degrees(errors['heading']), 'c-', lw=1.0)
    ax[1].set_ylabel('heading error (deg)')
    ax[1].set_xlabel('time (s, sim)')
    for a in ax:
        a.grid(True, alpha=0.3)
    return _save(fig, path)


def _gaps(t, gap_s=0.5):
    """Times with NaN wherever the next sample is more than gap_s later, so that lines are not drawn across gaps."""
    t = np.asarray(t, dtype=float).copy()
    if len(t) > 1:
        t[1:][np.diff(t) > gap_s] = np.nan
    return t


def draw_tracking(path, tracking, title='path tracking'):
    """The report's Figures 17-20 for a whole run: x and y against time (closest plan point dashed, driven solid),
    the cross-track error and the heading error against time (tracking = geometry.path_tracking)."""
    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    t = _gaps(tracking['t'])
    ax[0].plot(t, tracking['desired'][:, 0] if len(t) else [], 'b--', lw=1.0, label='x desired')
    ax[0].plot(t, tracking['actual'][:, 0] if len(t) else [], 'b.', ms=1.5, label='x driven')
    ax[0].plot(t, tracking['desired'][:, 1] if len(t) else [], 'r--', lw=1.0, label='y desired')
    ax[0].plot(t, tracking['actual'][:, 1] if len(t) else [], 'r.', ms=1.5, label='y driven')
    ax[0].set_ylabel('position (m)')
    ax[0].legend(fontsize=7, ncol=4)
    ax[0].set_title(f"{title}: {tracking['plans']} plans, cross-track mean "
                    f"{tracking['mean_cross_track_m'] * 100:.1f} cm, max {tracking['max_cross_track_m'] * 100:.1f} cm")
    ax[1].plot(t, np.asarray(tracking['cross_track']) * 100.0, 'm.', ms=1.5)
    ax[1].set_ylabel('cross-track error (cm)')
    ax[2].plot(t, np.degrees(tracking['heading']), 'c.', ms=1.5)
    ax[2].set_ylabel('heading - path direction (deg)')
    ax[2].set_xlabel('time (s, sim; samples while the base moves)')
    for a in ax:
        a.grid(True, alpha=0.3)
    return _save(fig, path)


def draw_map(path, grid, title=None):
    """The map alone (map_server grey levels) with metre axes."""
    fig, ax = _new()
    _map(ax, grid, grid.known_extent())
    if title:
        ax.set_title(title)
    return _save(fig, path)
