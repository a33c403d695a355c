#!/usr/bin/env python
# A subscriber printing every message it got once the file named by argv[2] exists.
import os
import sys

import rospy
from std_msgs.msg import String

heard = []

if __name__ == '__main__':
    label, stop = sys.argv[1], sys.argv[2]
    rospy.init_node('guest_' + label)
    rospy.Subscriber('greet', String, lambda m: heard.append(m.data))
    deadline = rospy.get_time() + 30
    while not heard and rospy.get_time() < deadline:
        rospy.sleep(0.02)
    print(label, "first", heard[:1], flush=True)
    while not os.path.exists(stop) and rospy.get_time() < deadline:
        rospy.sleep(0.02)
    rospy.sleep(0.5)
    print(label, "heard", heard, flush=True)
