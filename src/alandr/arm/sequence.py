# SPDX-License-Identifier: BSD-3-Clause
"""The arm's goals as ROS-free sequences: joints, tool pose, look, pick, place, release (the report's Grasp Block
and Release Block modules).

The sequencer talks to the world through a port (the node implements it with ROS; tests with fakes):

    port.joints() -> (6,)                            current joint angles
    port.execute(traj: JointTrajectory) -> (ok, reason)   send set-points, wait until the arm has settled
    port.locate(plane_normal, plane_offset) -> (found, point_camera (3,) or None, message)
    port.set_suction(on) -> None
    port.wait_suction(expected: bool, timeout_s) -> bool   the suction sensor reads `expected` within timeout
    port.expired() -> bool                          the goal's deadline has passed (or it was preempted)
    port.phase(name) -> None                         feedback

Points are given in base_link (x, y; z where it matters) and converted to ur3_base_link with the robot's mount.
Survey (``survey``): the camera 0.4 m above the UR3 base, looking obliquely at a point up to ~1.3 m away.
Pick (``pick``):
1. check that the block at the expected point is graspable (GraspPlanner.check_block, exact IK on the grasp,
   approach and camera poses, and clear of the footprint): if not, "unreachable" BEFORE any motion;
2. look: the camera straight above the expected point (GraspPlanner.camera_pose_over); 3. locate the blob on the
   plane of the top face (z = block size above the floor), back to ur3_base_link with FK of the joints (the arm is
   at rest), "no blob" if none; check the located block again ("unreachable");
4. approach 0.05 m above the top face, enable the suction, descend on a straight line to ``press_m`` below the
   top face (slowly), wait for the suction sensor ("suction not confirmed": release, lift, fail);
5. lift on a straight line to the approach pose and go to the transit configuration (the block still held, or
   "suction not confirmed").
Place (``place``): IK for a pose ``place_approach_m`` above the target and for the place pose (the block's bottom
``place_clearance_m`` above the surface point) - "unreachable" before any motion; move, descend, release, wait
for the sensor to read False, lift, transit. ``release``: the report's release configuration, then release.
Every failure says why in ``Outcome.reason``: one of REASONS.

Example (with the fakes of test/python/test_arm_sequence.py): see that test.
"""
import dataclasses
import math
from typing import Optional

import numpy as np

from alandr.arm.reach import GraspPlanner, tool_down_pose
from alandr.arm.trajectory import cartesian_line, plan_joint_trajectory, time_parametrize
from alandr.vision.blob import plane_in_camera

UNREACHABLE, NO_BLOB, SUCTION, TIMEOUT, INVALID, PREEMPTED = (
    'unreachable', 'no blob', 'suction not confirmed', 'timeout', 'invalid goal', 'preempted')
REASONS = (UNREACHABLE, NO_BLOB, SUCTION, TIMEOUT, INVALID, PREEMPTED)


@dataclasses.dataclass
class SequenceParams:
    dt_s: float = 0.05                  # s between set-points
    speed_scale: float = 1.0            # of the joint velocity limits, free moves
    descend_speed_scale: float = 0.25   # straight-line descents and lifts
    press_m: float = 0.002              # the cup goes this far below the expected top face
    suction_timeout_s: float = 1.0      # s for the sensor to confirm a grasp or a release
    place_clearance_m: float = 0.01     # block bottom above the place point at release
    place_approach_m: float = 0.06      # height of the pose above the place pose
    lift_m: float = 0.05                # straight lift after grasping (to the approach height)
    max_locate_shift_m: float = 0.08    # a located block farther than this from the expected point: not ours
    survey_radius_m: float = 0.2        # SURVEY: camera this far out from joint 1's axis towards the aim point
    survey_height_m: float = 0.4        # SURVEY: camera this high above the UR3 base (0.64 m above the floor)


@dataclasses.dataclass
class Outcome:
    success: bool
    reason: str = ''                    # '' or one of REASONS
    message: str = ''
    block_ur3: Optional[np.ndarray] = None   # pick: the located top-face centre in ur3_base_link


def _fail(reason, message):
    return Outcome(False, reason, message)


class ArmSequencer:
    """Runs one goal at a time through a port (see the module docstring)."""

    def __init__(self, planner: GraspPlanner, port, params: SequenceParams = None):
        self.planner = planner
        self.model = planner.model
        self.solver = planner.solver
        self.port = port
        self.params = params or SequenceParams()

    # ------------------------------------------------------------------------------------------------ helpers
    def _move_to(self, q_goal, phase, speed_scale=None):
        if self.port.expired():
            return _fail(TIMEOUT, f'deadline passed before "{phase}"')
        self.port.phase(phase)
        q0 = self.port.joints()
        traj = plan_joint_trajectory(q0, q_goal, self.model.limits, self.params.dt_s,
                                     speed_scale=speed_scale or self.params.speed_scale)
        ok, why = self.port.execute(traj)
        return Outcome(True) if ok else _fail(TIMEOUT if 'timeout' in why else PREEMPTED, f'{phase}: {why}')

    def _line_to(self, T_goal, phase):
        if self.port.expired():
            return _fail(TIMEOUT, f'deadline passed before "{phase}"')
        self.port.phase(phase)
        waypoints, why = cartesian_line(self.solver, self.port.joints(), T_goal)
        if waypoints is None:
            return _fail(UNREACHABLE, f'{phase}: {why}')
        traj = time_parametrize(waypoints, self.model.limits, self.params.dt_s, self.params.descend_speed_scale)
        ok, why = self.port.execute(traj)
        return Outcome(True) if ok else _fail(TIMEOUT if 'timeout' in why else PREEMPTED, f'{phase}: {why}')

    def _ik(self, T, seed, what):
        result = self.solver.solve(T, seed)
        if not result.success:
            return None, _fail(UNREACHABLE, f'{what} pose: {result.reason}')
        return result.q, None

    def to_ur3(self, point_base):
        return self.planner.world_to_ur3(point_base, (0.0, 0.0, 0.0))

    # ---------------------------------------------------------------------------------------------------- goals
    def move_joints(self, q_goal):
        q = np.asarray(q_goal, dtype=float)
        if q.shape != (6,) or not np.all(np.isfinite(q)):
            return _fail(INVALID, f'need 6 finite joint angles, got {list(np.ravel(q))}')
        if not self.model.limits.within(q):
            return _fail(UNREACHABLE, f'joints {np.round(q, 3).tolist()} outside the limits')
        return self._move_to(q, 'joints')

    def move_pose(self, T_ur3_tool):
        q, failure = self._ik(T_ur3_tool, self.port.joints(), 'tool')
        return failure or self._move_to(q, 'pose')

    def look(self, point_base):
        """Camera straight above the block expected at point_base (x, y; on the floor)."""
        top = self.to_ur3((point_base[0], point_base[1], self.planner.params.block_size_m))
        T_tool, _ = self.planner.camera_pose_over(top)
        q, failure = self._ik(T_tool, self.port.joints(), 'look')
        return failure or self._move_to(q, 'look')

    def survey(self, point_base):
        """Oblique survey look: the camera high over the UR3 base (SequenceParams.survey_*), aimed at the top face of
        a block expected at point_base (x, y on the floor); sees ~1.3 m far (GraspPlanner.survey_camera_pose)."""
        aim = self.to_ur3((point_base[0], point_base[1], self.planner.params.block_size_m))
        try:
            T_tool, _ = self.planner.survey_camera_pose(aim, self.params.survey_radius_m, self.params.survey_height_m)
        except ValueError as err:
            return _fail(INVALID, str(err))
        q, failure = self._ik(T_tool, self.port.joints(), 'survey')
        return failure or self._move_to(q, 'survey')

    def pick(self, point_base):
        p = self.params
        size = self.planner.params.block_size_m
        check = self.planner.check_block(point_base[:2], (0.0, 0.0, 0.0), exact=True)
        if not check.graspable:
            return _fail(UNREACHABLE, '; '.join(check.reasons))
        q_look, failure = self._ik(check.camera_tool_pose, self.port.joints(), 'look')
        if failure:
            return failure
        out = self._move_to(q_look, 'look')
        if not out.success:
            return out
        self.port.phase('locate')
        T_cam = self.model.camera_pose(self.port.joints())
        top_z = float(check.block_in_ur3[2])
        n, d = plane_in_camera(T_cam, top_z)
        found, point_cam, message = self.port.locate(n, d)
        if not found:
            return _fail(NO_BLOB, message)
        top = (T_cam @ np.append(point_cam, 1.0))[:3]
        top[2] = top_z
        shift = float(np.linalg.norm(top[:2] - check.block_in_ur3[:2]))
        if shift > p.max_locate_shift_m:
            return _fail(NO_BLOB, f'the blob is {shift:.3f} m from the expected block position')
        located = self.planner.ur3_to_base(top)
        check = self.planner.check_block(located[:2], (0.0, 0.0, 0.0), exact=True)
        if not check.graspable:
            return _fail(UNREACHABLE, 'located block: ' + '; '.join(check.reasons))
        yaw = self.planner.grasp_yaw(top)
        q_approach, failure = self._ik(check.approach_pose, self.port.joints(), 'approach')
        if failure:
            return failure
        out = self._move_to(q_approach, 'approach')
        if not out.success:
            return out
        self.port.set_suction(True)
        out = self._line_to(tool_down_pose(top - (0.0, 0.0, p.press_m), yaw), 'descend')
        if not out.success:
            self.port.set_suction(False)
            return out
        self.port.phase('suction')
        grasped = self.port.wait_suction(True, p.suction_timeout_s)
        lift = self._line_to(tool_down_pose(top + (0.0, 0.0, p.lift_m), yaw), 'lift')
        if not grasped:
            self.port.set_suction(False)
            return _fail(SUCTION, f'the suction sensor did not confirm a grasp within {p.suction_timeout_s} s')
        if not lift.success:
            return lift
        out = self._move_to(self.model.transit, 'transit')
        if not out.success:
            return out
        if not self.port.wait_suction(True, 0.0):
            return _fail(SUCTION, 'the block was lost on the way to the transit configuration')
        result = Outcome(True, '', f'picked the block at ({top[0]:.3f}, {top[1]:.3f}) in ur3_base_link '
                         f'({size:.2f} m block)')
        result.block_ur3 = top
        return result

    def place(self, point_base):
        """Put the held block down with its bottom on point_base (x, y, z of the surface in base_link)."""
        p = self.params
        target = self.to_ur3(point_base)
        T_place = self.planner.place_pose(target, p.place_clearance_m)
        T_above = T_place.copy()
        T_above[2, 3] += p.place_approach_m
        q_above, failure = self._ik(T_above, self.port.joints(), 'above the place point')
        if failure:
            return failure
        _, failure = self._ik(T_place, q_above, 'place')
        if failure:
            return failure
        base = self.planner.ur3_to_base(target)
        gap = self.planner.footprint_gap_m(base, self.planner.params.block_size_m / math.sqrt(2))
        if gap < self.planner.params.footprint_clearance_m and point_base[2] < 0.2:
            return _fail(UNREACHABLE, f'place point {gap:.3f} m from the footprint')
        out = self._move_to(q_above, 'above')
        if not out.success:
            return out
        out = self._line_to(T_place, 'lower')
        if not out.success:
            return out
        return self._release_and_leave(lift_to=T_above)

    def release(self):
        out = self._move_to(self.model.release, 'release configuration')
        if not out.success:
            return out
        return self._release_and_leave(lift_to=None)

    def _release_and_leave(self, lift_to):
        p = self.params
        self.port.phase('release')
        self.port.set_suction(False)
        if not self.port.wait_suction(False, p.suction_timeout_s):
            return _fail(SUCTION, f'the suction sensor still reads a block {p.suction_timeout_s} s after release')
        if lift_to is not None:
            out = self._line_to(lift_to, 'lift')
            if not out.success:
                return out
            out = self._move_to(self.model.transit, 'transit')
            if not out.success:
                return out
        return Outcome(True, '', 'released')
