# SPDX-License-Identifier: BSD-3-Clause
"""Randomised delivery trials (ROS-free): seeds, per-trial records, aggregation into results.json, report.md and the
report's Figures 17-20 style tracking plots. The ROS side is alandr.tools.run_trials."""
