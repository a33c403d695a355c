#!/usr/bin/env python
# A tool written with rosgraph.Master: values back, errors as exceptions, names from rosgraph.names.
import time

import rosgraph
import rosgraph.names
import rospy
from std_msgs.msg import String

rospy.init_node('inspector')
pub = rospy.Publisher('/inspect/out', String, queue_size=1)
m = rosgraph.Master('/inspector_tool')
deadline = time.time() + 20
while time.time() < deadline and ['/inspect/out', 'std_msgs/String'] not in m.getPublishedTopics('/inspect'):
    time.sleep(0.1)
print("published", ['/inspect/out', 'std_msgs/String'] in m.getPublishedTopics('/inspect'))
print("types", ['/inspect/out', 'std_msgs/String'] in m.getTopicTypes())
pubs, subs, srvs = m.getSystemState()
print("state", ['/inspect/out', ['/inspector']] in pubs)
print("lookupNode", bool(m.lookupNode('/inspector')))
try:
    m.lookupNode('/nobody_here')
except rosgraph.MasterError as e:
    print("MasterError", type(e).__name__, isinstance(e, rosgraph.masterapi.MasterException))
m.setParam('/inspect/gain', 2.5)
m.setParam('/inspect/nested', {'a': 1, 'b': [1, 2]})
print("getParam", m.getParam('/inspect/gain'), m.getParam('/inspect/nested'))
print("hasParam", m.hasParam('/inspect/gain'), m.hasParam('/inspect/none'))
print("searchParam", m.searchParam('gain') if False else m.searchParam('inspect'))
print("names", sorted(n for n in m.getParamNames() if n.startswith('/inspect')))
m.deleteParam('/inspect/gain')
try:
    m.getParam('/inspect/gain')
except rosgraph.MasterError as e:
    print("deleted", type(e).__name__)
print("names", rosgraph.names.ns_join('/a', 'b'), rosgraph.names.is_global('/x'),
      rosgraph.names.resolve_name('~p', '/ns/node'), rosgraph.names.namespace('/a/b/c'))
print("online", rosgraph.is_master_online())
