#!/usr/bin/env python
# A subscriber printing the connection header of the first message of each of two publishers.
import threading

import rospy
from std_msgs.msg import String

seen = {}
both = threading.Event()


def on_msg(msg):
    seen.setdefault(msg.data, dict(msg._connection_header))
    if len(seen) == 2:
        both.set()


if __name__ == '__main__':
    rospy.init_node('cookie_jar')
    rospy.Subscriber('cookies', String, on_msg)
    print("both", both.wait(20), flush=True)
    for data in sorted(seen):
        header = seen[data]
        print(data, sorted((k, v) for k, v in header.items() if k != 'message_definition'), flush=True)
