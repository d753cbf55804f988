# SPDX-License-Identifier: BSD-3-Clause
"""The wrist camera's ROS-free core: OpenCV blob detection and back-projection (V-REP's blobTo3dPosition)."""
