# SPDX-License-Identifier: BSD-3-Clause
"""The action client of nodes that replace goals (task_node, planner_node, goto, deliver, run_trials)."""
import actionlib
import rospy


class GoalClient(actionlib.SimpleActionClient):
    """actionlib.SimpleActionClient that ignores the late status and feedback of a goal it has replaced.

    Sending a goal while another is active drops the old goal's handle, but the server's status and feedback for the
    old goal can still be in flight. The stock client logs each of them as an ERROR ("Got a transition callback on
    a goal handle that we're not tracking"); for a node that replaces goals on purpose they are expected, so they
    are dropped with a DEBUG line. Everything else is the stock client."""

    def _handle_transition(self, gh):
        if gh != self.gh:
            rospy.logdebug('%s: status of a replaced goal ignored', self.action_client.ns)
            return
        super()._handle_transition(gh)

    def _handle_feedback(self, gh, feedback):
        if gh != self.gh:
            rospy.logdebug('%s: feedback of a replaced goal ignored', self.action_client.ns)
            return
        super()._handle_feedback(gh, feedback)
