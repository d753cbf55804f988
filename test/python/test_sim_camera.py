# SPDX-License-Identifier: BSD-3-Clause
"""Wrist camera renderer (alandr.sim.camera) against the pinhole model, and the blob detector on its images."""
import doctest
import math

import cv2
import numpy as np
import pytest

import alandr.sim.camera as camera_module
from alandr.arm.reach import GraspPlanner, camera_down_pose
from alandr.robot import load_robot
from alandr.sim.camera import CameraParams, CameraRenderer, block_faces, clip_near
from alandr.sim.simulator import SimParams, Simulator
from alandr.sim.world import load_world
from alandr.vision.blob import BlobParams, locate_blob, plane_in_camera

SIZE = 0.05
GREEN_BGR = (0, 200, 0)


def test_doctests():
    assert doctest.testmod(camera_module).failed == 0


def test_intrinsics_are_the_pinhole_model_of_the_field_of_view():
    k = CameraRenderer(CameraParams(width=320, height=240, horizontal_fov_rad=math.radians(60))).intrinsics
    assert k.fx == pytest.approx(160.0 / math.tan(math.radians(30)))
    assert k.fy == k.fx and (k.cx, k.cy) == (159.5, 119.5)


def rot(axis, a):
    c, s = math.cos(a), math.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def random_view(rng, k=CameraRenderer().intrinsics, margin_px=3.0):
    """A camera 0.15-0.3 m above a block's top face, looking down, tilted up to 20 deg, the block off-centre but
    whole in the image (margin_px from the border)."""
    while True:
        block = np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), SIZE / 2])
        T = camera_down_pose((0.0, 0.0, SIZE + rng.uniform(0.15, 0.3)), rng.uniform(-math.pi, math.pi))
        T[:3, :3] = T[:3, :3] @ rot(0, rng.uniform(-0.35, 0.35)) @ rot(1, rng.uniform(-0.35, 0.35))
        R = rot(2, rng.uniform(-math.pi, math.pi))
        corners = np.array([block + R @ (sx * SIZE / 2, sy * SIZE / 2, sz * SIZE / 2)
                            for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        T_cw = np.linalg.inv(T)
        uv = k.project(corners @ T_cw[:3, :3].T + T_cw[:3, 3])
        if np.all(uv >= margin_px) and np.all(uv[:, 0] <= k.width - 1 - margin_px) and \
                np.all(uv[:, 1] <= k.height - 1 - margin_px):
            return T, block, R


def test_the_block_top_face_lands_where_the_pinhole_model_projects_it():
    cam = CameraRenderer(CameraParams(noise_std=0.0))
    k = cam.intrinsics
    rng = np.random.default_rng(3)
    uu, vv = np.meshgrid(np.arange(k.width), np.arange(k.height))
    for _ in range(15):
        T, block, R = random_view(rng)
        faces = block_faces(block, R, SIZE, GREEN_BGR, T[:3, 3])
        image = cam.render(T, faces)
        rendered = np.all(image == GREEN_BGR, axis=2)
        top = [face[0] for face in faces if face[1] == GREEN_BGR][0]
        T_cw = np.linalg.inv(T)
        uv = k.project(top @ T_cw[:3, :3].T + T_cw[:3, 3])
        poly = uv.reshape(-1, 1, 2).astype(np.float32)
        dist = np.array([cv2.pointPolygonTest(poly, (float(u), float(v)), True)
                         for u, v in zip(uu.ravel(), vv.ravel())]).reshape(rendered.shape)
        inside = dist > 0
        # every pixel more than 1 px inside the projected outline is rendered, none more than 1 px outside
        assert np.all(rendered[dist > 1.0]) and not np.any(rendered[dist < -1.0])
        ys, xs = np.nonzero(rendered)
        m = cv2.moments(poly.reshape(-1, 2))
        assert np.hypot(xs.mean() - m['m10'] / m['m00'], ys.mean() - m['m01'] / m['m00']) < 0.3
        assert abs(rendered.sum() - inside.sum()) < 0.05 * inside.sum() + 5


def test_the_blob_detector_finds_the_rendered_top_face_within_5_mm():
    cam = CameraRenderer(CameraParams(noise_std=3.0))
    params = BlobParams.for_rgb((0, 200, 0))
    rng = np.random.default_rng(4)
    errors = []
    for _ in range(50):
        T, block, R = random_view(rng)
        image = cam.render(T, block_faces(block, R, SIZE, GREEN_BGR, T[:3, 3]), rng)
        n, d = plane_in_camera(T, SIZE)
        result = locate_blob(image, cam.intrinsics, n, d, params)
        assert result.found, result.reason
        point_world = (T @ np.append(result.point_camera, 1.0))[:3]
        errors.append(np.linalg.norm(point_world - (block + (0, 0, SIZE / 2))))
    assert max(errors) < 0.005, f'max error {max(errors):.4f} m'


def test_polygons_behind_the_camera_are_clipped():
    P = np.array([[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 0.0, 2.0], [-1.0, 0.0, 2.0]])
    C = clip_near(P, 0.01)
    assert len(C) == 4 and np.all(C[:, 2] >= 0.01 - 1e-12)
    cam = CameraRenderer(CameraParams(noise_std=0.0))
    T = np.eye(4)
    T[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]      # looking along world +x, 5 cm above a table top
    T[:3, 3] = (0.0, 0.0, 0.4)
    table = np.array([[-1.0, -1.0, 0.35], [1.0, -1.0, 0.35], [1.0, 1.0, 0.35], [-1.0, 1.0, 0.35]])
    image = cam.render(T, [(table, (60, 100, 150))])
    assert tuple(image[239, 160]) == (60, 100, 150)      # below the horizon: the table
    assert tuple(image[0, 160]) == cam.params.floor_bgr  # above it: background


def test_the_simulator_camera_sees_the_block_under_the_look_pose():
    sim = Simulator(load_world('worlds/scene1.yaml'), load_robot(), SimParams(seed=5))
    planner = GraspPlanner(sim.ur3, sim.robot)
    block_base = np.array([0.40, -0.1])
    x, y, yaw = sim.physics.base_pose()
    c, s = math.cos(yaw), math.sin(yaw)
    sim.set_block_pose(x + c * block_base[0] - s * block_base[1], y + s * block_base[0] + c * block_base[1], 0.3)
    top = planner.world_to_ur3((block_base[0], block_base[1], SIZE), (0.0, 0.0, 0.0))
    T_tool, _ = planner.camera_pose_over(top)
    sim.servos.hold(planner.solver.solve(T_tool, sim.ur3.home).q)
    sim.step()
    sim.arm_positions = sim.servos.positions.copy()
    image = sim.render_camera()
    k = sim.camera.intrinsics
    T_cam = sim.ur3.camera_pose(sim.arm_positions)
    n, d = plane_in_camera(T_cam, float(top[2]))
    result = locate_blob(image, k, n, d, BlobParams.for_rgb(sim.world.block.color))
    assert result.found, result.reason
    assert np.hypot(result.centroid_px[0] - k.cx, result.centroid_px[1] - k.cy) < 3.0   # at the image centre
    point_ur3 = (T_cam @ np.append(result.point_camera, 1.0))[:3]
    np.testing.assert_allclose(point_ur3, top, atol=0.005)
