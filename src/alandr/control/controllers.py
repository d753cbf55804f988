# SPDX-License-Identifier: BSD-3-Clause
"""The controller factory: the follower named by FollowerParams.controller (its own module, so that
path_controller, the base class, does not import the followers built on it)."""
from alandr.control.path_controller import FollowerParams
from alandr.control.pd_follower import PdFollower
from alandr.control.pursuit_follower import PursuitFollower

CONTROLLERS = {'pd': PdFollower, 'pursuit': PursuitFollower}


def make_controller(path, final_yaw=None, params=None, robot=None, handover=None, clearance=None):
    """The controller named by params.controller for this path; `handover` (the previous path's
    PathController.handover(), or None) lets it continue that motion (path_controller's plan switches); `clearance`
    (per waypoint, m beyond the robot's radius) limits the speed profile."""
    params = params if params is not None else FollowerParams()
    params.validate()
    controller = CONTROLLERS[params.controller]
    return controller(path, final_yaw=final_yaw, params=params, robot=robot, handover=handover, clearance=clearance)
