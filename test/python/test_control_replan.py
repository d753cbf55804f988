# SPDX-License-Identifier: BSD-3-Clause
"""Plan switches (path_controller's module docstring), both controllers on a kinematic unicycle: a new plan that
continues the path keeps the robot moving, one that reverses it (or turns sharper than sharp_turn_rad) is turned to
in place."""
import math

import numpy as np
import pytest

from alandr.control.controllers import make_controller
from alandr.control.path_controller import HANDOVER_MAX_AGE_S, FollowerParams, Handover
from alandr.nodes.planner_node import continued_plan
from alandr.planning import astar, polyline

DT = 0.05
CONTROLLERS = ('pd', 'pursuit')


def step(ctl, pose, t):
    x, y, yaw = pose
    cmd = ctl.compute(pose, t)
    return cmd, (x + cmd.v * math.cos(yaw) * DT, y + cmd.v * math.sin(yaw) * DT, yaw + cmd.omega * DT)


def drive_then_switch(name, new_heading, params=None, seconds=2.0, handover=True, lag_steps=5):
    """Drive 4 s along the x axis, then switch to a straight plan leaving at `new_heading` from where the robot was
    `lag_steps` samples ago (a replan starts where the robot stood when it was planned). Returns the old and new
    controllers, the last command before the switch and the commands after it."""
    params = params if params is not None else FollowerParams(controller=name)
    old = make_controller(polyline.resample([(0.0, 0.0), (4.0, 0.0)], 0.25), params=params)
    pose, t, trail = (0.0, 0.0, 0.0), 0.0, []
    for _ in range(int(4.0 / DT)):
        trail.append(pose)
        before, pose = step(old, pose, t)
        t += DT
    sx, sy, _ = trail[-lag_steps]
    path = polyline.resample([(sx, sy), (sx + 3.0 * math.cos(new_heading), sy + 3.0 * math.sin(new_heading))], 0.25)
    new = make_controller(path, params=params, handover=old.handover() if handover else None)
    after = []
    for _ in range(int(seconds / DT)):
        cmd, pose = step(new, pose, t)
        after.append(cmd)
        t += DT
    return old, new, before, after


@pytest.mark.parametrize('name', CONTROLLERS)
@pytest.mark.parametrize('heading', [0.0, 0.2, 0.4])
def test_a_plan_that_continues_the_path_keeps_the_speed(name, heading):
    _, new, before, after = drive_then_switch(name, heading)
    assert before.v > 0.05, f'{name}: the robot drove before the switch'
    assert new.continued, f'{name}: a plan {heading} rad off the heading continues the path'
    assert after[0].v >= before.v - 0.02, f'{name}: the speed is kept across the switch'
    slowest = min(c.v for c in after)
    assert slowest >= 0.9 * min(before.v, FollowerParams().v_slow), f'{name}: slowed to {slowest:.3f} m/s'


@pytest.mark.parametrize('name', CONTROLLERS)
def test_the_same_switch_without_the_handover_stops_the_robot(name):
    """The case the blend is for: the fresh law stops and turns in place at this join, the blend drives on."""
    params = FollowerParams(controller=name, sharp_turn_rad=0.7)
    _, new, _, after = drive_then_switch(name, 0.45, params, handover=False)
    assert not new.continued
    assert min(c.v for c in after) == 0.0, f'{name}: a fresh controller turns in place at a 0.45 rad join'
    _, new, _, after = drive_then_switch(name, 0.45, params)
    assert new.continued and min(c.v for c in after) > 0.05, f'{name}: with the handover it drives on'


@pytest.mark.parametrize('name', CONTROLLERS)
def test_a_plan_that_reverses_the_path_turns_in_place(name):
    _, new, before, after = drive_then_switch(name, math.pi, seconds=8.0)
    assert before.v > 0.05
    assert not new.continued, f'{name}: a reversal does not continue the motion'
    first = after[0]
    assert first.v == pytest.approx(0.0, abs=1e-9) and abs(first.omega) > 0.1, f'{name}: turns in place first'
    turning = [c for c in after if abs(c.v) < 1e-9]
    assert len(turning) * DT > 1.0, f'{name}: half a turn in place takes more than a second'
    assert max(c.v for c in after) > 0.05, f'{name}: then drives the new plan'


@pytest.mark.parametrize('name', CONTROLLERS)
def test_the_sharp_turn_threshold_decides(name):
    heading = 0.4
    loose = FollowerParams(controller=name, sharp_turn_rad=0.7)
    tight = FollowerParams(controller=name, sharp_turn_rad=0.3)
    off = FollowerParams(controller=name, sharp_turn_rad=0.0)
    assert drive_then_switch(name, heading, loose)[1].continued
    for params in (tight, off):
        _, new, _, after = drive_then_switch(name, heading, params)
        assert not new.continued, f'{name}: sharp_turn_rad {params.sharp_turn_rad} < the join: no blend'
    _, new, _, after = drive_then_switch(name, 0.45, FollowerParams(controller=name, sharp_turn_rad=0.3))
    assert min(c.v for c in after) == 0.0, f'{name}: beyond the threshold the robot turns in place'


@pytest.mark.parametrize('name', CONTROLLERS)
def test_the_new_plan_starts_at_the_robots_nearest_point(name):
    path = np.array([(0.0, 0.0), (0.25, 0.0), (0.5, 0.0), (0.75, 0.0), (1.0, 0.0)])
    ctl = make_controller(path, params=FollowerParams(controller=name), handover=Handover(0.3, 0.0, 0.0))
    cmd = ctl.compute((0.3, 0.02, 0.0), 0.05)
    assert ctl.continued
    assert ctl.path[0] == pytest.approx((0.3, 0.0)), 'cut at the projection, the part behind dropped'
    assert ctl.path[1:] == pytest.approx(path[2:])
    assert cmd.v > 0.05 and cmd.distance_remaining == pytest.approx(0.7, abs=1e-6)


@pytest.mark.parametrize('name', CONTROLLERS)
def test_no_blend_from_a_stale_handover_a_far_plan_or_a_standing_robot(name):
    path = np.array([(0.0, 0.0), (1.0, 0.0)])
    p = FollowerParams(controller=name)
    cases = {'stale': (Handover(0.3, 0.0, 0.0), (0.1, 0.0, 0.0), HANDOVER_MAX_AGE_S + 0.1),
             'far': (Handover(0.3, 0.0, 0.0), (0.1, p.continue_distance_m + 0.05, 0.0), 0.05),
             'standing': (Handover(0.0, 0.5, 0.0), (0.1, 0.0, 0.0), 0.05)}
    for case, (handover, pose, t) in cases.items():
        ctl = make_controller(path, params=p, handover=handover)
        ctl.compute(pose, t)
        assert not ctl.continued, f'{name}: {case}'


@pytest.mark.parametrize('name', CONTROLLERS)
def test_a_controller_hands_over_only_while_it_drives(name):
    ctl = make_controller(np.array([(0.0, 0.0), (1.0, 0.0)]), final_yaw=1.0, params=FollowerParams(controller=name))
    assert ctl.handover() is None, 'nothing commanded yet'
    cmd = ctl.compute((0.0, 0.0, 0.0), 0.0)
    h = ctl.handover()
    assert (h.v, h.omega, h.time) == (cmd.v, cmd.omega, 0.0)
    ctl.compute((1.0, 0.0, 0.0), 0.1)  # at the end: the final turn
    assert ctl.state == 'turn' and ctl.handover() is None


def test_pd_blend_replaces_only_the_stop_branch_and_slows_near_the_waypoint():
    path = np.array([(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)])
    report = FollowerParams(speed_profile=False)    # equation (3)'s own speeds
    pd = make_controller(path, params=report, handover=Handover(0.3, 0.0, 0.0))
    pd.compute((0.02, 0.0, 0.0), 0.05)
    assert pd.continued and pd.blending and pd.waypoint == 1
    # |d(theta_e)/dt| > stop_rate_rad_s: equation (3) says V_c = 0, the blend keeps the handed-over speed ...
    assert pd.speed(0.0, 1.0, 0.45) == pytest.approx(0.3)
    # ... but no more than v_slow where equation (3) slows, closer than slow_radius_m to the waypoint
    assert pd.speed(0.0, 1.0, 0.15) == pytest.approx(FollowerParams().v_slow)
    fresh = make_controller(path, params=report)
    assert fresh.speed(0.0, 1.0, 0.45) == 0.0, 'the report law without a blend'
    pd.compute((0.5, 0.0, 0.0), 0.1)  # the first target reached: the report's law again
    assert not pd.blending and pd.speed(0.0, 1.0, 0.45) == 0.0


def replan_far_ahead(name, from_robot=False, lead_m=0.5, latency_s=1.3, turn=1.0, ahead_m=2.5, brake=False):
    """Drive 4 s along a 6 m straight plan; the map then blocks it ahead_m ahead and the replan, which takes
    latency_s, leaves the line at `turn` rad from its start. Without `brake` the robot drives on (the blockage lies
    beyond planner_node's replan_brake_m) and the replan starts at the end of astar.lead_path (lead_m); with it the
    robot brakes along astar.brake_path's cut, and the replan starts at the cut's end. With `from_robot` it starts
    at the robot itself at the check instead (the old planner_node). The new plan is continued by the stretch, as
    planner_node does. Returns the new plan and the poses driven after the switch."""
    params = FollowerParams(controller=name)
    old_path = polyline.resample([(0.0, 0.0), (6.0, 0.0)], 0.25)
    old = make_controller(old_path, params=params)
    pose, t = (0.0, 0.0, 0.0), 0.0
    for _ in range(int(4.0 / DT)):
        _, pose = step(old, pose, t)
        t += DT
    check = pose[:2]
    blocked = int(np.searchsorted(polyline.cumulative_length(old_path), check[0] + ahead_m))
    if brake:
        cut = astar.brake_path(old_path, check, blocked, 1.0, 0.15)
        old = make_controller(cut, params=params, handover=old.handover())
        lead = cut
    else:
        lead = astar.lead_path(old_path, check, blocked, lead_m, 1.0)
    if from_robot:
        lead = np.array([check])
    start = lead[-1]
    detour = polyline.resample([start, (start[0] + 2.0 * math.cos(turn), start[1] + 2.0 * math.sin(turn))], 0.25)
    plan = continued_plan(lead, (detour, None))[0] if len(lead) >= 2 else detour
    for _ in range(int(latency_s / DT)):        # the old plan is driven while the new one is made
        _, pose = step(old, pose, t)
        t += DT
    new = make_controller(plan, params=params, handover=old.handover())
    driven = []
    for _ in range(int(6.0 / DT)):
        _, pose = step(new, pose, t)
        driven.append(pose)
        t += DT
    return plan, np.array(driven)


@pytest.mark.parametrize('name', CONTROLLERS)
def test_a_replan_far_ahead_starts_ahead_of_the_robot_and_is_driven_without_turning_back(name):
    plan, driven = replan_far_ahead(name)
    off = max(polyline.distance_to_polyline(plan, p[:2]) for p in driven)
    assert off <= 0.05, f'{name}: {off:.3f} m off the new plan'
    assert np.all(np.diff(driven[:, 0]) > -1e-3), f'{name}: the robot backed or turned back'
    # the old planner_node: the new plan starts where the robot stood at the check, 0.4 m behind it by now
    plan, driven = replan_far_ahead(name, from_robot=True)
    off = max(polyline.distance_to_polyline(plan, p[:2]) for p in driven)
    assert off > 0.15 or np.any(np.diff(driven[:, 0]) < -1e-3), f'{name}: only {off:.3f} m off and no turn back'


@pytest.mark.parametrize('name', CONTROLLERS)
def test_a_replan_after_braking_starts_where_the_robot_stops(name):
    plan, driven = replan_far_ahead(name, ahead_m=0.8, brake=True)
    off = max(polyline.distance_to_polyline(plan, p[:2]) for p in driven)
    assert off <= 0.05, f'{name}: {off:.3f} m off the new plan'
    assert np.all(np.diff(driven[:, 0]) > -1e-3), f'{name}: the robot backed or turned back'
    plan, driven = replan_far_ahead(name, from_robot=True, ahead_m=0.8, brake=True)
    off = max(polyline.distance_to_polyline(plan, p[:2]) for p in driven)
    assert off > 0.08 or np.any(np.diff(driven[:, 0]) < -1e-3), f'{name}: only {off:.3f} m off and no turn back'
