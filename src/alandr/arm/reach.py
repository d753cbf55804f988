# SPDX-License-Identifier: BSD-3-Clause
"""Reachability with the suction cup pointing down, grasp poses and the camera pose over a block.

Tool-down poses. "Cup pointing down" means the tool frame's x axis (the approach axis) is -z of ur3_base_link;
the remaining freedom is the yaw psi of the tool's y axis, (cos psi, sin psi, 0).

Analytic tool-down reach (``ToolDownReach``), derived from the UR3 structure of the screw axes (joint 1 vertical,
joints 2-4 parallel and horizontal, joint 5 perpendicular to them, joint 6 along the approach axis):
1. with the cup vertical, joint 6's axis is vertical and crosses the (horizontal) wrist-2 axis at W = P + d6 z - e y
   (P = cup tip, d6 = 0.1133 m from the wrist-2 axis to the tip, e = 6.6 mm: the tip's offset from the wrist-3 axis
   along the tool's y axis);
2. the wrist-2 axis lies at the lateral offset d4 = 0.1121 m from the plane of joints 2-4, so the horizontal
   distance r6 of W from joint 1's axis must be >= d4, and W lies rho6 = sqrt(r6^2 - d4^2) from the base axis in
   that plane;
3. the wrist-2 axis is horizontal in the arm plane, so the wrist-1 axis is d5 = 0.0854 m from W either way along
   it: rho4 = rho6 +- d5, at W's height;
4. the shoulder (height h1 = 0.1089 m) reaches it with the upper arm a2 = 0.2437 m and forearm a3 = 0.2133 m:
   D = |(rho4, z_W - h1)| in [D_min, a2 + a3], D_min set by the elbow limit; the shoulder angle from the vertical,
   gamma - delta (gamma = the wrist's angle from the vertical, delta = the elbow triangle's angle at the
   shoulder), within the shoulder limit; joints 1, 4, 5, 6 have a full turn and never bind.
``margin_m`` is the smallest slack of these conditions in metres (angles times a2); > 0 means reachable. The
screw axes' sub-millimetre offsets are ignored here; ``reachable_by_ik`` is the exact answer and the tests check
that the two agree away from the boundary.

Grasping a block. The block (edge 0.05 m, on the floor, so its top face is 0.05 m up) is graspable from a base
pose if its top face is tool-down reachable, so is the pre-grasp point ``approach_height_m`` above it and the
camera pose over it, and the block stands clear of the robot's footprint. ``in_report_grasp_region`` is the
report's rule of thumb (0.2-0.375 m from the UR3 base, bearing within +-130 deg of forward).

Camera over the block (the report's Eq. 4, P = [-cos(theta) / 2, sin(theta) / 2, 0.2], made consistent): the
report put the camera 0.5 m out at the block's bearing and 0.2 m above its arm base, in a frame whose x axis
pointed backwards. Here the camera goes straight above the block's expected position (bearing theta = atan2(y, x)
of the block in ur3_base_link, at the block's own distance, not 0.5 m, which is beyond the reach at floor level),
``camera_height_m`` = 0.2 m above the top face, optical axis straight down, so the block is at the image centre and
the view (+-0.115 m at 0.2 m for a 60 deg lens) covers the block's position uncertainty. The image's x axis is
tangential, (sin theta, -cos theta, 0), which puts the camera's 0.045 m offset from the cup axis radially outward:
the cup tip is then 0.045 m nearer the base than the camera and 0.157 m above the top face.
"""
import dataclasses
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np

from alandr.arm.ik import IKParams, IKSolver


def tool_down_rotation(yaw):
    """Rotation of the tool frame with its x (approach) axis along -z and its y axis at ``yaw`` about z.

    >>> (tool_down_rotation(0.0) + 0.0).round(6).tolist()
    [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]]
    """
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[0.0, c, s], [0.0, s, -c], [-1.0, 0.0, 0.0]])


def tool_down_pose(position, yaw):
    """4 x 4 tool pose: cup tip at ``position`` (ur3_base_link), pointing down, tool y axis at ``yaw``."""
    T = np.eye(4)
    T[:3, :3] = tool_down_rotation(yaw)
    T[:3, 3] = position
    return T


def camera_down_pose(position, image_x_yaw):
    """4 x 4 camera optical frame pose looking straight down from ``position``, image x axis at ``image_x_yaw``."""
    c, s = math.cos(image_x_yaw), math.sin(image_x_yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]]
    T[:3, 3] = position
    return T


@dataclasses.dataclass(frozen=True)
class ReachParams:
    """Grasp and camera geometry; lengths in m."""

    block_size_m: float = 0.05
    approach_height_m: float = 0.05     # pre-grasp point above the top face
    camera_height_m: float = 0.20       # camera above the top face when looking at a block
    footprint_clearance_m: float = 0.03  # block (circumscribed circle) to footprint rectangle
    report_min_distance_m: float = 0.2
    report_max_distance_m: float = 0.375
    report_max_bearing_rad: float = math.radians(130.0)


class ToolDownReach:
    """Analytic reach test for tool-down poses of a UR-structured arm (see the module docstring)."""

    def __init__(self, model):
        S = model.S_list
        w = S[:3].T
        q = np.cross(w, S[3:].T)                      # a point of each joint axis (v = -w x q)
        ex, ez = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
        layout = [ez, ex, ex, ex, ez, ex]
        if not all(abs(abs(float(wi @ li)) - 1.0) < 1e-9 for wi, li in zip(w, layout)):
            raise ValueError('tool-down reach: the screw axes do not have the UR3 layout (z, x, x, x, z, x)')
        self.model = model
        self.axis1_xy = q[0, :2].copy()
        self.h1 = float(q[1, 2])
        self.a2 = float(q[2, 2] - q[1, 2])
        self.a3 = float(q[3, 2] - q[2, 2])
        self.d5 = float(q[5, 2] - q[3, 2])
        self.d4 = float(q[4, 0] - q[0, 0])
        self.d6 = float(model.M[0, 3] - q[4, 0])
        self.e = float(model.M[1, 3] - q[5, 1])
        lim = model.limits
        self.shoulder_max = min(-lim.lower[1], lim.upper[1])
        elbow_max = min(-lim.lower[2], lim.upper[2], math.pi)
        self.d_min = math.sqrt(self.a2 ** 2 + self.a3 ** 2 + 2 * self.a2 * self.a3 * math.cos(elbow_max))
        self.d_max = self.a2 + self.a3

    def margin_m(self, position, yaw):
        """Smallest slack (m) of the reach conditions for the tool-down pose (position, yaw); > 0: reachable."""
        x, y, z = (float(v) for v in position)
        wx = x - self.e * math.cos(yaw) - self.axis1_xy[0]
        wy = y - self.e * math.sin(yaw) - self.axis1_xy[1]
        r6 = math.hypot(wx, wy)
        lateral = r6 - self.d4
        if lateral < 0:
            return lateral
        rho6 = math.sqrt(r6 * r6 - self.d4 * self.d4)
        dz = z + self.d6 - self.h1
        best = -math.inf
        for rho4 in (rho6 + self.d5, rho6 - self.d5):
            D = math.hypot(rho4, dz)
            slack = min(self.d_max - D, D - self.d_min)
            if D > 1e-9:
                gamma = math.atan2(abs(rho4), dz)
                cos_delta = (self.a2 ** 2 + D * D - self.a3 ** 2) / (2 * self.a2 * D)
                delta = math.acos(min(1.0, max(-1.0, cos_delta)))
                slack = min(slack, (self.shoulder_max - abs(gamma - delta)) * self.a2)
            best = max(best, slack)
        return min(best, lateral)

    def best_yaw(self, position, yaws=16):
        """(yaw, margin) maximising the margin over ``yaws`` evenly spaced tool yaws (the cup is round)."""
        candidates = [2 * math.pi * k / yaws - math.pi for k in range(yaws)]
        margins = [self.margin_m(position, yaw) for yaw in candidates]
        k = int(np.argmax(margins))
        return candidates[k], margins[k]

    def reachable(self, position, yaw=None):
        """True if the cup can point down at ``position`` (with that yaw, or with some yaw if None)."""
        margin = self.margin_m(position, yaw) if yaw is not None else self.best_yaw(position)[1]
        return margin > 0.0

    def height_intervals(self, x, y, z_min=-0.5, z_max=0.8, step_m=0.002):
        """[(z_low, z_high), ...]: heights (ur3_base_link) where the cup can point down at (x, y), some yaw."""
        zs = np.arange(z_min, z_max + step_m / 2, step_m)
        ok = [self.reachable((x, y, z)) for z in zs]
        intervals, start = [], None
        for z, flag in zip(zs, ok):
            if flag and start is None:
                start = z
            if not flag and start is not None:
                intervals.append((float(start), float(z - step_m)))
                start = None
        if start is not None:
            intervals.append((float(start), float(zs[-1])))
        return intervals


def reachable_by_ik(solver: IKSolver, position, yaw, q_seed=None):
    """The exact test: IK for the tool-down pose (position, yaw). Returns the IKResult."""
    seed = solver.model.home if q_seed is None else q_seed
    return solver.solve(tool_down_pose(position, yaw), seed)


@dataclasses.dataclass
class GraspCheck:
    """Whether a block is graspable from where the arm stands, and why not."""

    graspable: bool
    reasons: List[str]
    block_in_ur3: np.ndarray                 # top-face centre in ur3_base_link
    distance_m: float                        # horizontal, from joint 1's axis
    bearing_rad: float                       # from the UR3 base's x axis (forward)
    grasp_pose: np.ndarray                   # tool pose on the top face
    approach_pose: np.ndarray                # tool pose approach_height_m above it
    camera_tool_pose: np.ndarray             # tool pose that puts the camera over the block
    in_report_region: bool


class GraspPlanner:
    """Grasp, approach and look poses for a block, and whether they are reachable from a base pose."""

    def __init__(self, model, robot, params: ReachParams = ReachParams(), ik_params: IKParams = IKParams()):
        self.model = model
        self.robot = robot
        self.params = params
        self.reach = ToolDownReach(model)
        self.solver = IKSolver(model, ik_params)
        x, y, z, yaw = robot.ur3_base_pose
        self._T_base_ur3 = np.array([[math.cos(yaw), -math.sin(yaw), 0, x], [math.sin(yaw), math.cos(yaw), 0, y],
                                     [0, 0, 1, z], [0, 0, 0, 1]])
        self._T_ur3_base = np.linalg.inv(self._T_base_ur3)

    def world_to_ur3(self, point_world, base_pose):
        """A world point seen from ur3_base_link, base_link at base_pose = (x, y, yaw) on the floor."""
        bx, by, byaw = base_pose
        c, s = math.cos(byaw), math.sin(byaw)
        dx, dy = point_world[0] - bx, point_world[1] - by
        in_base = np.array([c * dx + s * dy, -s * dx + c * dy, point_world[2], 1.0])
        return (self._T_ur3_base @ in_base)[:3]

    def ur3_to_base(self, point_ur3):
        return (self._T_base_ur3 @ np.append(np.asarray(point_ur3, dtype=float), 1.0))[:3]

    def bearing(self, point_ur3):
        """(distance, bearing) of a point from joint 1's axis in ur3_base_link."""
        dx, dy = point_ur3[0] - self.reach.axis1_xy[0], point_ur3[1] - self.reach.axis1_xy[1]
        return math.hypot(dx, dy), math.atan2(dy, dx)

    def grasp_yaw(self, point_ur3):
        """Tool yaw over a block at bearing theta: theta + pi/2, the yaw of the camera pose (no wrist turn between)."""
        return self.bearing(point_ur3)[1] + math.pi / 2

    def camera_pose_over(self, point_ur3, height_m=None):
        """(tool pose, camera pose) putting the camera straight above point_ur3 (see the module docstring)."""
        h = self.params.camera_height_m if height_m is None else height_m
        theta = self.bearing(point_ur3)[1]
        T_cam = camera_down_pose(np.asarray(point_ur3, dtype=float) + (0.0, 0.0, h), theta - math.pi / 2)
        return T_cam @ np.linalg.inv(self.model.camera_in_tool), T_cam

    def survey_camera_pose(self, aim_ur3, radius_m=0.2, height_m=0.4):
        """(tool pose, camera pose) of an oblique survey look: the camera radius_m out from joint 1's axis towards
        aim_ur3 (a point on the floor or a top face, ur3_base_link), height_m above the UR3 base, its optical axis
        through aim_ur3, the image x axis horizontal (no roll).

        >>> from alandr.arm.ur3 import load_ur3
        >>> from alandr.robot import load_robot
        >>> g = GraspPlanner(load_ur3(), load_robot())
        >>> T_tool, T_cam = g.survey_camera_pose((0.9, 0.0, -0.19))
        >>> ok = g.solver.solve(T_tool, g.model.home).success
        >>> [round(float(v), 3) for v in T_cam[:3, 3]], round(float(T_cam[2, 2]), 2), ok
        ([0.2, 0.0, 0.4], -0.64, True)
        """
        aim = np.asarray(aim_ur3, dtype=float)
        bearing = math.atan2(aim[1] - self.reach.axis1_xy[1], aim[0] - self.reach.axis1_xy[0])
        position = np.array([self.reach.axis1_xy[0] + radius_m * math.cos(bearing),
                             self.reach.axis1_xy[1] + radius_m * math.sin(bearing), height_m])
        z = aim - position
        if np.linalg.norm(z[:2]) < 1e-6:
            raise ValueError(f'survey look: aim point {aim.tolist()} is (nearly) under the camera')
        z /= np.linalg.norm(z)
        x = np.cross(z, (0.0, 0.0, 1.0))
        x /= np.linalg.norm(x)
        T_cam = np.eye(4)
        T_cam[:3, 0], T_cam[:3, 1], T_cam[:3, 2], T_cam[:3, 3] = x, np.cross(z, x), z, position
        return T_cam @ np.linalg.inv(self.model.camera_in_tool), T_cam

    def base_to_ur3_matrix(self):
        """4 x 4 pose of ur3_base_link in base_link (the robot's mount)."""
        return self._T_base_ur3.copy()

    def in_report_grasp_region(self, point_ur3):
        """The report's rule: 0.2-0.375 m from the UR3 base, bearing within +-130 deg of forward."""
        distance, bearing = math.hypot(point_ur3[0], point_ur3[1]), math.atan2(point_ur3[1], point_ur3[0])
        p = self.params
        return (p.report_min_distance_m <= distance <= p.report_max_distance_m
                and abs(bearing) <= p.report_max_bearing_rad)

    def footprint_gap_m(self, point_base, radius):
        """Distance from a circle (centre in base_link, radius) to the footprint rectangle (< 0: overlap)."""
        x0, y0, x1, y1 = self.robot.footprint
        dx = max(x0 - point_base[0], 0.0, point_base[0] - x1)
        dy = max(y0 - point_base[1], 0.0, point_base[1] - y1)
        return math.hypot(dx, dy) - radius

    def check_block(self, block_xy_world, base_pose, exact=False) -> GraspCheck:
        """Is the block (on the floor at block_xy_world) graspable from base_pose = (x, y, yaw)?

        exact=False uses the analytic reach test (fast: for searching base poses); exact=True runs the IK on the
        grasp, approach and camera poses (what the arm will do).
        """
        p = self.params
        top = self.world_to_ur3((block_xy_world[0], block_xy_world[1], p.block_size_m), base_pose)
        distance, bearing = self.bearing(top)
        yaw = self.grasp_yaw(top)
        grasp = tool_down_pose(top, yaw)
        approach = tool_down_pose(top + (0.0, 0.0, p.approach_height_m), yaw)
        camera_tool, _ = self.camera_pose_over(top)
        reasons = []
        centre_base = self.ur3_to_base(top)
        gap = self.footprint_gap_m(centre_base, p.block_size_m / math.sqrt(2))
        if gap < p.footprint_clearance_m:
            reasons.append(f'block {gap:.3f} m from the footprint (needs {p.footprint_clearance_m:.3f} m)')
        camera_yaw = math.atan2(camera_tool[1, 1], camera_tool[0, 1])
        for name, T, tool_yaw in (('grasp', grasp, yaw), ('approach', approach, yaw),
                                  ('camera', camera_tool, camera_yaw)):
            if exact:
                result = self.solver.solve(T, self.model.home)
                if not result.success:
                    reasons.append(f'{name} pose unreachable: {result.reason}')
            else:
                margin = self.reach.margin_m(T[:3, 3], tool_yaw)
                if margin <= 0:
                    reasons.append(f'{name} pose unreachable (analytic margin {margin:.3f} m)')
        return GraspCheck(not reasons, reasons, top, distance, bearing, grasp, approach, camera_tool,
                          self.in_report_grasp_region(top))

    def graspable_base_poses(self, block_xy_world, xs: Sequence[float], ys: Sequence[float],
                             yaws: Sequence[float], exact=False) -> List[Tuple[float, float, float]]:
        """Base poses (x, y, yaw) on the grid xs * ys * yaws from which the block is graspable."""
        return [(float(x), float(y), float(yaw)) for x in xs for y in ys for yaw in yaws
                if self.check_block(block_xy_world, (x, y, yaw), exact=exact).graspable]

    def place_pose(self, point_ur3, clearance_m=0.01, yaw: Optional[float] = None):
        """Tool pose holding the block (cup on its top face) with its bottom clearance_m above point_ur3."""
        top = np.asarray(point_ur3, dtype=float) + (0.0, 0.0, self.params.block_size_m + clearance_m)
        return tool_down_pose(top, self.grasp_yaw(top) if yaw is None else yaw)
