# SPDX-License-Identifier: BSD-3-Clause
"""Wrist camera renderer: a pinhole camera (no distortion) drawing the true geometry with OpenCV.

The scene is a set of flat convex polygons, each one colour: the floor (the background), the top faces of the
static boxes (walls, obstacles; the table's in its own colour), the top faces of the cylinders (as 16-gons) and
the block's faces that face the camera (its top face in the world file's colour, the others darker). Polygons are
drawn far to near (painter's algorithm on the distance of their centroid), then the block's visible faces (back
faces culled; the top face last, so it owns the shared edges; the block is assumed to be in front of the static
geometry, which holds unless it is under a table), each one:
1. transformed into the camera optical frame (z forward, x right, y down);
2. clipped against the near plane z = near_m (Sutherland-Hodgman), so polygons that reach behind the camera
   still draw correctly;
3. projected with K (u = fx x / z + cx, v = fy y / z + cy, pixel centres at integers, as CameraInfo means) and
   filled with cv2.fillPoly in an image ``supersample`` times larger, which is then averaged down (INTER_AREA):
   fillPoly snaps edges to whole pixels, so this gives edges to 1/supersample px and unbiased centroids.
Then Gaussian noise of std ``noise_std`` grey levels is added. Images are BGR (``bgr8``).

Example (a 0.05 m green square 0.2 m below a camera looking straight down, at the image centre):
    >>> import numpy as np
    >>> cam = CameraRenderer(CameraParams(noise_std=0.0))
    >>> T = np.eye(4); T[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]; T[2, 3] = 0.25
    >>> square = np.array([[-0.025, -0.025, 0.05], [0.025, -0.025, 0.05], [0.025, 0.025, 0.05], [-0.025, 0.025, 0.05]])
    >>> img = cam.render(T, [(square, (0, 200, 0))])
    >>> img.shape, tuple(int(c) for c in img[120, 160]), tuple(int(c) for c in img[10, 10]) == cam.params.floor_bgr
    ((240, 320, 3), (0, 200, 0), True)
"""
import dataclasses
import math
from typing import Sequence, Tuple

import cv2
import numpy as np

from alandr.vision.blob import CameraIntrinsics

_SHIFT = 4     # fillPoly fractional bits


@dataclasses.dataclass
class CameraParams:
    width: int = 320                          # px
    height: int = 240                         # px
    horizontal_fov_rad: float = math.radians(60.0)
    rate_hz: float = 5.0                      # Hz of sim time (the node publishes only while someone listens)
    noise_std: float = 2.0                    # grey levels
    near_m: float = 0.01
    floor_bgr: Tuple[int, int, int] = (150, 150, 150)
    obstacle_bgr: Tuple[int, int, int] = (90, 90, 110)
    table_bgr: Tuple[int, int, int] = (60, 100, 150)
    side_shade: float = 0.2                   # block side faces: colour x this
    # draw at supersample x the resolution, then average (fillPoly snaps edges to whole pixels)
    supersample: int = 3


def clip_plane(points, normal, offset=0.0):
    """Sutherland-Hodgman clip of a polygon (N, 3) to the half-space normal . p >= offset; (M, 3), maybe empty."""
    out = []
    P = np.asarray(points, dtype=float)
    dist = P @ np.asarray(normal, dtype=float) - offset
    for i in range(len(P)):
        j = (i + 1) % len(P)
        if dist[i] >= 0:
            out.append(P[i])
        if (dist[i] >= 0) != (dist[j] >= 0):
            s = dist[i] / (dist[i] - dist[j])
            out.append(P[i] + s * (P[j] - P[i]))
    return np.array(out).reshape(-1, 3)


def clip_near(points_camera, near_m):
    """Clip a polygon (N, 3) in the optical frame to z >= near_m."""
    return clip_plane(points_camera, (0.0, 0.0, 1.0), near_m)


class CameraRenderer:
    """Renders polygons (world frame) seen from a camera pose T_world_camera (optical frame)."""

    def __init__(self, params: CameraParams = None):
        self.params = params or CameraParams()
        p = self.params
        if p.width <= 0 or p.height <= 0 or not 0 < p.horizontal_fov_rad < math.pi:
            raise ValueError(f'camera: need width, height > 0 and 0 < fov < pi, got {p.width} x {p.height}, '
                             f'{p.horizontal_fov_rad}')
        self.intrinsics = CameraIntrinsics.from_fov(p.horizontal_fov_rad, p.width, p.height)
        k = self.intrinsics
        # side planes of the view frustum, 2 px outside the image: x >= z (u_min - cx) / fx etc.
        u0, u1 = (-2.5 - k.cx) / k.fx, (p.width + 1.5 - k.cx) / k.fx
        v0, v1 = (-2.5 - k.cy) / k.fy, (p.height + 1.5 - k.cy) / k.fy
        self._frustum = [(1.0, 0.0, -u0), (-1.0, 0.0, u1), (0.0, 1.0, -v0), (0.0, -1.0, v1)]
        self._noise = None

    def project(self, points_camera):
        return self.intrinsics.project(points_camera)

    def render(self, T_world_camera, polygons: Sequence, rng=None):
        """BGR image (height, width, 3) uint8 of the polygons [(corners (N, 3) world, bgr[, layer]), ...] on the floor.

        Layer 0 (the default) is drawn far to near; higher layers after it, each in the given order (a convex
        object's visible faces, whose shared edges would otherwise go to whichever face is drawn last).
        """
        p = self.params
        S = max(1, int(p.supersample))
        image = np.empty((p.height * S, p.width * S, 3), np.uint8)
        image[:] = p.floor_bgr
        T = np.asarray(T_world_camera, dtype=float)
        R_cw = T[:3, :3].T                    # rigid inverse (np.linalg.inv is slow on a loaded BLAS)
        t_cw = -R_cw @ T[:3, 3]
        drawn = []
        for index, item in enumerate(polygons):
            corners, colour = item[0], item[1]
            layer = item[2] if len(item) > 2 else 0
            C = np.asarray(corners, dtype=float) @ R_cw.T + t_cw
            C = clip_near(C, p.near_m)
            for plane in self._frustum:
                if len(C) < 3:
                    break
                C = clip_plane(C, plane)
            if len(C) < 3:
                continue
            distance = float(np.linalg.norm(C.mean(axis=0)))
            drawn.append(((layer, -distance if layer == 0 else index), C, colour))
        drawn.sort(key=lambda item: item[0])
        scale = float(1 << _SHIFT)
        limit = 1e5    # keep fillPoly's integer coordinates sane for points just past the near plane
        for _, C, colour in drawn:
            # pixel (u, v) covers [u - 0.5, u + 0.5]; in the S x image, u maps to (u + 0.5) S - 0.5
            uv = np.clip((self.project(C) + 0.5) * S - 0.5, -limit, limit)
            pts = np.round(uv * scale).astype(np.int32).reshape(-1, 1, 2)
            cv2.fillPoly(image, [pts], tuple(int(c) for c in colour), lineType=cv2.LINE_8, shift=_SHIFT)
        if S > 1:
            image = cv2.resize(image, (p.width, p.height), interpolation=cv2.INTER_AREA)
        if p.noise_std > 0:
            rng = rng or np.random.default_rng()
            if self._noise is None or self._noise[0] != p.noise_std:
                # a bank of noise frames drawn once; each image takes one, shifted by a random offset (cheap)
                bank = np.round(rng.normal(0.0, p.noise_std, (4,) + image.shape)).astype(np.int16)
                self._noise = (p.noise_std, bank)
            bank = self._noise[1]
            noise = np.roll(bank[rng.integers(len(bank))], int(rng.integers(image.size)))
            image = np.clip(image.astype(np.int16) + noise, 0, 255).astype(np.uint8)
        return image


def box_top(x, y, yaw, sx, sy, z_top):
    """Corners (4, 3) of the top face of a box centred at (x, y) with heading yaw, sizes sx, sy."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = [(-sx / 2, -sy / 2), (sx / 2, -sy / 2), (sx / 2, sy / 2), (-sx / 2, sy / 2)]
    return np.array([(x + c * a - s * b, y + s * a + c * b, z_top) for a, b in local])


def block_faces(position, R, size, colour_bgr, camera_position, side_shade=0.2, layer=1):
    """[(corners (4, 3), bgr, layer)] of the block faces turned towards the camera, the top face (normal nearest
    +z) last and in colour_bgr, the others shaded."""
    R = np.asarray(R, dtype=float)
    p = np.asarray(position, dtype=float)
    h = size / 2.0
    top = int(np.argmax(np.abs(R[2, :])))
    faces = []
    for k in range(3):
        for sign in (1.0, -1.0):
            n = sign * R[:, k]
            centre = p + h * n
            if float((np.asarray(camera_position) - centre) @ n) <= 0:
                continue
            a, b = R[:, (k + 1) % 3] * h, R[:, (k + 2) % 3] * h
            corners = np.array([centre - a - b, centre + a - b, centre + a + b, centre - a + b])
            is_top = k == top and sign * R[2, k] > 0
            colour = colour_bgr if is_top else tuple(int(c * side_shade) for c in colour_bgr)
            faces.append((corners, colour, layer, is_top))
    faces.sort(key=lambda face: face[3])
    return [face[:3] for face in faces]
