#!/usr/bin/env python
# A publisher told when subscribers come and go (rospy.SubscribeListener), greeting each one.
import threading

import rospy
from std_msgs.msg import String

events = []
greeted = threading.Event()


class Greeter(rospy.SubscribeListener):
    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        events.append("subscribe %s" % topic_name)
        peer_publish(String("welcome"))

    def peer_unsubscribe(self, topic_name, num_peers):
        events.append("unsubscribe %s %d" % (topic_name, num_peers))


def on_msg(msg):
    if msg.data == "welcome":
        greeted.set()


if __name__ == '__main__':
    rospy.init_node('greeter')
    pub = rospy.Publisher('greetings', String, subscriber_listener=Greeter(), queue_size=1)
    sub = rospy.Subscriber('greetings', String, on_msg)
    print("greeted", greeted.wait(10))
    sub.unregister()
    deadline = rospy.get_time() + 10
    while len(events) < 2 and rospy.get_time() < deadline:
        rospy.sleep(0.05)
    print("\n".join(events))
