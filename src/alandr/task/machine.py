# SPDX-License-Identifier: BSD-3-Clause
"""A small state machine with declared outcomes, per-state timeouts and visit limits.

Modelled on executive_smach's State/StateMachine (states declare their outcomes, the machine maps each outcome to
the next state), minus its mutable defaults and global imports, plus what a mission that must never hang needs:

1. every state has a timeout: the state receives its deadline and must pass it on to whatever it waits for; when a
   state still overruns, the machine ends in FAILED with the reason "<state>: timeout";
2. every state has a visit limit, so a retry loop (look again, replan) ends in FAILED instead of cycling forever;
3. an exception inside a state ends the run in FAILED with the exception's message, never in a crash.

Time comes from an injected clock (sim time in the node, a fake in tests).
"""
import dataclasses
import logging
from typing import Callable, Dict, List, Optional, Sequence, Tuple

log = logging.getLogger(__name__)

DONE = 'Done'
FAILED = 'Failed'


class StateFailure(Exception):
    """Raised by a state (or a port it calls) to end the mission in FAILED with this reason."""


@dataclasses.dataclass
class Context:
    """What a state sees: the clock, its deadline, the shared blackboard and the reason of the last failure."""

    clock: Callable[[], float]
    deadline: float = float('inf')
    blackboard: dict = dataclasses.field(default_factory=dict)
    reason: str = ''

    def remaining(self):
        """Seconds left before this state's deadline (never negative)."""
        return max(0.0, self.deadline - self.clock())


class State:
    """One step of a mission. Subclasses set `outcomes` and implement execute(ctx) -> one of them."""

    outcomes: Tuple[str, ...] = ()

    def __init__(self, name: str, timeout_s: float, max_visits: int = 1):
        if timeout_s <= 0:
            raise ValueError(f'state {name}: timeout_s must be positive, got {timeout_s}')
        if max_visits < 1:
            raise ValueError(f'state {name}: max_visits must be at least 1, got {max_visits}')
        self.name = name
        self.timeout_s = timeout_s
        self.max_visits = max_visits

    def execute(self, ctx: Context) -> str:
        raise NotImplementedError


@dataclasses.dataclass
class RunResult:
    success: bool
    final_state: str
    reason: str
    durations: Dict[str, float]
    history: List[Tuple[str, str]]  # (state, outcome) in the order they happened


class StateMachine:
    """Runs states from `initial` until DONE or FAILED.

    transitions maps (state name, outcome) to the next state name; every declared outcome of every state must be
    mapped, which is checked when the machine is built.
    """

    def __init__(self, states: Sequence[State], transitions: Dict[Tuple[str, str], str], initial: str,
                 on_transition: Optional[Callable[[str, str, float], None]] = None):
        self.states = {s.name: s for s in states}
        if len(self.states) != len(states):
            raise ValueError('state names must be unique')
        if initial not in self.states:
            raise ValueError(f'initial state {initial!r} is not a state')
        known = set(self.states) | {DONE, FAILED}
        for state in states:
            for outcome in state.outcomes:
                target = transitions.get((state.name, outcome))
                if target is None:
                    raise ValueError(f'state {state.name}: outcome {outcome!r} has no transition')
                if target not in known:
                    raise ValueError(f'state {state.name}: outcome {outcome!r} leads to unknown state {target!r}')
        for (name, outcome) in transitions:
            if name not in self.states or outcome not in self.states[name].outcomes:
                raise ValueError(f'transition from ({name!r}, {outcome!r}) does not match a declared outcome')
        self.transitions = dict(transitions)
        self.initial = initial
        self.on_transition = on_transition or (lambda state, reason, elapsed: None)

    def run(self, ctx: Context) -> RunResult:
        start = ctx.clock()
        durations = {name: 0.0 for name in self.states}
        visits = {name: 0 for name in self.states}
        history = []
        current = self.initial
        while current not in (DONE, FAILED):
            state = self.states[current]
            visits[current] += 1
            if visits[current] > state.max_visits:
                ctx.reason = f'{current}: gave up after {state.max_visits} attempts ({ctx.reason or "no reason"})'
                current = FAILED
                break
            self.on_transition(current, ctx.reason, ctx.clock() - start)
            entered = ctx.clock()
            ctx.deadline = entered + state.timeout_s
            try:
                outcome = state.execute(ctx)
            except StateFailure as err:
                outcome, ctx.reason = None, f'{current}: {err}'
            except Exception as err:  # a bug or a dead server must end the mission, not hang or crash it
                log.exception('state %s raised', current)
                outcome, ctx.reason = None, f'{current}: {type(err).__name__}: {err}'
            durations[current] += ctx.clock() - entered
            if outcome is not None and ctx.clock() > ctx.deadline:
                outcome, ctx.reason = None, f'{current}: timeout after {state.timeout_s:.1f} s'
            if outcome is not None and outcome not in state.outcomes:
                outcome, ctx.reason = None, f'{current}: undeclared outcome {outcome!r}'
            history.append((current, outcome if outcome is not None else 'failed'))
            current = FAILED if outcome is None else self.transitions[(current, outcome)]
        elapsed = ctx.clock() - start
        self.on_transition(current, ctx.reason, elapsed)
        success = current == DONE
        return RunResult(success=success, final_state=current, reason='' if success else ctx.reason,
                         durations=durations, history=history)
