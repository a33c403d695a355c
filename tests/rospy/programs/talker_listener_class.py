#!/usr/bin/env python
# A node written as a class: a Timer publishes, a subscriber on a remappable topic counts.
import threading

import rospy
from std_msgs.msg import Int32


class Echo(object):
    def __init__(self):
        self.done = threading.Event()
        self.values = []
        self.sub = rospy.Subscriber("numbers", Int32, self.on_number, queue_size=10)
        self.pub = rospy.Publisher("numbers", Int32, queue_size=10)
        self.n = 0
        self.timer = rospy.Timer(rospy.Duration(0.05), self.tick)

    def tick(self, event):
        if self.pub.get_num_connections() > 0:
            self.pub.publish(Int32(self.n))
            self.n += 1

    def on_number(self, msg):
        if len(self.values) < 5 and (not self.values or msg.data == self.values[-1] + 1):
            self.values.append(msg.data)
        if len(self.values) == 5:
            self.done.set()


if __name__ == '__main__':
    rospy.init_node('echo')
    node = Echo()
    ok = node.done.wait(20)
    node.timer.shutdown()
    print("consecutive", ok, len(node.values), rospy.resolve_name("numbers"))
