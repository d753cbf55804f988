# SPDX-License-Identifier: BSD-3-Clause
"""config/robot.yaml loads, and a broken geometry file is refused naming the file and the key."""
import math

import pytest

from alandr.robot import DEFAULT_FILE, load_robot


def test_default_geometry_loads_with_the_reports_wheels():
    robot = load_robot()
    assert robot.wheel_radius == pytest.approx(0.0975)
    assert robot.wheel_track == pytest.approx(0.331)
    # The rear corners of the footprint [-0.25, -0.19, 0.22, 0.19] are the farthest from base_link.
    assert robot.circumscribed_radius == pytest.approx(math.hypot(0.25, 0.19))


@pytest.mark.parametrize('edit, key', [
    (lambda text: text.replace('wheel_radius: 0.0975', 'wheel_radius: -1'), 'wheel_radius'),
    (lambda text: text.replace('wheel_track: 0.331', 'wheel_track: .nan'), 'wheel_track'),
    (lambda text: text.replace('footprint: [', 'footprint_typo: ['), 'footprint'),
    (lambda text: text.replace('laser_pose: [0.20', 'laser_pose: [abc'), 'laser_pose'),
])
def test_broken_geometry_is_refused_naming_file_and_key(tmp_path, edit, key):
    broken = tmp_path / 'robot.yaml'
    broken.write_text(edit(DEFAULT_FILE.read_text()))
    with pytest.raises(ValueError) as err:
        load_robot(broken)
    assert str(broken) in str(err.value) and f'"{key}"' in str(err.value)
