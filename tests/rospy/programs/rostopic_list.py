#!/usr/bin/env python
# What `rostopic list -v` / `rosnode info` do with the master API (rospy.get_master() adds the
# caller id), on this node's own topics.
import time

import rospy
from std_msgs.msg import String
from geometry_msgs.msg import PoseStamped

rospy.init_node('lister')
pubs = [rospy.Publisher('/survey/pose', PoseStamped, queue_size=1),
        rospy.Publisher('/survey/status', String, queue_size=1)]
sub = rospy.Subscriber('/survey/cmd', String, lambda m: None)
srv_name = None
me = rospy.get_name()
master = rospy.get_master()


def mine(entries):
    return sorted(e for e in entries if e[0].startswith('/survey'))


deadline = time.time() + 20
while time.time() < deadline:
    code, msg, state = master.getSystemState()
    pubs_, subs_, _ = state
    if len(mine(pubs_)) == 2 and len(mine(subs_)) == 1:
        break
    time.sleep(0.1)
print("code", code)
for topic, nodes in mine(pubs_):
    print("published", topic, me in nodes)
for topic, nodes in mine(subs_):
    print("subscribed", topic, me in nodes)
code, _, topics = master.getPublishedTopics('/survey')
print("getPublishedTopics", code, mine(topics))
code, _, types = master.getTopicTypes()
print("getTopicTypes", code, mine(types))
print("rospy.get_published_topics", mine(rospy.get_published_topics('/survey')))
code, _, uri = master.lookupNode(me)
print("lookupNode self", code, bool(uri))
code, _, uri = master.lookupNode('/no_such_node')
print("lookupNode unknown", code, repr(uri))
code, _, uri = master.getUri()
print("getUri", code, bool(uri))
