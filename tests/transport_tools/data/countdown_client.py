#!/usr/bin/env python
"""A SimpleActionClient: one goal to the end, one cancelled (unmodified rospy/actionlib code)."""
import sys

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from hrc_test_actions.msg import CountdownAction, CountdownGoal

if __name__ == "__main__":
    rospy.init_node("countdown_client")
    client = actionlib.SimpleActionClient("countdown", CountdownAction)
    if not client.wait_for_server(rospy.Duration(15)):
        print("no server", flush=True)
        sys.exit(1)
    feedback = []
    client.send_goal(CountdownGoal(start=3, period=0.05), feedback_cb=lambda f: feedback.append(f.remaining))
    client.wait_for_result(rospy.Duration(15))
    print("state", GoalStatus.to_string(client.get_state()), "final", client.get_result().final,
          "feedback", feedback, flush=True)
    client.send_goal(CountdownGoal(start=1000, period=0.05))
    rospy.sleep(0.3)
    client.cancel_goal()
    client.wait_for_result(rospy.Duration(15))
    state = GoalStatus.to_string(client.get_state())
    print("state", state, "outcome", client.get_result().outcome, flush=True)
