# SPDX-License-Identifier: BSD-3-Clause
"""A real log replayed through slam_node gives slam_bench's trajectory (issue 17): the first 300 scans of Freiburg 079
(test/data/freiburg079_first300.log.gz), converted with carmen_to_bag, run once by `slam_bench --bag` and once by
`rosrun alandr replay_slam` (rosbag play, slam_node, bag_replay on a master of their own), both with
config/slam_sick180.yaml, with the one growing map and with submaps and loop closure (submap_scans 20, with the map
updates in their thread: map_update_thread). Every scan's pose must agree within 1 cm and 0.01 rad."""
import csv
import math
import pathlib
import subprocess

import pytest

from alandr.tools import carmen_to_bag

TOP = pathlib.Path(__file__).resolve().parents[2]
LOG = TOP / 'test' / 'data' / 'freiburg079_first300.log.gz'
PARAMS = TOP / 'config' / 'slam_sick180.yaml'


def read_poses(path, t_col):
    with open(path) as f:
        return {round(float(r[t_col]), 6): (float(r['x']), float(r['y']), float(r['theta'])) for r in csv.DictReader(f)}


@pytest.mark.parametrize('submap_scans, thread', [(0, 'false'), (20, 'true')])
def test_the_node_replaying_a_real_log_follows_slam_bench(tmp_path, package_binary, submap_scans, thread):
    bag = tmp_path / 'fr079.bag'
    assert carmen_to_bag.main(['carmen_to_bag', str(LOG), str(bag)]) in (0, None)
    params = tmp_path / 'params.yaml'  # the sensor's file with this test's two settings, for the bench
    params.write_text(''.join(line for line in PARAMS.read_text().splitlines(True)
                              if not line.startswith(('submap_scans:', 'map_update_thread:'))) +
                      'submap_scans: %d\nmap_update_thread: %s\n' % (submap_scans, thread))
    bench = subprocess.run([package_binary('slam_bench'), '--bag', str(bag), '--param-file', str(params), '--out',
                            str(tmp_path / 'bench')], capture_output=True, text=True, timeout=120)
    assert bench.returncode == 0, bench.stderr
    replay = subprocess.run([str(TOP / 'tools' / 'with_free_master.sh'), 'rosrun', 'alandr', 'replay_slam', str(bag),
                             'out_dir:=' + str(tmp_path / 'node'), 'rate:=4', 'slam_params:=' + str(PARAMS),
                             'submap_scans:=%d' % submap_scans, 'map_update_thread:=' + thread,
                             'start_x:=0', 'start_y:=0', 'start_yaw:=0'],  # the bench's initial_pose
                            capture_output=True, text=True, timeout=300)
    assert replay.returncode == 0, replay.stdout[-3000:] + replay.stderr[-3000:]
    assert ('map updates in a thread of their own' in replay.stdout) == (thread == 'true'), replay.stdout[:3000]
    offline = read_poses(tmp_path / 'bench' / 'trajectory.csv', 't')
    online = read_poses(tmp_path / 'node' / 'map_trajectory.csv', 't')
    assert len(offline) == 300
    assert sorted(online) == sorted(offline), 'the node published a pose for every scan, at its stamp'
    worst_m = max(math.hypot(online[t][0] - p[0], online[t][1] - p[1]) for t, p in offline.items())
    worst_rad = max(abs(math.remainder(online[t][2] - p[2], 2 * math.pi)) for t, p in offline.items())
    ordered = [offline[t] for t in sorted(offline)]
    travelled = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(ordered, ordered[1:]))
    assert travelled > 5.0, 'the stretch is a real drive, not a standing robot'
    assert worst_m <= 0.01 and worst_rad <= 0.01, (worst_m, worst_rad)
    if submap_scans:
        assert '"submaps": 1,' not in bench.stdout, 'the graph run had more than one submap'
