# SPDX-License-Identifier: BSD-3-Clause
"""blob_detector: the block's colour blob in the wrist camera, back-projected onto the plane of its top face
(alandr.vision.blob.locate_blob, V-REP's blobTo3dPosition). Images are taken only while someone listens or a
blob/locate request waits. Its topics, service, tf and parameters: docs/ros_api.md#blob_detector; docs/arm.md.
"""
import threading

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PointStamped
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String

from alandr.srv import LocateBlob, LocateBlobResponse
from alandr.vision.blob import BlobParams, CameraIntrinsics, locate_blob, plane_in_camera


def _matrix(transform):
    """4 x 4 of a geometry_msgs/Transform."""
    t, q = transform.translation, transform.rotation
    x, y, z, w = q.x, q.y, q.z, q.w
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    T[:3, 3] = (t.x, t.y, t.z)
    return T


class _Listener(rospy.SubscribeListener):
    def __init__(self, callback):
        super().__init__()
        self.callback = callback

    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        self.callback()

    def peer_unsubscribe(self, topic_name, num_peers):
        self.callback()


class BlobDetectorNode:
    def __init__(self):
        color = rospy.get_param('~block_color', [0, 200, 0])
        try:
            self.params = BlobParams.for_rgb(color, int(rospy.get_param('~hue_tolerance', 15)),
                                             int(rospy.get_param('~min_saturation', 100)),
                                             int(rospy.get_param('~min_value', 50)),
                                             min_area_px=float(rospy.get_param('~min_area_px', 20.0)))
        except (TypeError, ValueError) as err:
            raise ValueError(f'~block_color {color!r} / thresholds: {err}') from None
        self.plane_frame = rospy.get_param('~plane_frame', 'base_link')
        self.plane_height = float(rospy.get_param('~plane_height', 0.05))
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self._bridge = None
        self._intrinsics = None
        self._cond = threading.Condition()
        self._latest = None
        self._image_sub = None
        self._requests = 0
        listener = _Listener(self._update_subscription)
        self.point_pub = rospy.Publisher('blob/point', PointStamped, queue_size=5, subscriber_listener=listener)
        self.status_pub = rospy.Publisher('blob/status', String, queue_size=5, subscriber_listener=listener)
        rospy.Subscriber('camera/camera_info', CameraInfo, self._on_info, queue_size=2)
        rospy.Service('blob/locate', LocateBlob, self._on_locate)

    def _update_subscription(self):
        """Subscribe to the images while anyone needs them, else not (no rendering, no transport)."""
        pubs = [getattr(self, name, None) for name in ('point_pub', 'status_pub')]
        with self._cond:
            wanted = self._requests > 0 or any(pub is not None and pub.get_num_connections() > 0 for pub in pubs)
            if wanted and self._image_sub is None:
                self._image_sub = rospy.Subscriber('camera/image_raw', Image, self._on_image, queue_size=2,
                                                   buff_size=2 ** 22)
            elif not wanted and self._image_sub is not None:
                self._image_sub.unregister()
                self._image_sub = None

    def _on_info(self, msg):
        try:
            self._intrinsics = CameraIntrinsics.from_camera_info_k(msg.K, msg.width, msg.height)
        except ValueError as err:
            rospy.logwarn_throttle(5.0, 'blob_detector: camera/camera_info: %s', err)

    def _on_image(self, msg):
        with self._cond:
            self._latest = msg
            self._cond.notify_all()
        if self.point_pub.get_num_connections() or self.status_pub.get_num_connections():
            found, reason, point, _ = self._process(msg, None)
            self.status_pub.publish(String(data=reason))
            if found:
                self.point_pub.publish(point)

    def _plane_from_tf(self, msg):
        tf = self.tf_buffer.lookup_transform(self.plane_frame, msg.header.frame_id, msg.header.stamp,
                                             rospy.Duration(0.5))
        return plane_in_camera(_matrix(tf.transform), self.plane_height)

    def _process(self, msg, plane):
        """(found, reason, PointStamped or None, BlobResult or None) for one image."""
        if self._intrinsics is None:
            return False, 'no camera_info yet', None, None
        if self._bridge is None:
            from cv_bridge import CvBridge
            self._bridge = CvBridge()
        if msg.encoding not in ('bgr8', 'rgb8'):
            return False, f'image encoding {msg.encoding} (need bgr8 or rgb8)', None, None
        image = self._bridge.imgmsg_to_cv2(msg, desired_encoding=msg.encoding)
        try:
            n, d = plane if plane is not None else self._plane_from_tf(msg)
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as err:
            return False, f'tf: {err}', None, None
        try:
            result = locate_blob(image, self._intrinsics, n, d, self.params, encoding=msg.encoding)
        except ValueError as err:
            return False, str(err), None, None
        if not result.found:
            return False, result.reason, None, result
        point = PointStamped()
        point.header = msg.header
        point.point.x, point.point.y, point.point.z = (float(v) for v in result.point_camera)
        return True, 'found', point, result

    def _on_locate(self, req):
        plane = None
        if len(req.plane) == 4:
            plane = (np.array(req.plane[:3]), float(req.plane[3]))
        elif len(req.plane):
            return LocateBlobResponse(found=False, reason=f'plane needs 4 numbers, got {len(req.plane)}')
        asked = rospy.Time.now()
        timeout = req.timeout if req.timeout > 0 else 5.0
        with self._cond:
            self._requests += 1
        self._update_subscription()
        try:
            with self._cond:
                ok = self._cond.wait_for(lambda: self._latest is not None and self._latest.header.stamp >= asked,
                                         timeout)
                msg = self._latest
        finally:
            with self._cond:
                self._requests -= 1
            self._update_subscription()
        if not ok:
            return LocateBlobResponse(found=False, reason=f'no image taken after the request within {timeout} s')
        found, reason, point, result = self._process(msg, plane)
        reply = LocateBlobResponse(found=found, reason=reason)
        if point is not None:
            reply.point = point
        if result is not None and result.centroid_px is not None:
            reply.u, reply.v = result.centroid_px
            reply.area = result.area_px
            reply.touches_border = result.touches_border
        return reply


def main():
    rospy.init_node('blob_detector')
    try:
        BlobDetectorNode()
    except ValueError as err:
        rospy.logfatal('blob_detector: %s', err)
        raise SystemExit(1)
    rospy.spin()
