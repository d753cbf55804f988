# SPDX-License-Identifier: BSD-3-Clause
"""ALANDR: ROS-free cores (sim, planning, control, arm, vision, task) and their ROS wrappers (nodes)."""
