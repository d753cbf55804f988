# SPDX-License-Identifier: BSD-3-Clause
"""The delivery state machine with fake ports: transitions, timeouts, retries and failure reasons."""
import pytest

from alandr.task.delivery import BLOCKED, NO_BLOB, SUCTION, UNREACHABLE, DeliveryParams, Result, build_delivery
from alandr.task.machine import DONE, FAILED, Context, State, StateMachine


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class FakePorts:
    """Scripted answers; every call costs `step` seconds of fake time."""

    def __init__(self, clock, step=1.0):
        self.clock, self.step = clock, step
        self.calls = []
        self.coverage = 1.0
        self.drive_results = []     # consumed in order, then ok
        self.pick_results = []      # consumed in order, then ok
        self.holding_values = []    # consumed in order, then True
        self.approach = Result(True, value=(0.5, -0.2, 1.0))
        self.pick_delay = 0.0
        self.pick_error = None
        self.arm_reset = Result(True)
        self.search_result = Result(False, NO_BLOB + ': not seen anywhere in the block region')
        self.place_results = []     # consumed in order, then ok

    def _tick(self, name, *args):
        self.calls.append((name,) + args)
        self.clock.t += self.step

    def wait_ready(self, timeout_s):
        self._tick('wait_ready')
        return Result(True)

    def reset_arm(self, timeout_s):
        self._tick('reset_arm')
        return self.arm_reset

    def map_coverage(self):
        return self.coverage

    def mapping_pass(self, timeout_s):
        self._tick('mapping_pass')
        self.coverage = 1.0
        return Result(True)

    def block_search_point(self):
        return (0.6, -0.2)

    def dropoff_point(self):
        return (2.8, -1.85)

    def choose_approach(self, target, purpose):
        self._tick('choose_approach', tuple(target), purpose)
        return self.approach

    def drive_to(self, pose, timeout_s):
        self._tick('drive_to', pose)
        return self.drive_results.pop(0) if self.drive_results else Result(True)

    def turn_to(self, yaw, timeout_s):
        self._tick('turn_to', yaw)
        return Result(True)

    def pick(self, target, timeout_s):
        self._tick('pick', tuple(target))
        if self.pick_error:
            raise self.pick_error
        self.clock.t += self.pick_delay
        return self.pick_results.pop(0) if self.pick_results else Result(True, value=(0.61, -0.19))

    def holding(self):
        return self.holding_values.pop(0) if self.holding_values else True

    def locate_block(self, timeout_s):
        self._tick('locate_block')
        return Result(True, value=(1.0, 0.0))

    def search_block(self, timeout_s):
        self._tick('search_block')
        return self.search_result

    def place(self, target, timeout_s):
        self._tick('place', tuple(target))
        return self.place_results.pop(0) if self.place_results else Result(True)


def run(ports, clock, params=None):
    transitions = []
    machine = build_delivery(ports, params, lambda state, reason, t: transitions.append(state))
    return machine.run(Context(clock=clock)), transitions


def names(ports):
    return [c[0] for c in ports.calls]


@pytest.fixture
def clock():
    return FakeClock()


def test_happy_path_visits_every_state_in_order(clock):
    ports = FakePorts(clock)
    result, transitions = run(ports, clock)
    assert result.success and result.final_state == DONE and result.reason == ''
    assert [s for s, _ in result.history] == ['Initialise', 'TravelToBlock', 'ReorientAtBlock', 'Grasp',
                                              'TravelToDropoff', 'ReorientAtDropoff', 'Release']
    assert transitions[-1] == DONE
    assert names(ports) == ['wait_ready', 'reset_arm', 'choose_approach', 'drive_to', 'turn_to', 'pick',
                            'choose_approach', 'drive_to', 'turn_to', 'place']
    assert ports.calls[-1] == ('place', (2.8, -1.85))
    assert sum(result.durations.values()) == pytest.approx(clock.t)
    assert result.durations['TravelToBlock'] == pytest.approx(2.0)


def test_sparse_map_triggers_a_mapping_pass(clock):
    ports = FakePorts(clock)
    ports.coverage = 0.1
    result, _ = run(ports, clock)
    assert result.success
    assert names(ports)[:3] == ['wait_ready', 'reset_arm', 'mapping_pass']


def test_blocked_path_is_replanned_then_reached(clock):
    ports = FakePorts(clock)
    ports.drive_results = [Result(False, BLOCKED + ': obstacle at 0.3 m'), Result(False, BLOCKED)]
    result, _ = run(ports, clock)
    assert result.success
    assert [s for s, _ in result.history][:4] == ['Initialise', 'TravelToBlock', 'TravelToBlock', 'TravelToBlock']


def test_a_refined_approach_pose_is_the_one_reoriented_to(clock):
    ports = FakePorts(clock)
    ports.drive_results = [Result(True, value=(0.4, -0.5, -2.0))]   # the port chose again on a better map
    result, _ = run(ports, clock)
    assert result.success
    turns = [c[1] for c in ports.calls if c[0] == 'turn_to']
    assert turns == [pytest.approx(-2.0), pytest.approx(1.0)]


def test_always_blocked_gives_up_with_reason(clock):
    ports = FakePorts(clock)
    ports.drive_results = [Result(False, BLOCKED + ': obstacle')] * 10
    result, transitions = run(ports, clock, DeliveryParams(travel_attempts=3))
    assert not result.success and result.final_state == FAILED
    assert result.reason.startswith('TravelToBlock: gave up after 3 attempts')
    assert 'obstacle' in result.reason
    assert transitions[-1] == FAILED


def test_no_blob_is_retried_then_grasped(clock):
    ports = FakePorts(clock)
    ports.pick_results = [Result(False, NO_BLOB), Result(False, SUCTION)]
    result, _ = run(ports, clock)
    assert result.success
    assert names(ports).count('pick') == 3


def test_no_blob_every_time_searches_the_region_then_fails_naming_it(clock):
    ports = FakePorts(clock)
    ports.pick_results = [Result(False, NO_BLOB)] * 10
    result, _ = run(ports, clock, DeliveryParams(grasp_attempts=3))
    assert not result.success
    assert result.reason.startswith('SearchBlock: ' + NO_BLOB)
    assert names(ports).count('pick') == 3 and names(ports).count('search_block') == 1


def test_block_found_by_the_region_search_is_approached_and_grasped(clock):
    ports = FakePorts(clock)
    ports.pick_results = [Result(False, NO_BLOB)] * 3
    ports.search_result = Result(True, value=(1.1, -0.55))
    result, _ = run(ports, clock, DeliveryParams(grasp_attempts=3))
    assert result.success
    states = [s for s, _ in result.history]
    assert states[:7] == ['Initialise', 'TravelToBlock', 'ReorientAtBlock', 'Grasp', 'SearchBlock', 'TravelToBlock',
                          'ReorientAtBlock']
    approaches = [c for c in ports.calls if c[0] == 'choose_approach']
    assert approaches[1] == ('choose_approach', (1.1, -0.55), 'pick')
    after_search = ports.calls[names(ports).index('search_block'):]
    assert [c for c in after_search if c[0] == 'pick'] == [('pick', (1.1, -0.55))]


def test_the_region_is_searched_once_per_mission(clock):
    ports = FakePorts(clock)
    ports.pick_results = [Result(False, NO_BLOB)] * 6
    ports.search_result = Result(True, value=(1.1, -0.55))
    result, _ = run(ports, clock, DeliveryParams(grasp_attempts=3))
    assert not result.success
    assert result.reason.startswith('Grasp: ' + NO_BLOB)
    assert names(ports).count('search_block') == 1


def test_no_approach_pose_fails_as_unreachable_before_any_motion(clock):
    ports = FakePorts(clock)
    ports.approach = Result(False, UNREACHABLE + ': no base pose reaches (3.9, 2.9)')
    result, _ = run(ports, clock)
    assert not result.success
    assert result.reason.startswith('TravelToBlock: ' + UNREACHABLE)
    assert 'drive_to' not in names(ports) and 'pick' not in names(ports)


def test_block_out_of_reach_moves_the_base(clock):
    ports = FakePorts(clock)
    ports.pick_results = [Result(False, UNREACHABLE, value=(0.9, 0.1))]
    result, _ = run(ports, clock)
    assert result.success
    approaches = [c for c in ports.calls if c[0] == 'choose_approach']
    assert approaches[1] == ('choose_approach', (0.9, 0.1), 'pick')   # re-approach the block where it was seen


def test_dropped_block_is_located_again(clock):
    ports = FakePorts(clock)
    ports.holding_values = [True, False]    # lost on the way to the table
    result, _ = run(ports, clock)
    assert result.success
    states = [s for s, _ in result.history]
    assert states.index('LocateBlock') < len(states) - 1
    assert states.count('Grasp') == 2


def test_dead_arm_server_fails_cleanly(clock):
    ports = FakePorts(clock)
    ports.pick_error = ConnectionError('arm action server went away')
    result, _ = run(ports, clock)
    assert not result.success
    assert result.reason == 'Grasp: ConnectionError: arm action server went away'


def test_overrunning_state_fails_with_timeout(clock):
    ports = FakePorts(clock)
    ports.pick_delay = 500.0
    result, _ = run(ports, clock, DeliveryParams(grasp_timeout_s=100.0))
    assert not result.success
    assert result.reason == 'Grasp: timeout after 100.0 s'


class Once(State):
    outcomes = ('go',)

    def execute(self, ctx):
        return 'go'


def test_machine_refuses_unmapped_outcomes_and_unknown_targets():
    with pytest.raises(ValueError, match="outcome 'go' has no transition"):
        StateMachine([Once('A', 1.0)], {}, 'A')
    with pytest.raises(ValueError, match="unknown state 'B'"):
        StateMachine([Once('A', 1.0)], {('A', 'go'): 'B'}, 'A')
    with pytest.raises(ValueError, match='does not match a declared outcome'):
        StateMachine([Once('A', 1.0)], {('A', 'go'): DONE, ('A', 'stop'): DONE}, 'A')
    with pytest.raises(ValueError, match='timeout_s must be positive'):
        Once('A', 0.0)


def test_undeclared_outcome_fails_the_run():
    class Wrong(State):
        outcomes = ('go',)

        def execute(self, ctx):
            return 'went'

    result = StateMachine([Wrong('A', 1.0)], {('A', 'go'): DONE}, 'A').run(Context(clock=FakeClock()))
    assert not result.success and result.reason == "A: undeclared outcome 'went'"


def test_every_mission_starts_by_resetting_the_arm_and_fails_naming_it(clock):
    ports = FakePorts(clock)
    ports.arm_reset = Result(False, 'arm: transit configuration not reached: timeout')
    result, _ = run(ports, clock)
    assert not result.success
    assert result.reason == 'Initialise: arm: transit configuration not reached: timeout'
    assert names(ports) == ['wait_ready', 'reset_arm']


def test_a_second_mission_on_the_same_ports_starts_afresh(clock):
    ports = FakePorts(clock)
    ports.pick_results = [Result(False, UNREACHABLE, value=(0.9, 0.1))]   # mission 1 learns a block position
    first, _ = run(ports, clock)
    assert first.success
    ports.calls.clear()
    second, _ = run(ports, clock)
    assert second.success
    assert names(ports)[:3] == ['wait_ready', 'reset_arm', 'choose_approach']
    assert ports.calls[2] == ('choose_approach', (0.6, -0.2), 'pick')   # the search point, not mission 1's block
    assert [s for s, _ in second.history] == ['Initialise', 'TravelToBlock', 'ReorientAtBlock', 'Grasp',
                                              'TravelToDropoff', 'ReorientAtDropoff', 'Release']
    assert second.durations['TravelToBlock'] == pytest.approx(2.0)       # not mission 1's two visits
    assert first.durations['TravelToBlock'] == pytest.approx(4.0)


def test_arm_server_gone_mid_grasp_fails_at_once_naming_the_arm(clock):
    ports = FakePorts(clock)
    ports.pick_results = [Result(False, 'arm: action server /arm went away (no status for 5.2 s)')]
    result, _ = run(ports, clock)
    assert not result.success
    assert result.reason == 'Grasp: arm: action server /arm went away (no status for 5.2 s)'
    assert names(ports).count('pick') == 1          # not retried like a missed blob
    assert 'place' not in names(ports)


def test_place_out_of_reach_moves_the_base_once_then_places(clock):
    ports = FakePorts(clock)
    ports.place_results = [Result(False, UNREACHABLE + ' above the place point pose: no convergence')]
    result, _ = run(ports, clock)
    assert result.success
    assert [s for s, _ in result.history][-4:] == ['Release', 'TravelToDropoff', 'ReorientAtDropoff', 'Release']
    assert names(ports)[-5:] == ['place', 'choose_approach', 'drive_to', 'turn_to', 'place']


def test_place_out_of_reach_twice_fails_with_the_arms_reason(clock):
    ports = FakePorts(clock)
    ports.place_results = [Result(False, UNREACHABLE + ' (1)'), Result(False, UNREACHABLE + ' (2)')]
    result, _ = run(ports, clock)
    assert not result.success and result.final_state == FAILED
    assert result.reason == 'Release: ' + UNREACHABLE + ' (2)'
    assert names(ports).count('place') == 2


def test_a_failed_release_that_is_not_about_reach_does_not_move_the_base(clock):
    ports = FakePorts(clock)
    ports.place_results = [Result(False, 'timeout: arm did not answer')]
    result, _ = run(ports, clock)
    assert not result.success and result.reason == 'Release: timeout: arm did not answer'
    assert names(ports).count('place') == 1
