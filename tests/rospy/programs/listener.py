#!/usr/bin/env python
# The ROS wiki's listener, leaving after three messages.
import rospy
from std_msgs.msg import String

heard = []


def callback(data):
    heard.append(data.data)
    if len(heard) == 3:
        print("I heard 3 messages starting with %r" % data.data.split()[0], flush=True)
        rospy.signal_shutdown("heard enough")


def listener():
    rospy.init_node('listener', anonymous=True)
    rospy.Subscriber("chatter", String, callback)
    rospy.spin()


if __name__ == '__main__':
    listener()
