# SPDX-License-Identifier: BSD-3-Clause
"""Survey stops (alandr.task.survey) and the SurveyBlock state: the stops' looks cover the block region, every stop
keeps the robot out of the region (plus the margin), the first stop is the nearest useful one, and a block seen by
the survey is the pick target."""
import math

import numpy as np
import pytest

from alandr.arm.reach import GraspPlanner
from alandr.arm.ur3 import load_ur3
from alandr.robot import load_robot
from alandr.sim.camera import CameraParams
from alandr.sim.world import load_world
from alandr.task.delivery import NO_BLOB, Result, build_delivery
from alandr.task.machine import Context
from alandr.task.survey import SurveyParams, look_camera, plan_survey, region_grid, seen
from alandr.vision.blob import CameraIntrinsics

from test_task_machine import FakeClock, FakePorts

REGION = ((0.0, 1.2), (-0.6, 0.2))          # scene1's block_region


@pytest.fixture(scope='module')
def planner():
    return GraspPlanner(load_ur3(), load_robot())


@pytest.fixture(scope='module')
def intrinsics():
    c = CameraParams()
    return CameraIntrinsics.from_fov(c.horizontal_fov_rad, c.width, c.height)


def rect_to_region_gap(pose, rect, region):
    """Smallest distance (m) from a robot rectangle (base_link) at pose to the region rectangle (0 if they touch),
    by dense sampling of the rectangle's outline and inside."""
    (x0, x1), (y0, y1) = region
    c, s = math.cos(pose[2]), math.sin(pose[2])
    gap = math.inf
    for a in np.linspace(rect[0], rect[2], 25):
        for b in np.linspace(rect[1], rect[3], 25):
            x, y = pose[0] + c * a - s * b, pose[1] + s * a + c * b
            dx, dy = max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1)
            gap = min(gap, math.hypot(dx, dy))
    return gap


def test_stops_cover_the_region_from_outside_it(planner, intrinsics):
    params = SurveyParams()
    plan = plan_survey(planner, REGION, robot_xy=(-2.7, -2.0), params=params)
    assert plan.uncovered == 0 and 1 <= len(plan.stops) <= 4
    robot = planner.robot
    for stop in plan.stops:
        for rect in (robot.footprint, robot.arm_transit_envelope):
            assert rect_to_region_gap(stop.pose, rect, REGION) >= params.region_margin_m - 0.005
    # a finer grid than the plan's: every point is seen by a look of some stop (the plan's own camera model)
    fine = region_grid(REGION, 0.05)
    covered = np.zeros(len(fine), dtype=bool)
    for stop in plan.stops:
        for aim in stop.aims:
            T_cam, ok = look_camera(planner, stop.pose, aim, params)
            assert ok, f'survey look from {stop.pose} at {aim} has no IK solution'
            covered |= seen(T_cam, fine, intrinsics, 0.05, params)
    assert covered.mean() >= 0.97, f'{covered.mean():.3f} of the region seen'


def test_first_stop_is_on_the_robots_side(planner):
    west = plan_survey(planner, REGION, robot_xy=(-2.7, -0.2))
    east = plan_survey(planner, REGION, robot_xy=(3.0, -0.2))
    assert west.stops[0].pose[0] < 0.6 < east.stops[0].pose[0]
    assert west.uncovered == 0 and east.uncovered == 0


def test_seen_needs_enough_pixels(planner, intrinsics):
    """A block straight ahead 0.9 m from the UR3 base is seen; 3 m away it is too small; behind the camera not."""
    T_cam, ok = look_camera(planner, (0.0, 0.0, 0.0), (1.0, 0.0))
    assert ok
    mask = seen(T_cam, np.array([(1.0, 0.0), (3.0, 0.0), (-1.0, 0.0)]), intrinsics, 0.05)
    assert mask.tolist() == [True, False, False]


def test_blocked_stops_are_skipped(planner):
    """Stops the map refuses (here: every stop south of the region) are never chosen; the rest still cover most."""
    plan = plan_survey(planner, REGION, robot_xy=(-2.7, -2.0), is_free=lambda pose: pose[1] > -0.6)
    assert plan.stops and all(stop.pose[1] > -0.6 for stop in plan.stops)
    assert plan.uncovered <= 0.1 * plan.grid


def test_scene1_region_matches():
    r = load_world('worlds/scene1.yaml').block_region
    assert (tuple(r.x), tuple(r.y)) == REGION


class SurveyPorts(FakePorts):
    def __init__(self, clock, survey_result):
        super().__init__(clock)
        self.survey_result = survey_result

    def survey_block(self, timeout_s):
        self._tick('survey_block')
        return self.survey_result


def test_a_block_seen_by_the_survey_is_the_pick_target():
    clock = FakeClock()
    ports = SurveyPorts(clock, Result(True, value=(1.15, -0.55)))
    result = build_delivery(ports).run(Context(clock=clock))
    assert result.success
    assert [s for s, _ in result.history][:3] == ['Initialise', 'SurveyBlock', 'TravelToBlock']
    assert ('choose_approach', (1.15, -0.55), 'pick') in ports.calls
    assert ('pick', (1.15, -0.55)) in ports.calls
    assert result.durations['SurveyBlock'] == pytest.approx(1.0)


def test_a_survey_that_sees_nothing_falls_back_to_the_region_centre():
    clock = FakeClock()
    ports = SurveyPorts(clock, Result(False, NO_BLOB + ': the survey did not see the block'))
    result = build_delivery(ports).run(Context(clock=clock))
    assert result.success
    assert ('choose_approach', (0.6, -0.2), 'pick') in ports.calls
