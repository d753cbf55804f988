# SPDX-License-Identifier: BSD-3-Clause
"""The action client of the nodes, tools and checkers (task_node, planner_node, goto, deliver, run_trials)."""
import threading

import actionlib
import rospy


class GoalClient(actionlib.SimpleActionClient):
    """actionlib.SimpleActionClient without its two goal-handle races.

    (1) The stock send_goal publishes the goal and only then records its handle, and the status, feedback and result
    callbacks drop whatever arrives in between (actionlib issue #206, logged as the ERROR "Got a transition callback
    on a goal handle that we're not tracking"). Usually that is the goal's acknowledgement, but a goal the server
    finishes at once (the arm already where it is sent) can lose its DONE, and wait_for_result then never returns.
    Here send_goal and the callbacks' check share a lock, so a callback waits until the handle is recorded.
    (2) After a goal has been replaced, the old goal's late status and feedback are dropped with a DEBUG line
    instead of an ERROR. Everything else is the stock client."""

    def __init__(self, ns, ActionSpec):
        self._handle_lock = threading.RLock()
        super().__init__(ns, ActionSpec)

    def send_goal(self, goal, done_cb=None, active_cb=None, feedback_cb=None):
        with self._handle_lock:
            super().send_goal(goal, done_cb, active_cb, feedback_cb)

    def _tracking(self, gh, what):
        with self._handle_lock:  # waits while send_goal records the handle
            if gh == self.gh:
                return True
        rospy.logdebug('%s: %s of a replaced goal ignored', self.action_client.ns, what)
        return False

    def _handle_transition(self, gh):
        if self._tracking(gh, 'status'):
            super()._handle_transition(gh)

    def _handle_feedback(self, gh, feedback):
        if self._tracking(gh, 'feedback'):
            super()._handle_feedback(gh, feedback)
