# SPDX-License-Identifier: BSD-3-Clause
"""Is the node behind a topic, an action server or a tf link still there? (task_node's and follower_node's
watchdogs)

A node killed with SIGKILL never unregisters from the master, but the kernel closes its sockets, so each of our
subscribers loses its connection to it at once; a hung node keeps its connections and only goes quiet. So a tf link
counts as lost when the node that last published it has no /tf connection to us any more, or when it has not been
updated for timeout_s of ROS time. Static links (/tf_static) never go stale.
"""
import rospy
import tf2_ros
import yaml


def publisher_connected(subscriber, callerid):
    """Does the rospy Subscriber still hold a connection from the publishing node callerid?"""
    return any(c.callerid_pub == callerid for c in list(subscriber.impl.connections))


def tf_links(buffer):
    """{child: {'parent', 'broadcaster', 'most_recent_transform', ...}} of a tf2 buffer (tf2's frames YAML)."""
    return yaml.load(buffer.all_frames_as_yaml(), Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader)) or {}


def _ancestors(frames, frame):
    chain = [frame]
    while frame in frames and frames[frame].get('parent') not in (None, '', *chain):
        frame = frames[frame]['parent']
        chain.append(frame)
    return chain


def stale_tf_link(frames, target, source, now_s, timeout_s, connected=None):
    """Why the tf chain between target and source is lost ('' while it is not): its first link (from source up,
    then from target up) that has not been updated for more than timeout_s at now_s, or whose last publisher is
    gone (connected(callerid) false). frames: tf_links(buffer); a frame missing from it is no fault (not yet
    published: the caller's lookup says so).

    >>> frames = {'odom': {'parent': 'map', 'broadcaster': '/slam_node', 'most_recent_transform': 10.0},
    ...           'base_link': {'parent': 'odom', 'broadcaster': '/sim_node', 'most_recent_transform': 14.9},
    ...           'world': {'parent': 'map', 'broadcaster': '/slam_node', 'most_recent_transform': 0.0}}
    >>> stale_tf_link(frames, 'world', 'base_link', 15.0, 3.0)
    'tf map -> odom: no update for 5.0 s (last from /slam_node; ~tf_stale_timeout_s 3.0 s)'
    >>> stale_tf_link(frames, 'world', 'base_link', 12.0, 3.0, connected=lambda who: who != '/slam_node')
    'tf map -> odom: its publisher /slam_node went away (no /tf connection; last update 2.0 s ago)'
    >>> stale_tf_link(frames, 'world', 'base_link', 12.0, 3.0)
    ''
    """
    up_source, up_target = _ancestors(frames, source), _ancestors(frames, target)
    links = [f for f in up_source if f not in up_target] + [f for f in up_target if f not in up_source]
    for child in links:
        link = frames.get(child)
        if not link or not link.get('parent'):
            continue
        last = float(link.get('most_recent_transform') or 0.0)
        if last <= 0.0:
            continue                    # static
        who = str(link.get('broadcaster', ''))
        age = now_s - last
        name = f"tf {link['parent']} -> {child}"
        if connected is not None and who.startswith('/') and not connected(who):
            return f'{name}: its publisher {who} went away (no /tf connection; last update {age:.1f} s ago)'
        if timeout_s > 0 and age > timeout_s:
            return f'{name}: no update for {age:.1f} s (last from {who}; ~tf_stale_timeout_s {timeout_s:.1f} s)'
    return ''


def tf_fault(buffer, listener, target, source, timeout_s):
    """stale_tf_link for a tf2_ros Buffer fed by the TransformListener listener, at the current ROS time."""
    return stale_tf_link(tf_links(buffer), target, source, rospy.get_time(), timeout_s,
                         lambda who: publisher_connected(listener.tf_sub, who))


class TfWatch:
    """tf_fault of one chain, cheap enough for every control cycle. tf_links parses the buffer's whole frame list
    (a fifth of follower_node's CPU when done at its control rate), so it runs only when the chain's latest common
    time is older than timeout_s or a node that published on /tf to us has lost its connection since: otherwise
    the full check could not find a fault either."""

    def __init__(self, buffer, listener, target, source):
        self.buffer, self.listener, self.target, self.source = buffer, listener, target, source
        self._seen = set()              # every /tf publisher connected to us so far

    def fault(self, timeout_s):
        publishers = {c.callerid_pub for c in list(self.listener.tf_sub.impl.connections)}
        gone = not publishers >= self._seen
        self._seen |= publishers
        if not gone:
            try:
                latest = self.buffer.get_latest_common_time(self.target, self.source).to_sec()
            except tf2_ros.TransformException:
                return ''               # a frame not published yet is no fault (the caller's lookup says so)
            if timeout_s <= 0 or latest <= 0.0 or rospy.get_time() - latest <= timeout_s:
                return ''
        return tf_fault(self.buffer, self.listener, self.target, self.source, timeout_s)
