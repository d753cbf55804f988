# SPDX-License-Identifier: BSD-3-Clause
"""ROS-free helpers for mapping runs (issue 3): a waypoint route driver."""
