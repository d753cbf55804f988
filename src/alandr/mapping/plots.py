# SPDX-License-Identifier: BSD-3-Clause
"""Pictures of a mapping run (ROS-free): the occupancy map, and the SLAM trajectory against ground truth.

Example:
    >>> import numpy as np, tempfile, os
    >>> grid = np.full((4, 6), -1, dtype=np.int8); grid[1, 2] = 100; grid[2, 2] = 0
    >>> d = tempfile.mkdtemp()
    >>> save_map_png(grid, os.path.join(d, 'map.png'))
    >>> stats = save_trajectory_png([(0, 0, 0), (1, 0, 0)], [(0, 0.01, 0), (1, 0.02, 0)], os.path.join(d, 't.png'))
    >>> round(stats['max_position_error_m'], 3)
    0.02
"""
import math

import numpy as np


def save_map_png(data, path):
    """Writes an occupancy array (rows = y up, nav_msgs convention: -1 unknown, 0..100) as a grey PNG, north up."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    a = np.asarray(data, dtype=np.int16)
    img = np.full(a.shape, 205, dtype=np.uint8)
    img[(a >= 0) & (a < 50)] = 254
    img[a >= 50] = 0
    plt.imsave(path, img[::-1], cmap='gray', vmin=0, vmax=255)


def save_trajectory_png(slam, truth, path, title='SLAM vs ground truth'):
    """Plots [(x, y, yaw)] tracks (world frame) and returns error statistics of slam against truth (same length)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    s = np.asarray(slam, dtype=float).reshape(-1, 3)
    t = np.asarray(truth, dtype=float).reshape(-1, 3)
    if len(s) != len(t):
        raise ValueError('slam has %d poses, truth %d' % (len(s), len(t)))
    pos = np.hypot(s[:, 0] - t[:, 0], s[:, 1] - t[:, 1]) if len(s) else np.zeros(0)
    yaw = np.abs(np.arctan2(np.sin(s[:, 2] - t[:, 2]), np.cos(s[:, 2] - t[:, 2]))) if len(s) else np.zeros(0)
    stats = {'poses': int(len(s)),
             'max_position_error_m': float(pos.max()) if len(pos) else 0.0,
             'rmse_position_m': float(math.sqrt(np.mean(pos ** 2))) if len(pos) else 0.0,
             'max_yaw_error_deg': float(np.degrees(yaw.max())) if len(yaw) else 0.0}
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    ax[0].plot(t[:, 0], t[:, 1], 'k-', label='ground truth')
    ax[0].plot(s[:, 0], s[:, 1], 'r--', label='SLAM (world -> map -> odom -> base_link)')
    ax[0].set_aspect('equal')
    ax[0].set_xlabel('x (m)')
    ax[0].set_ylabel('y (m)')
    ax[0].legend(loc='best', fontsize=8)
    ax[0].set_title(title)
    ax[1].plot(pos * 100.0, label='position error (cm)')
    ax[1].plot(np.degrees(yaw), label='yaw error (deg)')
    ax[1].set_xlabel('sample')
    ax[1].legend(loc='best', fontsize=8)
    ax[1].set_title('max %.1f cm, %.2f deg' % (stats['max_position_error_m'] * 100, stats['max_yaw_error_deg']))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return stats
