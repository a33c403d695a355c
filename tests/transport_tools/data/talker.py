#!/usr/bin/env python
"""rospy tutorial talker, plus a latched pose (unmodified rospy code)."""
import rospy
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import String


def talker():
    rospy.init_node("talker", anonymous=False)
    pub = rospy.Publisher("chatter", String, queue_size=10)
    pose = rospy.Publisher("pose", PoseStamped, queue_size=1, latch=True)
    msg = PoseStamped()
    msg.header.frame_id = "base"
    msg.pose.position.x = 1.5
    msg.pose.orientation.w = 1.0
    pose.publish(msg)
    rate = rospy.Rate(20)
    i = 0
    while not rospy.is_shutdown():
        pub.publish(f"hello world {i}")
        i += 1
        rate.sleep()


if __name__ == "__main__":
    try:
        talker()
    except rospy.ROSInterruptException:
        pass
