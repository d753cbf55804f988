# SPDX-License-Identifier: BSD-3-Clause
"""Whether a bag can be replayed into SLAM (launch/replay_slam.launch), and whether a replay did its job. ROS-free:
the bag is read elsewhere (alandr.tools.replay_slam.read_bag_summary, rosbag) into a BagSummary.

A replayable bag has LaserScan messages on the scan topic and, in /tf or /tf_static, a chain of transforms
odom_frame -> base_frame and base_frame -> the scans' frame (transforms touching map_frame left out: the replay drops
them, the replayed SLAM publishes its own). A replay succeeds when SLAM integrated at least min_scan_fraction of the
bag's scans and the map it saved has known cells.
"""
import dataclasses

# replay statuses: the exit status of bag_replay and of `rosrun alandr replay_slam`
OK, FAILED, BAD_BAG = 0, 1, 2
SCAN_TYPE = 'sensor_msgs/LaserScan'
TF_TOPICS = ('/tf', '/tf_static')


@dataclasses.dataclass
class ReplayFrames:
    """The names the replay uses (slam.launch's scan_topic, odom_frame, base_frame, map_frame)."""
    scan_topic: str = '/scan'
    odom_frame: str = 'odom'
    base_frame: str = 'base_link'
    map_frame: str = 'map'


@dataclasses.dataclass
class BagSummary:
    """What the checks need to know of a bag."""
    path: str
    topics: dict  # topic -> (message type, message count)
    tf_parents: dict = dataclasses.field(default_factory=dict)  # child frame -> parent frame, /tf and /tf_static
    scan_frame: str = ''  # header.frame_id of the first scan ('' when there is none)


def unindexed_message(path):
    return (f'{path}: the bag is not indexed (a recording that was cut off?): run `rosbag reindex {path}` '
            '(it keeps a .orig.bag copy) and replay it again')


def tf_chain(parents, ancestor, frame):
    """The frames from frame up to ancestor through parents (child -> parent), or None when ancestor is not above."""
    chain, seen = [frame], {frame}
    while chain[-1] != ancestor:
        parent = parents.get(chain[-1])
        if parent is None or parent in seen:
            return None
        chain.append(parent)
        seen.add(parent)
    return chain


def check_bag(summary, frames=ReplayFrames()):
    """Problems that make the bag useless for a replay into SLAM, each naming what is missing; [] = replayable."""
    path, topics = summary.path, summary.topics
    if not any(count for _, count in topics.values()):
        return [f'{path}: the bag has no messages']
    problems = []
    in_bag = ', '.join(f'{t} ({n})' for t, (_, n) in sorted(topics.items()))
    scan_type, scans = topics.get(frames.scan_topic, ('', 0))
    if not scans:
        problems.append(f'{path}: no messages on {frames.scan_topic} ({SCAN_TYPE}); the bag has {in_bag}')
    elif scan_type != SCAN_TYPE:
        problems.append(f'{path}: {frames.scan_topic} is {scan_type}, not {SCAN_TYPE}')
    if not any(topics.get(t, ('', 0))[1] for t in TF_TOPICS):
        problems.append(f'{path}: no messages on /tf or /tf_static: the replay needs {frames.odom_frame} -> '
                        f'{frames.base_frame} (odometry) and {frames.base_frame} -> the laser frame')
        return problems
    parents = {c: p for c, p in summary.tf_parents.items() if frames.map_frame not in (c, p)}
    have = ', '.join(f'{p} -> {c}' for c, p in sorted(parents.items())) or 'none'
    if tf_chain(parents, frames.odom_frame, frames.base_frame) is None:
        problems.append(f'{path}: no transform {frames.odom_frame} -> {frames.base_frame} (odometry) in /tf or '
                        f'/tf_static (other frames: odom_frame:=, base_frame:=); the bag has {have}')
    if scans and scan_type == SCAN_TYPE and tf_chain(parents, frames.base_frame, summary.scan_frame) is None:
        problems.append(f'{path}: no transform {frames.base_frame} -> {summary.scan_frame or "(empty frame_id)"} '
                        f'(the frame of the scans on {frames.scan_topic}) in /tf or /tf_static; the bag has {have}')
    return problems


def replay_verdict(scans_in_bag, scans_integrated, known_cells, min_scan_fraction):
    """(status, message) of a finished replay: OK when SLAM integrated >= min_scan_fraction of the bag's scans and
    the map has known cells, else FAILED."""
    text = f'SLAM integrated {scans_integrated} of the bag\'s {scans_in_bag} scans'
    if scans_integrated == 0 or scans_integrated < min_scan_fraction * scans_in_bag:
        return FAILED, (f'{text}, fewer than ~min_scan_fraction = {min_scan_fraction:g} of them: the replay failed '
                        '(scans without odometry tf at their time? see the log)')
    if known_cells == 0:
        return FAILED, f'{text} but the map it saved has no known cell: the replay failed'
    return OK, f'{text}; the map has {known_cells} known cells'
