# SPDX-License-Identifier: BSD-3-Clause
"""alandr.nodes.trial_worker without a master: the deliver goal's result is read after it has arrived."""
import time
import types

import pytest

from alandr.nodes import trial_worker
from alandr.trials.results import TrialRecord
from alandr.trials.tracking import TrialTracking


class LateResultClient:
    """The deliver action as the worker sees it when the status topic says SUCCEEDED before the result topic brings
    the result (a live run lost seed 2's result and state times that way)."""

    def __init__(self, result_after_calls):
        self.calls, self.after = 0, result_after_calls

    def send_goal(self, goal, feedback_cb=None):
        self.goal = goal

    def get_state(self):
        return 3                                 # SUCCEEDED from the status topic at once

    def get_result(self):
        self.calls += 1
        if self.calls <= self.after:
            return None
        return types.SimpleNamespace(success=True, reason='', state_names=['Initialise', 'SurveyBlock'],
                                     state_durations=[30.0, 70.0])

    def get_goal_status_text(self):
        return ''


@pytest.fixture
def worker(monkeypatch):
    monkeypatch.setattr(trial_worker.rospy, 'get_time', lambda: 100.0 + time.monotonic())
    cfg = {'world': '/w.yaml', 'sim_timeout': 60.0, 'wall_timeout': 60.0, 'mode': 'slam'}
    return trial_worker.Worker(cfg, types.SimpleNamespace(poll=lambda: None, returncode=None))


def test_a_result_that_comes_after_the_status_is_waited_for(worker):
    worker.client = LateResultClient(result_after_calls=5)
    record = TrialRecord(seed=2, success=False)
    worker._deliver(record, TrialTracking())
    assert record.task_success and record.task_reason == ''
    assert record.state_durations == {'Initialise': 30.0, 'SurveyBlock': 70.0}


def test_a_result_that_never_comes_is_named(worker):
    worker.client = LateResultClient(result_after_calls=10 ** 9)
    record = TrialRecord(seed=3, success=False)
    t0 = time.monotonic()
    worker._deliver(record, TrialTracking())
    assert time.monotonic() - t0 < 20.0          # 10 s of (here: wall-clock) sim time, not the trial's timeout
    assert not record.task_success and record.state_durations == {}
    assert record.task_reason == 'deliver: goal SUCCEEDED without a reason'
