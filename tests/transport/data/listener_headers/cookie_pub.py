#!/usr/bin/env python
# A latched publisher with extra connection headers (argv: node name, then key=value pairs).
import sys

import rospy
from std_msgs.msg import String

if __name__ == '__main__':
    name, pairs = sys.argv[1], sys.argv[2:]
    rospy.init_node(name)
    headers = dict(p.split("=", 1) for p in pairs) or None
    pub = rospy.Publisher('cookies', String, headers=headers, latch=True, queue_size=1)
    pub.publish("from " + name)
    rospy.spin()
