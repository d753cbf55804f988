# SPDX-License-Identifier: BSD-3-Clause
"""ROS-free simulator core: world files, lidar ray caster, ODE physics, random placement and the step loop."""
