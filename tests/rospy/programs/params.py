#!/usr/bin/env python
# Parameters the rospy way: private/relative/global names, defaults, search, and the master proxy's items.
import rospy

rospy.init_node('configured')
rospy.set_param('/robot/arm/speed', 0.5)
rospy.set_param('~rate', 20)
rospy.set_param('robot/name', 'baxter')
print("speed", rospy.get_param('/robot/arm/speed'))
print("rate", rospy.get_param('~rate'), rospy.get_param('/configured/rate'))
print("name", rospy.get_param('robot/name'))
print("default", rospy.get_param('~missing', 'fallback'))
try:
    rospy.get_param('~missing')
except KeyError as e:
    print("KeyError", e)
print("has", rospy.has_param('~rate'), rospy.has_param('~nope'))
print("search", rospy.search_param('robot'))
master = rospy.get_master()
print("item", master['/robot/arm/speed'], '/robot/name' in master)
master['/robot/arm/limit'] = [1, 2, 3]
print("item set", rospy.get_param('/robot/arm/limit'))
print("tree", rospy.get_param('/robot/arm'))
rospy.delete_param('/robot')
print("deleted", rospy.has_param('/robot/name'))
code, msg, value = master.getParam('/robot/name')
print("raw getParam missing", code)
