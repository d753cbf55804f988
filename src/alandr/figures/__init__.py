# SPDX-License-Identifier: BSD-3-Clause
"""Figures of a run (ROS-free): occupancy maps, the planned and driven paths, the robot footprint, the block and the
drop-off as rviz would show them, the last scan on the map, localisation and path-tracking errors.

Modules: ``grid`` (OccupancyMap, map_server files, map comparison), ``geometry`` (2-D poses, interpolation,
footprints, scans, errors), ``draw`` (matplotlib Agg pictures), ``mission`` (MissionData: everything a bag holds,
its summary and the set of PNGs). The ROS side (reading a bag) is in ``alandr.tools.render_bag``.
"""
