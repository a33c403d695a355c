#!/usr/bin/env python
"""A SimpleActionServer with feedback, preemption and abort (unmodified rospy/actionlib code)."""
import actionlib
import rospy
from hrc_test_actions.msg import CountdownAction, CountdownFeedback, CountdownResult, Stamp


class CountdownServer:
    def __init__(self, name):
        self.server = actionlib.SimpleActionServer(name, CountdownAction, self.execute, auto_start=False)
        self.server.start()

    def execute(self, goal):
        if goal.start < 0:
            self.server.set_aborted(CountdownResult(final=goal.start, outcome="negative"), "negative start")
            return
        n = goal.start
        rate = rospy.Rate(1.0 / goal.period)
        while n > 0:
            if self.server.is_preempt_requested() or rospy.is_shutdown():
                self.server.set_preempted(CountdownResult(final=n, outcome="preempted"), f"stopped at {n}")
                return
            self.server.publish_feedback(CountdownFeedback(remaining=n, last=Stamp(rospy.Time.now(), "step")))
            n -= 1
            rate.sleep()
        self.server.set_succeeded(CountdownResult(final=0, outcome="done"))


if __name__ == "__main__":
    rospy.init_node("countdown_server")
    CountdownServer(rospy.get_param("~action", "countdown"))
    print("ready", flush=True)
    rospy.spin()
