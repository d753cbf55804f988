# SPDX-License-Identifier: BSD-3-Clause
"""ROS wrappers: the only modules of the package that import rospy, tf2_ros or message types."""
