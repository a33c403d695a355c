#!/usr/bin/env python
# Points and poses moved between frames with tf2_geometry_msgs, as perception code does.
import math

import rospy
import tf2_geometry_msgs
import tf2_ros
from geometry_msgs.msg import PointStamped, PoseStamped, TransformStamped, Vector3Stamped

rospy.init_node('point_mover')
buf = tf2_ros.Buffer()
listener = tf2_ros.TransformListener(buf)
static = tf2_ros.StaticTransformBroadcaster()
t = TransformStamped()
t.header.frame_id = 'base'
t.child_frame_id = 'hand'
t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = 0.5, -0.2, 1.0
t.transform.rotation.z, t.transform.rotation.w = math.sin(math.pi / 4), math.cos(math.pi / 4)
static.sendTransform(t)
tr = buf.lookup_transform('base', 'hand', rospy.Time(0), rospy.Duration(10))
p = PointStamped()
p.header.frame_id = 'hand'
p.point.x, p.point.y, p.point.z = 1.0, 0.0, 0.5
q = tf2_geometry_msgs.do_transform_point(p, tr)
print("point %s %.3f %.3f %.3f" % (q.header.frame_id, q.point.x, q.point.y, q.point.z))
v = Vector3Stamped()
v.header.frame_id = 'hand'
v.vector.x = 1.0
w = tf2_geometry_msgs.do_transform_vector3(v, tr)
print("vector %.3f %.3f %.3f" % (w.vector.x, w.vector.y, w.vector.z))
pose = PoseStamped()
pose.header.frame_id = 'hand'
pose.pose.position.y = 1.0
pose.pose.orientation.w = 1.0
out = tf2_geometry_msgs.do_transform_pose(pose, tr)
o = out.pose.orientation
sign = 1 if o.w >= 0 else -1
print("pose %.3f %.3f %.3f q %.3f %.3f %.3f %.3f" % (out.pose.position.x, out.pose.position.y, out.pose.position.z,
                                                   sign * o.x, sign * o.y, sign * o.z, sign * o.w))
via = buf.transform(p, 'base')
print("buffer.transform %s %.3f %.3f %.3f" % (via.header.frame_id, via.point.x, via.point.y, via.point.z))
