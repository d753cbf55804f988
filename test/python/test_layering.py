# SPDX-License-Identifier: BSD-3-Clause
"""Rule zero: algorithms know nothing about ROS. Only alandr.nodes may import rospy, tf2_ros or message packages."""
import ast
import pathlib

SRC = pathlib.Path(__file__).resolve().parents[2] / 'src' / 'alandr'
ROS_MODULES = {'rospy', 'tf2_ros', 'tf2_py', 'tf2_geometry_msgs', 'actionlib', 'rosbag', 'cv_bridge', 'roslib',
               'message_filters', 'rosgraph'}


def ros_imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
    top = {n.split('.')[0] for n in names}
    return sorted(n for n in top if n in ROS_MODULES or n.endswith('_msgs') or n.endswith('_srvs')
                  or n == 'alandr.msg')


def test_cores_import_no_ros():
    offenders = {}
    for path in SRC.rglob('*.py'):
        rel = path.relative_to(SRC)
        if rel.parts[0] in ('nodes', 'tools'):
            continue
        found = ros_imports(path)
        if found:
            offenders[str(rel)] = found
    assert not offenders, f'ROS imports outside alandr/nodes and alandr/tools: {offenders}'


def test_checker_sees_ros_imports(tmp_path):
    sample = tmp_path / 'sample.py'
    sample.write_text('import rospy\nfrom sensor_msgs.msg import LaserScan\nimport numpy\n')
    assert ros_imports(sample) == ['rospy', 'sensor_msgs']
