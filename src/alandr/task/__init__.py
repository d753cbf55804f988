# SPDX-License-Identifier: BSD-3-Clause
"""The delivery mission as an explicit, ROS-free state machine (report's Figure 1)."""
