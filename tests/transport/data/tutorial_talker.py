#!/usr/bin/env python
# The rospy tutorial talker, unmodified (wiki.ros.org/ROS/Tutorials/WritingPublisherSubscriber):
# its Publisher is created BEFORE rospy.init_node. Kept verbatim, hence:
# ruff: noqa: I001, UP031
import rospy
from std_msgs.msg import String

def talker():
    pub = rospy.Publisher('chatter', String, queue_size=10)
    rospy.init_node('talker', anonymous=True)
    rate = rospy.Rate(10) # 10hz
    while not rospy.is_shutdown():
        hello_str = "hello world %s" % rospy.get_time()
        rospy.loginfo(hello_str)
        pub.publish(hello_str)
        rate.sleep()

if __name__ == '__main__':
    try:
        talker()
    except rospy.ROSInterruptException:
        pass
