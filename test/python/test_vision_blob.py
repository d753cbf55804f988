# SPDX-License-Identifier: BSD-3-Clause
"""Blob detection and back-projection (alandr.vision.blob) on synthetic wrist-camera images.

The renderer below (tests only) draws the block's top face - a 0.05 m square - as seen through a pinhole camera,
4x supersampled and averaged down (anti-aliased edges), on a grey floor, then adds Gaussian pixel noise, speckle
and thin dark occluders crossing the face (cables, the cup's rim) as partial occlusion.
"""
import doctest
import math

import cv2
import numpy as np
import pytest

from alandr.vision import blob as blob_module
from alandr.vision.blob import BlobParams, CameraIntrinsics, back_project, locate_blob, plane_in_camera

CAMERA = CameraIntrinsics.from_fov(math.radians(60), 320, 240)
BLOCK_SIZE = 0.05
GREEN_BGR = (0, 200, 0)


def _rot(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    if axis == 'x':
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 'y':
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def render(centre_cam, R_cam_face, rng, noise_sigma=6.0, occluders=2, speckle=200, supersample=4):
    """Image (bgr8) of the square top face centred at centre_cam, its axes R_cam_face (columns), in the camera."""
    half = BLOCK_SIZE / 2
    corners = np.array([centre_cam + R_cam_face @ np.array([sx, sy, 0.0]) * half
                        for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    pixels = CAMERA.project(corners)
    big = np.full((CAMERA.height * supersample, CAMERA.width * supersample, 3), (110, 110, 115), np.uint8)
    # pixel (u, v) covers [u - 0.5, u + 0.5]: the supersampled image has sub-pixel centres at (k + 0.5) / s - 0.5
    poly = np.round(((pixels + 0.5) * supersample - 0.5) * 16).astype(np.int32)
    cv2.fillPoly(big, [poly], GREEN_BGR, lineType=cv2.LINE_8, shift=4)
    image = cv2.resize(big, (CAMERA.width, CAMERA.height), interpolation=cv2.INTER_AREA).astype(float)
    image += rng.normal(0, noise_sigma, image.shape)
    ys, xs = rng.integers(0, CAMERA.height, speckle), rng.integers(0, CAMERA.width, speckle)
    image[ys, xs] = rng.integers(0, 256, (speckle, 3))
    centre_px = CAMERA.project(centre_cam[None])[0]
    side_px = CAMERA.fx * BLOCK_SIZE / centre_cam[2]
    for _ in range(occluders):     # a thin dark bar through the face, 1-3 px wide
        angle = rng.uniform(0, math.pi)
        offset = rng.uniform(-0.3, 0.3) * side_px
        d = np.array([math.cos(angle), math.sin(angle)])
        mid = centre_px + offset * np.array([-d[1], d[0]])
        a, b = mid - 2 * side_px * d, mid + 2 * side_px * d
        cv2.line(image, tuple(np.round(a).astype(int)), tuple(np.round(b).astype(int)), (30, 30, 30),
                 int(rng.integers(1, 4)))
    return np.clip(image, 0, 255).astype(np.uint8), centre_px


def test_docstring_examples():
    failures, tried = doctest.testmod(blob_module)
    assert tried > 0 and failures == 0


@pytest.mark.parametrize('tilt_deg', [0.0, 12.0])
def test_centroid_and_point_on_noisy_occluded_images(tilt_deg):
    """100 random views: centre within 1 px of the projected face centre, 3-D point within 5 mm.

    Looking straight down (the wrist camera over a block) the blob's image centroid is that centre; seen at an
    angle, the perspective-corrected centre_px is.
    """
    rng = np.random.default_rng(21 if tilt_deg == 0 else 22)
    worst_px, worst_m = 0.0, 0.0
    for _ in range(100):
        height = rng.uniform(0.12, 0.30)                       # camera above the top face, m
        # the camera looks down at the face, tilted about a random horizontal axis; the face turned by yaw
        R_tilt = _rot('z', rng.uniform(0, 2 * math.pi)) @ _rot('x', math.radians(tilt_deg))
        R_face = R_tilt.T @ _rot('z', rng.uniform(0, 2 * math.pi))
        # where the face centre sits in the image: anywhere that keeps the whole face in view
        margin = 0.8 * CAMERA.fx * BLOCK_SIZE / height
        u, v = rng.uniform(margin, CAMERA.width - margin), rng.uniform(margin, CAMERA.height - margin)
        ray = CAMERA.ray(u, v)
        normal = R_tilt.T @ np.array([0.0, 0.0, -1.0])           # face normal (towards the camera), camera frame
        offset = -height                                          # plane n . X = d with d = -height
        centre = ray * (offset / (normal @ ray))
        image, centre_px = render(centre, R_face, rng)
        result = locate_blob(image, CAMERA, normal, offset)
        assert result.found, result.reason
        # the image centroid is the projected centre only for a face parallel to the image; centre_px always
        found_px = result.centroid_px if tilt_deg == 0 else result.centre_px
        err_px = float(np.hypot(*(np.array(found_px) - centre_px)))
        assert np.hypot(*np.subtract(result.centre_px, result.centroid_px)) < (0.5 if tilt_deg == 0 else 5.0)
        err_m = float(np.linalg.norm(result.point_camera - centre))
        worst_px, worst_m = max(worst_px, err_px), max(worst_m, err_m)
        side_px = CAMERA.fx * BLOCK_SIZE / centre[2]
        assert result.area_px == pytest.approx(side_px ** 2, rel=0.25)
        assert not result.touches_border
    assert worst_px <= 1.0, f'worst centroid error {worst_px:.3f} px'
    assert worst_m <= 0.005, f'worst 3-D error {worst_m * 1000:.2f} mm'


def test_no_blob_is_reported_not_guessed():
    rng = np.random.default_rng(3)
    empty, _ = render(np.array([5.0, 5.0, 0.2]), np.eye(3), rng, occluders=0)   # face far outside the view
    result = locate_blob(empty, CAMERA, (0, 0, 1), 0.2)
    assert not result.found and result.point_camera is None and result.reason.startswith('no blob')
    red = np.zeros((240, 320, 3), np.uint8)
    red[100:140, 140:180] = (0, 0, 200)                                          # a red square, bgr
    assert not locate_blob(red, CAMERA, (0, 0, 1), 0.2).found
    tiny = np.full((240, 320, 3), 110, np.uint8)
    tiny[120:123, 160:163] = GREEN_BGR
    assert not locate_blob(tiny, CAMERA, (0, 0, 1), 0.2).found


def test_plane_behind_the_camera_is_not_a_position():
    image, _ = render(np.array([0.0, 0.0, 0.2]), np.eye(3), np.random.default_rng(4), occluders=0)
    result = locate_blob(image, CAMERA, (0, 0, 1), -0.2)
    assert not result.found and result.centroid_px is not None and result.point_camera is None


def test_border_and_encoding_and_colour_params():
    image, _ = render(np.array([0.135, 0.0, 0.2]), np.eye(3), np.random.default_rng(5), occluders=0)
    result = locate_blob(image, CAMERA, (0, 0, 1), 0.2)
    assert result.found and result.touches_border
    rgb = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    assert locate_blob(rgb, CAMERA, (0, 0, 1), 0.2, encoding='rgb8').centroid_px == pytest.approx(result.centroid_px)
    red = np.full((240, 320, 3), 110, np.uint8)
    red[100:140, 140:180] = (0, 0, 200)
    found = locate_blob(red, CAMERA, (0, 0, 1), 0.2, BlobParams.for_rgb([200, 0, 0]))
    assert found.found and found.centroid_px == pytest.approx((159.5, 119.5), abs=0.01)
    with pytest.raises(ValueError, match='camera info'):
        locate_blob(red[:100], CAMERA, (0, 0, 1), 0.2)
    with pytest.raises(ValueError, match='3-channel'):
        locate_blob(red[..., 0], CAMERA, (0, 0, 1), 0.2)


def test_camera_info_round_trip_and_plane_transform():
    cam = CameraIntrinsics.from_camera_info_k(CAMERA.K, 320, 240)
    assert cam == CAMERA
    rng = np.random.default_rng(6)
    for _ in range(20):
        R = _rot('z', rng.uniform(0, 6)) @ _rot('x', math.pi + rng.uniform(-0.3, 0.3))
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.1, 0.4))
        z_plane = rng.uniform(-0.2, 0.05)
        n, d = plane_in_camera(T, z_plane)
        X = back_project(rng.uniform(0, 320), rng.uniform(0, 240), cam, n, d)
        assert X is not None
        assert (T[:3, :3] @ X + T[:3, 3])[2] == pytest.approx(z_plane, abs=1e-12)
