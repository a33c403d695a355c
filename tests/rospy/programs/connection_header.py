#!/usr/bin/env python
# Custom connection headers (Publisher(headers=...)) as the subscriber sees them.
import threading

import rospy
from std_msgs.msg import String

got = threading.Event()
seen = {}


def on_msg(msg):
    seen.update(msg._connection_header)
    got.set()


if __name__ == '__main__':
    rospy.init_node('cookie_jar')
    rospy.Subscriber('cookies', String, on_msg)
    pub = rospy.Publisher('cookies', String, headers={'cookies': 'oatmeal'}, latch=True, queue_size=1)
    pub.publish("nom")
    print("received", got.wait(10))
    print("cookies", seen.get('cookies'), "callerid", seen.get('callerid'), "topic", seen.get('topic'))
