# SPDX-License-Identifier: BSD-3-Clause
"""Global planning: inflated costmap, A*, path post-processing and footprint-checked docking (ROS-free)."""
