# SPDX-License-Identifier: BSD-3-Clause
"""Rule zero: algorithms know nothing about ROS. Checked on full module names (relative imports resolved, `from
alandr import msg` counts as alandr.msg):

  cores (alandr.* outside nodes/ and tools/): no ROS at all: no rospy, rosgraph, rosbag, tf2, actionlib, cv_bridge,
      message_filters, no *_msgs / *_srvs packages, no alandr.msg, alandr.srv or alandr.nodes;
  tools (alandr.tools, offline programs): may read and write bags and messages (rosbag, rospy for Time, *_msgs,
      alandr.msg, rosgraph), but not what lives in a running graph: alandr.nodes, actionlib, tf2_ros, tf2_py,
      message_filters;
  nodes (alandr.nodes): anything.
"""
import ast
import pathlib

SRC = pathlib.Path(__file__).resolve().parents[2] / 'src' / 'alandr'
ROS_MODULES = ('rospy', 'rosgraph', 'rosbag', 'roslib', 'tf2_ros', 'tf2_py', 'tf2_geometry_msgs', 'actionlib',
               'cv_bridge', 'message_filters', 'alandr.msg', 'alandr.srv', 'alandr.nodes')
GRAPH_MODULES = ('alandr.nodes', 'actionlib', 'tf2_ros', 'tf2_py', 'message_filters')


def _within(name, packages):
    return any(name == p or name.startswith(p + '.') for p in packages)


def imported_modules(path, package):
    """Full names of the modules a file imports; package = the file's package ('alandr.trials'). For `from A import
    b` both A and A.b (b may be a module)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split('.')
                base = parts[:len(parts) - node.level + 1]
                module = '.'.join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            names.add(module)
            names.update(f'{module}.{a.name}' for a in node.names if a.name != '*')
    return names


def is_ros(name):
    top = name.split('.')[0]
    return _within(name, ROS_MODULES) or top.endswith('_msgs') or top.endswith('_srvs')


def offenders(src):
    """{file relative to src: [offending modules]} for the alandr package at src."""
    found = {}
    for path in sorted(src.rglob('*.py')):
        rel = path.relative_to(src)
        package = '.'.join(('alandr',) + rel.parts[:-1])
        area = rel.parts[0] if len(rel.parts) > 1 else ''
        if area == 'nodes':
            continue
        rule = (lambda n: _within(n, GRAPH_MODULES)) if area == 'tools' else is_ros
        bad = sorted(n for n in imported_modules(path, package) if rule(n))
        if bad:
            found[str(rel)] = bad
    return found


def test_cores_import_no_ros_and_tools_no_graph():
    found = offenders(SRC)
    assert not found, f'imports that break the layering (see {__file__}): {found}'


def _plant(tmp_path, files):
    for rel, text in files.items():
        path = tmp_path / 'alandr' / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return offenders(tmp_path / 'alandr')


def test_checker_fails_each_kind_of_planted_bad_import(tmp_path):
    found = _plant(tmp_path, {
        'trials/uses_msg.py': 'from alandr.msg import DeliverGoal\n',
        'trials/uses_node.py': 'import alandr.nodes.task_node\n',
        'trials/from_alandr.py': 'from alandr import msg\n',
        'trials/relative.py': 'from ..nodes import task_node\n',
        'trials/sub/deeper.py': 'from ...srv import ResetSim\n',
        'trials/plain.py': 'import rospy\nfrom sensor_msgs.msg import LaserScan\nimport numpy\n',
        'tools/uses_node.py': 'from alandr.nodes.action_client import GoalClient\n',
        'tools/uses_tf.py': 'import tf2_ros\nimport actionlib\n',
        'tools/relative.py': 'from ..nodes import goto\n',
        'tools/offline.py': ('import rosbag\nimport rospy\nimport rosgraph\nfrom nav_msgs.msg import Path\n'
                             'from actionlib_msgs.msg import GoalStatus\nfrom alandr.msg import DeliverGoal\n'
                             'from alandr.trials.results import TrialRecord\n'),
        'nodes/anything.py': 'import rospy\nimport actionlib\nfrom alandr.nodes import goto\n',
        'trials/clean.py': 'import numpy\nfrom alandr.trials.results import TrialRecord\nfrom . import tracking\n',
    })
    assert found == {
        'trials/uses_msg.py': ['alandr.msg', 'alandr.msg.DeliverGoal'],
        'trials/uses_node.py': ['alandr.nodes.task_node'],
        'trials/from_alandr.py': ['alandr.msg'],
        'trials/relative.py': ['alandr.nodes', 'alandr.nodes.task_node'],
        'trials/sub/deeper.py': ['alandr.srv', 'alandr.srv.ResetSim'],
        'trials/plain.py': ['rospy', 'sensor_msgs.msg', 'sensor_msgs.msg.LaserScan'],
        'tools/uses_node.py': ['alandr.nodes.action_client', 'alandr.nodes.action_client.GoalClient'],
        'tools/uses_tf.py': ['actionlib', 'tf2_ros'],
        'tools/relative.py': ['alandr.nodes', 'alandr.nodes.goto'],
    }
