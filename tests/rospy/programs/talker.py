#!/usr/bin/env python
# The ROS wiki's talker, stopping after ~count messages.
import rospy
from std_msgs.msg import String


def talker():
    pub = rospy.Publisher('chatter', String, queue_size=10)
    rospy.init_node('talker', anonymous=True)
    count = rospy.get_param('~count', 50)
    rate = rospy.Rate(10)  # 10hz
    i = 0
    while not rospy.is_shutdown() and i < count:
        hello_str = "hello world %s" % i
        rospy.loginfo(hello_str)
        pub.publish(hello_str)
        rate.sleep()
        i += 1


if __name__ == '__main__':
    try:
        talker()
    except rospy.ROSInterruptException:
        pass
