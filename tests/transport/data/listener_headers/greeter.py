#!/usr/bin/env python
# A publisher greeting each subscribing node with peer_publish and reporting who comes and goes.
import rospy
from std_msgs.msg import String

events = []


class Greeter(rospy.SubscribeListener):
    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        events.append("subscribe")
        print("subscribe", topic_name, flush=True)
        peer_publish(String(f"welcome {events.count('subscribe')}"))

    def peer_unsubscribe(self, topic_name, num_peers):
        events.append("unsubscribe")
        print("unsubscribe", topic_name, num_peers, flush=True)


if __name__ == '__main__':
    rospy.init_node('greeter')
    pub = rospy.Publisher('greet', String, subscriber_listener=Greeter(), queue_size=10)
    print("ready", flush=True)
    deadline = rospy.get_time() + 60
    while events.count("unsubscribe") < 2 and rospy.get_time() < deadline and not rospy.is_shutdown():
        rospy.sleep(0.05)
