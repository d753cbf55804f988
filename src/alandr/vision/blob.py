# SPDX-License-Identifier: BSD-3-Clause
"""Colour-blob detection and back-projection onto a known plane: the core of V-REP's blobTo3dPosition, in OpenCV.

Steps (``locate_blob``):
1. convert the image to HSV and threshold it to the block's colour (``BlobParams``; hue wraps at 180 in OpenCV);
2. open (remove speckle noise) then close (bridge thin occluders and holes) the mask with elliptic kernels;
3. take the largest external contour (with any fragment within merge_distance_px of it: a face cut in two by an
   occluder); fill its convex hull, so thin occluders crossing the face or bites out of its outline do not bias
   the centroid; the centroid is the hull's first moments m10/m00, m01/m00 (sub-pixel);
4. cast rays through the pinhole model (fx, fy, cx, cy as in sensor_msgs/CameraInfo K, no distortion) and
   intersect them with the plane n . X = d given in the camera optical frame (z forward, x right, y down) - for
   the wrist camera, the block's top face: X = d r / (n . r). The 3-D point is the area centroid of the hull
   back-projected onto the plane, which is the face's true centre even when the plane is seen at an angle
   (perspective moves the image centroid off the projected centre: ~1 px at 12 deg of tilt); for a plane parallel
   to the image it equals the back-projected image centroid.
No blob, a blob below ``min_area_px`` or a ray that misses the plane give ``found = False`` with the reason;
the detector never guesses a position.
"""
import dataclasses
import math
from typing import Optional, Tuple

import cv2
import numpy as np


@dataclasses.dataclass(frozen=True)
class BlobParams:
    """HSV thresholds (OpenCV scale: H 0-180, S and V 0-255) and morphology, defaults for the green block."""

    hsv_lower: Tuple[int, int, int] = (45, 100, 50)
    hsv_upper: Tuple[int, int, int] = (75, 255, 255)
    open_kernel_px: int = 3
    close_kernel_px: int = 7
    min_area_px: float = 20.0
    merge_distance_px: float = 12.0     # fragments this close to the largest blob are part of it

    def __post_init__(self):
        if len(self.hsv_lower) != 3 or len(self.hsv_upper) != 3:
            raise ValueError('blob: hsv_lower and hsv_upper need 3 values (H, S, V)')
        if self.open_kernel_px < 0 or self.close_kernel_px < 0 or self.min_area_px < 0:
            raise ValueError('blob: kernel sizes and min_area_px must be >= 0')

    @classmethod
    def for_rgb(cls, rgb, hue_tolerance=15, min_saturation=100, min_value=50, **kwargs):
        """Thresholds around the hue of an RGB colour, e.g. the world file's block colour [0, 200, 0].

        >>> BlobParams.for_rgb([0, 200, 0]).hsv_lower, BlobParams.for_rgb([0, 200, 0]).hsv_upper
        ((45, 100, 50), (75, 255, 255))
        """
        pixel = np.uint8([[list(rgb)]])
        hue = int(cv2.cvtColor(pixel, cv2.COLOR_RGB2HSV)[0, 0, 0])
        return cls((hue - hue_tolerance, min_saturation, min_value), (hue + hue_tolerance, 255, 255), **kwargs)


@dataclasses.dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole model of sensor_msgs/CameraInfo (K = [fx 0 cx; 0 fy cy; 0 0 1]), image size in pixels."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @classmethod
    def from_camera_info_k(cls, K, width, height):
        """From CameraInfo's row-major K (9 numbers)."""
        K = [float(k) for k in K]
        if len(K) != 9 or K[0] <= 0 or K[4] <= 0:
            raise ValueError(f'camera: K must be 9 numbers with fx, fy > 0, got {K!r}')
        return cls(K[0], K[4], K[2], K[5], int(width), int(height))

    @classmethod
    def from_fov(cls, horizontal_fov_rad, width, height):
        """Square pixels, principal point at the image centre (how the simulator's camera is specified)."""
        f = (width / 2.0) / math.tan(horizontal_fov_rad / 2.0)
        return cls(f, f, (width - 1) / 2.0, (height - 1) / 2.0, int(width), int(height))

    @property
    def K(self):
        return [self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0]

    def project(self, points_camera):
        """Pixel coordinates (N, 2) of 3-D points (N, 3) in the optical frame (z > 0 in front)."""
        P = np.atleast_2d(np.asarray(points_camera, dtype=float))
        return np.stack([self.fx * P[:, 0] / P[:, 2] + self.cx, self.fy * P[:, 1] / P[:, 2] + self.cy], axis=1)

    def ray(self, u, v):
        """Direction (x, y, 1) of the ray through pixel (u, v) in the optical frame."""
        return np.array([(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0])


@dataclasses.dataclass
class BlobResult:
    """found: a blob was seen and its centre back-projected. Otherwise ``reason`` says why; no position is given."""

    found: bool
    reason: str
    centroid_px: Optional[Tuple[float, float]] = None    # (u, v), sub-pixel: the blob's image centroid
    area_px: float = 0.0                                 # area of the largest blob's filled hull
    centre_px: Optional[Tuple[float, float]] = None      # (u, v): projection of point_camera (perspective-corrected)
    point_camera: Optional[np.ndarray] = None            # 3-D face centre in the camera optical frame, m
    touches_border: bool = False                         # the blob is cut by the image border: centroid biased
    mask: Optional[np.ndarray] = dataclasses.field(default=None, repr=False)


def threshold(image, params: BlobParams = BlobParams(), encoding='bgr8'):
    """Binary mask (uint8 0/255) of the pixels within the HSV range, after opening and closing."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f'blob: need an 8-bit 3-channel image, got shape {image.shape} dtype {image.dtype}')
    if encoding not in ('bgr8', 'rgb8'):
        raise ValueError(f'blob: encoding must be bgr8 or rgb8, got {encoding!r}')
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV if encoding == 'bgr8' else cv2.COLOR_RGB2HSV)
    lo, hi = params.hsv_lower, params.hsv_upper
    if lo[0] < 0 or hi[0] > 179:      # the hue range wraps around red
        a = cv2.inRange(hsv, (lo[0] % 180, lo[1], lo[2]), (179, hi[1], hi[2]))
        b = cv2.inRange(hsv, (0, lo[1], lo[2]), (hi[0] % 180, hi[1], hi[2]))
        mask = cv2.bitwise_or(a, b)
    else:
        mask = cv2.inRange(hsv, tuple(lo), tuple(hi))
    if params.open_kernel_px > 1:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (params.open_kernel_px,) * 2)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    if params.close_kernel_px > 1:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (params.close_kernel_px,) * 2)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
    return mask


def largest_blob(mask, min_area_px=0.0, merge_distance_px=12.0):
    """(centroid (u, v), area, touches_border, hull (N, 2)) of the largest blob's filled convex hull, or None.

    Fragments within merge_distance_px of the largest contour's hull (pieces of the face cut apart by an occluder
    the closing did not bridge) belong to the blob.
    """
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    areas = [cv2.contourArea(c) for c in contours]
    order = np.argsort(areas)[::-1]
    largest = contours[order[0]]
    hull = cv2.convexHull(largest)
    members = [largest]
    for k in order[1:]:
        piece = cv2.convexHull(contours[k]).reshape(-1, 2)
        gap = -max(cv2.pointPolygonTest(hull, (float(x), float(y)), True) for x, y in piece)
        if gap <= merge_distance_px:
            members.append(contours[k])
    if len(members) > 1:
        hull = cv2.convexHull(np.concatenate(members))
    filled = np.zeros_like(mask)
    cv2.drawContours(filled, [hull], -1, 255, thickness=cv2.FILLED)
    moments = cv2.moments(filled, binaryImage=True)
    if moments['m00'] < max(min_area_px, 1.0):
        return None
    x, y, w, h = cv2.boundingRect(hull)
    touches = x <= 0 or y <= 0 or x + w >= mask.shape[1] or y + h >= mask.shape[0]
    centroid = (moments['m10'] / moments['m00'], moments['m01'] / moments['m00'])
    return centroid, float(moments['m00']), touches, hull.reshape(-1, 2).astype(float)


def plane_centroid(polygon_px, intrinsics: CameraIntrinsics, plane_normal, plane_offset):
    """Area centroid (3-D, camera frame) of an image polygon back-projected onto the plane n . X = d, or None."""
    n = np.asarray(plane_normal, dtype=float)
    norm = float(np.linalg.norm(n))
    n, d = n / norm, float(plane_offset) / norm
    rays = np.column_stack([(polygon_px[:, 0] - intrinsics.cx) / intrinsics.fx,
                            (polygon_px[:, 1] - intrinsics.cy) / intrinsics.fy, np.ones(len(polygon_px))])
    denom = rays @ n
    if len(polygon_px) < 3 or np.any(np.abs(denom) < 1e-12) or np.any(d / denom <= 0):
        return None
    points = rays * (d / denom)[:, None]
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    a, b = points @ e1, points @ e2
    a1, b1 = np.roll(a, -1), np.roll(b, -1)
    cross = a * b1 - a1 * b                           # shoelace formula
    area = cross.sum() / 2.0
    if abs(area) < 1e-12:
        return None
    ca = ((a + a1) * cross).sum() / (6.0 * area)
    cb = ((b + b1) * cross).sum() / (6.0 * area)
    return d * n + ca * e1 + cb * e2


def back_project(u, v, intrinsics: CameraIntrinsics, plane_normal, plane_offset):
    """The point where the ray through pixel (u, v) meets the plane n . X = d (camera optical frame), or None.

    >>> cam = CameraIntrinsics(300.0, 300.0, 160.0, 120.0, 320, 240)
    >>> back_project(190.0, 120.0, cam, (0, 0, 1), 0.2).round(6).tolist()   # plane 0.2 m in front
    [0.02, 0.0, 0.2]
    """
    n = np.asarray(plane_normal, dtype=float)
    r = intrinsics.ray(u, v)
    denom = float(n @ r)
    if abs(denom) < 1e-12:
        return None
    t = float(plane_offset) / denom
    if t <= 0:
        return None
    return t * r


def plane_in_camera(T_frame_camera, height_m, normal_in_frame=(0.0, 0.0, 1.0)):
    """(n, d) in the camera optical frame of the plane {X : n_f . X = height} given in another frame (e.g. the
    horizontal plane z = height of the block's top face in ur3_base_link), from the camera's pose in that frame.

    >>> T = np.eye(4); T[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]; T[2, 3] = 0.3   # looking straight down
    >>> n, d = plane_in_camera(T, 0.1)
    >>> (n.round(6) + 0.0).tolist(), round(d, 6)
    ([0.0, 0.0, -1.0], -0.2)
    """
    T = np.asarray(T_frame_camera, dtype=float)
    n_f = np.asarray(normal_in_frame, dtype=float)
    n_c = T[:3, :3].T @ n_f
    return n_c, float(height_m - n_f @ T[:3, 3])


def locate_blob(image, intrinsics: CameraIntrinsics, plane_normal, plane_offset, params: BlobParams = BlobParams(),
                encoding='bgr8', keep_mask=False) -> BlobResult:
    """Find the largest blob of the block's colour and back-project its centroid onto the plane n . X = d.

    The result's point_camera is in the optical frame of the camera (z forward, x right, y down), metres.
    """
    if image.shape[0] != intrinsics.height or image.shape[1] != intrinsics.width:
        raise ValueError(f'blob: image is {image.shape[1]} x {image.shape[0]}, camera info says '
                         f'{intrinsics.width} x {intrinsics.height}')
    mask = threshold(image, params, encoding)
    blob = largest_blob(mask, params.min_area_px, params.merge_distance_px)
    kept = mask if keep_mask else None
    if blob is None:
        return BlobResult(False, f'no blob: no region of at least {params.min_area_px:g} px in the colour range',
                          mask=kept)
    (u, v), area, touches, hull = blob
    point = plane_centroid(hull, intrinsics, plane_normal, plane_offset)
    if point is None:
        return BlobResult(False, 'no blob position: the blob does not back-project onto the plane in front of the '
                          'camera', (u, v), area, None, None, touches, kept)
    centre = intrinsics.project(point[None])[0]
    return BlobResult(True, 'found', (u, v), area, (float(centre[0]), float(centre[1])), point, touches, kept)
