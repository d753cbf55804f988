# SPDX-License-Identifier: BSD-3-Clause
"""The robot's geometry (config/robot.yaml) as a dataclass, so every core uses the same numbers."""
import dataclasses
import math
import pathlib
from typing import List

import yaml

DEFAULT_FILE = pathlib.Path(__file__).resolve().parents[2] / 'config' / 'robot.yaml'


@dataclasses.dataclass(frozen=True)
class RobotGeometry:
    wheel_radius: float
    wheel_track: float
    wheel_width: float
    max_wheel_speed: float
    chassis_size: List[float]
    chassis_center: List[float]
    caster_radius: float
    caster_position: List[float]
    base_mass: float
    footprint: List[float]
    laser_pose: List[float]
    ur3_base_pose: List[float]
    arm_transit_envelope: List[float]

    @property
    def circumscribed_radius(self):
        """Radius (m) of the smallest circle about base_link that holds the footprint."""
        x0, y0, x1, y1 = self.footprint
        return max(math.hypot(x, y) for x in (x0, x1) for y in (y0, y1))


def load_robot(path=DEFAULT_FILE):
    """Read a robot geometry file; raises ValueError naming the file and the key that is missing or wrong."""
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f'{path}: cannot read robot geometry: {err}') from err
    if not isinstance(data, dict):
        raise ValueError(f'{path}: robot geometry must be a mapping')
    values = {}
    for field in dataclasses.fields(RobotGeometry):
        if field.name not in data:
            raise ValueError(f'{path}: missing key "{field.name}"')
        value = data[field.name]
        if field.type is float:
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise ValueError(f'{path}: key "{field.name}" must be a positive number, got {value!r}')
            value = float(value)
        else:
            if not isinstance(value, list) or not all(isinstance(v, (int, float)) for v in value):
                raise ValueError(f'{path}: key "{field.name}" must be a list of numbers, got {value!r}')
            value = [float(v) for v in value]
        values[field.name] = value
    return RobotGeometry(**values)
