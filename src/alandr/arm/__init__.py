# SPDX-License-Identifier: BSD-3-Clause
"""The UR3 arm's ROS-free core: screw-axis kinematics, the UR3 model, IK, reachability and trajectories."""
