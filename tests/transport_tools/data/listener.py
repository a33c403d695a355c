#!/usr/bin/env python
"""rospy tutorial listener: prints what it hears, exits after three messages."""
import sys

import rospy
from std_msgs.msg import String

heard = []


def callback(data):
    rospy.loginfo(rospy.get_caller_id() + " I heard %s", data.data)
    heard.append(data.data)
    print("heard", data.data, flush=True)
    if len(heard) == 3:
        rospy.signal_shutdown("heard enough")


def listener():
    rospy.init_node("listener", anonymous=True)
    rospy.Subscriber("chatter", String, callback)
    rospy.spin()
    print("argv", " ".join(rospy.myargv(argv=sys.argv)[1:]), flush=True)


if __name__ == "__main__":
    listener()
