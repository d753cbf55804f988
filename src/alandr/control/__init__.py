# SPDX-License-Identifier: BSD-3-Clause
"""Path following: the report's PD law, a pursuit law without overshoot, safety stop, progress, logs (ROS-free)."""
