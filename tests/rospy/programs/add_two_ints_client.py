#!/usr/bin/env python
# The ROS wiki's service client (`import *`, a ServiceProxy, usage from the command line).
from __future__ import print_function

import sys

import rospy
from beginner_tutorials.srv import *


def add_two_ints_client(x, y):
    rospy.wait_for_service('add_two_ints', timeout=20)
    try:
        add_two_ints = rospy.ServiceProxy('add_two_ints', AddTwoInts)
        resp1 = add_two_ints(x, y)
        return resp1.sum
    except rospy.ServiceException as e:
        print("Service call failed: %s" % e)


if __name__ == "__main__":
    argv = rospy.myargv()
    if len(argv) == 3:
        x, y = int(argv[1]), int(argv[2])
    else:
        print("%s [x y]" % argv[0])
        sys.exit(1)
    print("Requesting %s+%s" % (x, y))
    print("%s + %s = %s" % (x, y, add_two_ints_client(x, y)))
