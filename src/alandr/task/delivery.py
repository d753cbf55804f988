# SPDX-License-Identifier: BSD-3-Clause
"""The delivery mission: Initialise [-> SurveyBlock] -> TravelToBlock -> ReorientAtBlock -> Grasp -> TravelToDropoff
-> ReorientAtDropoff -> Release -> Done, or Failed(reason). Grasp -> SearchBlock -> TravelToBlock when the camera
saw no block around the expected point; LocateBlock when the block was dropped. When the ports offer
`survey_block`, Initialise goes to SurveyBlock first: oblique camera looks over the block region from base poses
outside it (the lidar cannot see the block, so the base keeps off the region until the camera has found it); a
block seen there is approached directly, else TravelToBlock goes to the region's centre as before.

The states hold the decisions (what to retry, when to move the base, when to give up); the mechanics come from an
injected `ports` object (the task node wraps actionlib clients and tf; tests pass fakes). Every port call receives
the time left in its state, so nothing waits longer than its state's timeout. Port methods return a `Result`.

Ports used (all times in seconds, points and poses in the `world` frame as (x, y) / (x, y, yaw)):
  wait_ready(timeout_s) -> Result                      clock, tf and a map made after the goal started
  reset_arm(timeout_s) -> Result                       arm in its transit configuration, suction off (nothing
                                                       of the previous mission carries over)
  map_coverage() -> float                              known fraction of the map around the block region
  mapping_pass(timeout_s) -> Result                    drive a short mapping route
  block_search_point() -> (x, y)                       the block region's centre
  dropoff_point() -> (x, y)
  choose_approach(target_xy, purpose) -> Result        value = base pose from which the arm reaches target_xy
                                                       (purpose 'pick' or 'place'); reason 'unreachable' if none
  drive_to(pose, timeout_s) -> Result                  reason 'blocked' when the way is blocked (we replan);
                                                       value = the pose actually approached, if the port refined it
  turn_to(yaw, timeout_s) -> Result
  pick(target_xy, timeout_s) -> Result                 value = block (x, y); reasons 'no blob', 'unreachable',
                                                       'suction not confirmed', 'timeout'
  holding() -> bool                                    the suction sensor
  locate_block(timeout_s) -> Result                    value = block (x, y), looking around with the camera
  search_block(timeout_s) -> Result                    value = block (x, y), looking over the whole block region
                                                       from other base poses; reason 'no blob' if not seen
  place(target_xy, timeout_s) -> Result                reason 'unreachable' when no place point is in reach from
                                                       here (the port then excludes this base pose from approaches)
  survey_block(timeout_s) -> Result  (optional)      value = block (x, y) seen from survey stops outside the
                                                       block region; not ok ('no blob', 'skipped') = not found
"""
import dataclasses
from typing import Any

from alandr.task.machine import DONE, FAILED, Context, State, StateFailure, StateMachine

NO_BLOB = 'no blob'
UNREACHABLE = 'unreachable'
SUCTION = 'suction not confirmed'
BLOCKED = 'blocked'


@dataclasses.dataclass
class Result:
    ok: bool
    reason: str = ''
    value: Any = None


@dataclasses.dataclass
class DeliveryParams:
    """Timeouts (s of sim time), retry limits and the map-coverage threshold of the mission."""

    init_timeout_s: float = 120.0
    travel_timeout_s: float = 300.0
    reorient_timeout_s: float = 60.0
    grasp_timeout_s: float = 180.0
    release_timeout_s: float = 90.0
    locate_timeout_s: float = 90.0
    min_map_coverage: float = 0.6       # below this known fraction, Initialise drives a mapping pass
    travel_attempts: int = 4            # visits of a travel state: the first try plus replans / base moves
    grasp_attempts: int = 3             # pick tries per visit of Grasp (look again, retry suction)
    grasp_visits: int = 3               # Grasp may be re-entered after moving the base or a dropped block
    search_timeout_s: float = 400.0     # SearchBlock: looking over the block region from other base poses
    survey_timeout_s: float = 240.0     # SurveyBlock: oblique looks from outside the block region
    release_visits: int = 2             # Release may be re-entered after moving the base (place unreachable)


class Initialise(State):
    outcomes = ('ready',)

    def __init__(self, ports, params):
        super().__init__('Initialise', params.init_timeout_s)
        self.ports, self.params = ports, params

    def execute(self, ctx):
        _require(self.ports.wait_ready(ctx.remaining()), 'not ready')
        _require(self.ports.reset_arm(ctx.remaining()), 'arm reset failed')
        if self.ports.map_coverage() < self.params.min_map_coverage:
            _require(self.ports.mapping_pass(ctx.remaining()), 'mapping pass failed')
        return 'ready'


class Travel(State):
    """Choose an approach pose for the target with the arm's reachability test, then drive there."""

    outcomes = ('arrived', 'replan')

    def __init__(self, name, ports, params, purpose):
        super().__init__(name, params.travel_timeout_s, params.travel_attempts)
        self.ports, self.purpose = ports, purpose

    def target(self, ctx):
        if self.purpose == 'pick':
            return ctx.blackboard.get('block_xy') or self.ports.block_search_point()
        return self.ports.dropoff_point()

    def execute(self, ctx):
        approach = self.ports.choose_approach(self.target(ctx), self.purpose)
        if not approach.ok:
            raise StateFailure(f'{UNREACHABLE}: {approach.reason}' if UNREACHABLE not in approach.reason
                               else approach.reason)
        ctx.blackboard[f'{self.purpose}_pose'] = approach.value
        drive = self.ports.drive_to(approach.value, ctx.remaining())
        if drive.ok:
            if drive.value is not None:     # the port refined the approach on the way (a better map near it)
                ctx.blackboard[f'{self.purpose}_pose'] = drive.value
            return 'arrived'
        if drive.reason.startswith(BLOCKED):
            ctx.reason = drive.reason
            return 'replan'
        raise StateFailure(drive.reason or 'drive failed')


class Reorient(State):
    outcomes = ('done',)

    def __init__(self, name, ports, params, purpose):
        super().__init__(name, params.reorient_timeout_s, params.travel_attempts)
        self.ports, self.purpose = ports, purpose

    def execute(self, ctx):
        pose = ctx.blackboard[f'{self.purpose}_pose']
        _require(self.ports.turn_to(pose[2], ctx.remaining()), 'turn failed')
        return 'done'


class Grasp(State):
    """Rough camera pose, locate, pick, transit: retried when the camera sees no blob or suction fails."""

    outcomes = ('grasped', 'move_base', 'search')

    def __init__(self, ports, params):
        super().__init__('Grasp', params.grasp_timeout_s, params.grasp_visits)
        self.ports, self.params = ports, params

    def execute(self, ctx):
        reasons = []
        for _ in range(self.params.grasp_attempts):
            target = ctx.blackboard.get('block_xy') or self.ports.block_search_point()
            pick = self.ports.pick(target, ctx.remaining())
            if pick.value is not None:
                ctx.blackboard['block_xy'] = pick.value
            if pick.ok:
                return 'grasped'
            reasons.append(pick.reason)
            if pick.reason.startswith(UNREACHABLE) and pick.value is not None:
                ctx.reason = pick.reason
                return 'move_base'      # the block was seen but is out of reach from here: move the base
            if not (pick.reason.startswith(NO_BLOB) or pick.reason.startswith(SUCTION)):
                break
        if reasons and all(r.startswith(NO_BLOB) for r in reasons) and not ctx.blackboard.get('searched'):
            ctx.reason = reasons[-1]
            return 'search'             # the block is not near the expected point: look over the region
        raise StateFailure('; '.join(reasons) or 'pick failed')


class TravelToDropoff(Travel):
    outcomes = ('arrived', 'replan', 'dropped')

    def __init__(self, ports, params):
        super().__init__('TravelToDropoff', ports, params, 'place')

    def execute(self, ctx):
        if not self.ports.holding():
            ctx.reason = 'block dropped'
            return 'dropped'
        outcome = super().execute(ctx)
        if not self.ports.holding():
            ctx.reason = 'block dropped on the way'
            return 'dropped'
        return outcome


class LocateBlock(State):
    """The suction sensor lost the block: find it again with the camera."""

    outcomes = ('found',)

    def __init__(self, ports, params):
        super().__init__('LocateBlock', params.locate_timeout_s, params.grasp_visits)
        self.ports = ports

    def execute(self, ctx):
        found = _require(self.ports.locate_block(ctx.remaining()), NO_BLOB)
        ctx.blackboard['block_xy'] = found.value
        return 'found'


class SearchBlock(State):
    """The camera saw no block around the expected point: look over the whole block region (once a mission)."""

    outcomes = ('found',)

    def __init__(self, ports, params):
        super().__init__('SearchBlock', params.search_timeout_s)
        self.ports = ports

    def execute(self, ctx):
        ctx.blackboard['searched'] = True
        found = _require(self.ports.search_block(ctx.remaining()), NO_BLOB)
        ctx.blackboard['block_xy'] = found.value
        return 'found'


class SurveyBlock(State):
    """Oblique camera looks over the block region from outside it; the block, if seen, becomes the pick target."""

    outcomes = ('found', 'not_found')

    def __init__(self, ports, params):
        super().__init__('SurveyBlock', params.survey_timeout_s)
        self.ports = ports

    def execute(self, ctx):
        found = self.ports.survey_block(ctx.remaining())
        if found.ok and found.value is not None:
            ctx.blackboard['block_xy'] = tuple(found.value)
            return 'found'
        ctx.reason = found.reason
        return 'not_found'


class Release(State):
    """Place the block; when the arm cannot reach any place point from where the base stands (it stopped off the
    approach), move the base: TravelToDropoff chooses an approach again (the port excludes the one that failed)."""

    outcomes = ('released', 'move_base')

    def __init__(self, ports, params):
        super().__init__('Release', params.release_timeout_s, params.release_visits)
        self.ports = ports

    def execute(self, ctx):
        placed = self.ports.place(self.ports.dropoff_point(), ctx.remaining())
        if placed.ok:
            return 'released'
        moves = ctx.blackboard.get('release_moves', 0)
        if placed.reason.startswith(UNREACHABLE) and moves + 1 < self.max_visits:
            ctx.blackboard['release_moves'] = moves + 1
            ctx.reason = placed.reason
            return 'move_base'
        raise StateFailure(placed.reason or 'release failed')


def _require(result, default_reason):
    if not result.ok:
        raise StateFailure(result.reason or default_reason)
    return result


def format_result(result):
    """The deliver command's report of a result (success, reason, elapsed, state_names, state_durations: a
    DeliverResult or alike): the outcome, then the states that took time.

    >>> from types import SimpleNamespace as R
    >>> print(format_result(R(success=False, reason='Grasp: arm: gone', elapsed=61.25, state_names=['Initialise',
    ...                       'Grasp', 'Release'], state_durations=[4.0, 57.25, 0.0])))
    deliver: failed: Grasp: arm: gone in 61.2 s
      Initialise             4.0 s
      Grasp                 57.2 s
    """
    lines = [f'deliver: {"success" if result.success else "failed: " + result.reason} in {result.elapsed:.1f} s']
    lines += [f'  {n:18s} {d:7.1f} s' for n, d in zip(result.state_names, result.state_durations) if d > 0]
    return '\n'.join(lines)


def build_delivery(ports, params=None, on_transition=None):
    """The delivery StateMachine over `ports` (see the module docstring)."""
    params = params or DeliveryParams()
    states = [Initialise(ports, params),
              Travel('TravelToBlock', ports, params, 'pick'),
              Reorient('ReorientAtBlock', ports, params, 'pick'),
              Grasp(ports, params),
              TravelToDropoff(ports, params),
              Reorient('ReorientAtDropoff', ports, params, 'place'),
              LocateBlock(ports, params),
              SearchBlock(ports, params),
              Release(ports, params)]
    survey = hasattr(ports, 'survey_block')
    if survey:
        states.append(SurveyBlock(ports, params))
    transitions = {
        ('Initialise', 'ready'): 'SurveyBlock' if survey else 'TravelToBlock',
        ('TravelToBlock', 'arrived'): 'ReorientAtBlock',
        ('TravelToBlock', 'replan'): 'TravelToBlock',
        ('ReorientAtBlock', 'done'): 'Grasp',
        ('Grasp', 'grasped'): 'TravelToDropoff',
        ('Grasp', 'move_base'): 'TravelToBlock',
        ('Grasp', 'search'): 'SearchBlock',
        ('SearchBlock', 'found'): 'TravelToBlock',
        ('TravelToDropoff', 'arrived'): 'ReorientAtDropoff',
        ('TravelToDropoff', 'replan'): 'TravelToDropoff',
        ('TravelToDropoff', 'dropped'): 'LocateBlock',
        ('LocateBlock', 'found'): 'TravelToBlock',
        ('ReorientAtDropoff', 'done'): 'Release',
        ('Release', 'released'): DONE,
        ('Release', 'move_base'): 'TravelToDropoff',
    }
    if survey:
        transitions[('SurveyBlock', 'found')] = 'TravelToBlock'
        transitions[('SurveyBlock', 'not_found')] = 'TravelToBlock'
    return StateMachine(states, transitions, 'Initialise', on_transition)


__all__ = ['Result', 'DeliveryParams', 'build_delivery', 'format_result', 'Context', 'DONE', 'FAILED', 'NO_BLOB',
           'UNREACHABLE', 'SUCTION', 'BLOCKED']
