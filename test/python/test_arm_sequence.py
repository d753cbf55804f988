# SPDX-License-Identifier: BSD-3-Clause
"""The pick/place sequences (alandr.arm.sequence) with a fake port: phases, failure reasons, no motion when
unreachable."""
import numpy as np
import pytest

from alandr.arm.reach import GraspPlanner
from alandr.arm.sequence import NO_BLOB, SUCTION, TIMEOUT, UNREACHABLE, ArmSequencer
from alandr.arm.ur3 import load_ur3
from alandr.robot import load_robot

BLOCK = np.array([0.42, 0.08])       # base_link, on the floor


class FakePort:
    """Executes trajectories instantly; the 'camera' sees a block at `block_base`; suction as configured."""

    def __init__(self, planner, block_base=BLOCK, sees_block=True, suction_works=True, settles=True):
        self.planner = planner
        self.q = np.zeros(6)
        self.block_base = np.array([block_base[0], block_base[1], planner.params.block_size_m])
        self.sees_block, self.suction_works, self.settles = sees_block, suction_works, settles
        self.suction = False
        self.held = False
        self.executed = []
        self.phases = []
        self.suction_calls = []

    def joints(self):
        return self.q.copy()

    def execute(self, traj):
        self.executed.append(traj)
        if not self.settles:
            return False, 'timeout: the arm did not settle'
        self.q = traj.positions[-1].copy()
        if self.suction and self.suction_works:
            tip = self.planner.model.fk(self.q)[:3, 3]
            top = self.planner.world_to_ur3(self.block_base, (0.0, 0.0, 0.0))
            if np.linalg.norm(tip - top) < 0.01:
                self.held = True
        return True, 'ok'

    def locate(self, n, d):
        if not self.sees_block:
            return False, None, 'no blob: no region of at least 20 px in the colour range'
        T_cam = self.planner.model.camera_pose(self.q)
        top = self.planner.world_to_ur3(self.block_base, (0.0, 0.0, 0.0))
        p = np.linalg.inv(T_cam) @ np.append(top, 1.0)
        assert abs(float(n @ p[:3]) - d) < 1e-9, 'the plane passed to locate() is not the top face'
        return True, p[:3], 'found'

    def set_suction(self, on):
        self.suction_calls.append(on)
        self.suction = on
        if not on:
            self.held = False

    def wait_suction(self, expected, timeout_s):
        return self.held == expected

    def expired(self):
        return False

    def phase(self, name):
        self.phases.append(name)


@pytest.fixture(scope='module')
def planner():
    return GraspPlanner(load_ur3(), load_robot())


def test_pick_runs_the_report_sequence_and_ends_in_transit_holding_the_block(planner):
    port = FakePort(planner)
    out = ArmSequencer(planner, port).pick((BLOCK[0] + 0.008, BLOCK[1] - 0.006, 0.0))   # expected 1 cm off
    assert out.success, out.message
    assert port.phases == ['look', 'locate', 'approach', 'descend', 'suction', 'lift', 'transit']
    assert port.held and port.suction_calls == [True]
    np.testing.assert_allclose(port.q, planner.model.transit, atol=1e-9)
    np.testing.assert_allclose(out.block_ur3, planner.world_to_ur3((*BLOCK, 0.05), (0.0, 0.0, 0.0)), atol=1e-6)


@pytest.mark.parametrize('point', [(0.8, 0.0), (0.0, 0.0), (-0.3, 0.1), (0.12, 0.0)])
def test_an_unreachable_block_is_refused_before_any_motion(planner, point):
    port = FakePort(planner, block_base=point)
    out = ArmSequencer(planner, port).pick((point[0], point[1], 0.0))
    assert not out.success and out.reason == UNREACHABLE
    assert port.executed == [] and port.suction_calls == [], 'the arm moved'


def test_no_blob(planner):
    port = FakePort(planner, sees_block=False)
    out = ArmSequencer(planner, port).pick((BLOCK[0], BLOCK[1], 0.0))
    assert not out.success and out.reason == NO_BLOB and 'no blob' in out.message
    assert port.phases == ['look', 'locate'] and port.suction_calls == []


def test_a_blob_far_from_the_expected_block_is_not_taken(planner):
    port = FakePort(planner, block_base=(BLOCK[0], BLOCK[1] + 0.1))
    out = ArmSequencer(planner, port).pick((BLOCK[0], BLOCK[1], 0.0))
    assert not out.success and out.reason == NO_BLOB


def test_suction_not_confirmed_releases_and_lifts(planner):
    port = FakePort(planner, suction_works=False)
    out = ArmSequencer(planner, port).pick((BLOCK[0], BLOCK[1], 0.0))
    assert not out.success and out.reason == SUCTION
    assert port.suction_calls == [True, False] and port.phases[-1] == 'lift'


def test_a_motion_that_does_not_settle_is_a_timeout(planner):
    port = FakePort(planner, settles=False)
    out = ArmSequencer(planner, port).pick((BLOCK[0], BLOCK[1], 0.0))
    assert not out.success and out.reason == TIMEOUT


def test_place_beside_and_release(planner):
    port = FakePort(planner)
    seq = ArmSequencer(planner, port)
    assert seq.pick((BLOCK[0], BLOCK[1], 0.0)).success
    port.phases.clear()
    out = seq.place((BLOCK[0], BLOCK[1] + 0.1, 0.0))
    assert out.success, out.message
    assert port.phases == ['above', 'lower', 'release', 'lift', 'transit'] and not port.held
    port.held = True
    out = seq.release()
    assert out.success and not port.held
    np.testing.assert_allclose(port.q, planner.model.release, atol=1e-9)


def test_an_unreachable_place_point_is_refused_before_any_motion(planner):
    port = FakePort(planner)
    out = ArmSequencer(planner, port).place((1.0, 0.0, 0.0))
    assert not out.success and out.reason == UNREACHABLE and port.executed == []


def test_joint_goals_outside_the_limits_are_refused(planner):
    port = FakePort(planner)
    seq = ArmSequencer(planner, port)
    assert seq.move_joints([0, 3.0, 0, 0, 0, 0]).reason == UNREACHABLE
    assert seq.move_joints([0, 0, 0]).reason == 'invalid goal'
    assert port.executed == []
    assert seq.move_joints([0.3, -0.2, 0.5, 0, 0, 0]).success


@pytest.mark.parametrize('point', [(1.0, 0.0), (0.8, 0.5), (0.9, -0.45)])
def test_survey_puts_the_camera_high_and_aims_it_at_the_point(planner, point):
    """SURVEY: camera 0.4 m above the UR3 base (0.64 m above the floor), 0.2 m out towards the point, its optical
    axis through the block's top face at the point (within 1 mm of the ray)."""
    port = FakePort(planner)
    out = ArmSequencer(planner, port).survey(point)
    assert out.success, out.message
    assert port.phases == ['survey']
    T_cam = planner.model.camera_pose(port.q)
    T_ur3 = planner.base_to_ur3_matrix()
    cam = (T_ur3 @ T_cam)[:3, :]                               # in base_link
    assert cam[2, 3] == pytest.approx(0.64, abs=1e-3)
    top = np.array([point[0], point[1], planner.params.block_size_m])
    ray = top - cam[:, 3]
    miss = np.linalg.norm(np.cross(cam[:, 2], ray))             # distance of the top face from the optical axis
    assert miss < 1e-3 and float(cam[:, 2] @ ray) > 0
    assert abs(float(cam[2, 0])) < 1e-3                       # image x horizontal: no roll
