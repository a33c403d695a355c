#!/usr/bin/env python
# tf2 as robot code uses it: a broadcaster on /tf, a static one, a listener's buffer and lookups.
import math

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped


def tf(parent, child, stamp, x, yaw):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x = x
    t.transform.rotation.z = math.sin(yaw / 2)
    t.transform.rotation.w = math.cos(yaw / 2)
    return t


def fmt(t):
    p, q = t.transform.translation, t.transform.rotation
    return "%s->%s t=(%.3f %.3f %.3f) q=(%.3f %.3f %.3f %.3f)" % (
        t.header.frame_id, t.child_frame_id, p.x, p.y, p.z, q.x, q.y, q.z, q.w)


rospy.init_node('tf_user')
buf = tf2_ros.Buffer(rospy.Duration(5))
listener = tf2_ros.TransformListener(buf)
static = tf2_ros.StaticTransformBroadcaster()
static.sendTransform(tf('base', 'camera', rospy.Time(0), 0.1, 0.0))
br = tf2_ros.TransformBroadcaster()
while br.pub_tf.get_num_connections() == 0:  # the listener's subscriber has connected
    rospy.sleep(0.05)
t0 = rospy.Time(100)
for i in range(10):
    br.sendTransform(tf('world', 'base', t0 + rospy.Duration(0.1 * i), 0.1 * i, 0.1 * i))
print("camera in base", fmt(buf.lookup_transform('base', 'camera', rospy.Time(0), rospy.Duration(10))))
print("can", bool(buf.can_transform('world', 'camera', t0 + rospy.Duration(0.45), rospy.Duration(10))))
print("interpolated", fmt(buf.lookup_transform('world', 'base', t0 + rospy.Duration(0.45))))
print("chained", fmt(buf.lookup_transform('world', 'camera', t0 + rospy.Duration(0.45))))
print("inverse", fmt(buf.lookup_transform('camera', 'world', t0 + rospy.Duration(0.3))))
print("latest stamp", buf.lookup_transform('world', 'camera', rospy.Time(0)).header.stamp.to_sec())
for name, args in [("unknown", ('world', 'nowhere', rospy.Time(0))),
                   ("future", ('world', 'base', t0 + rospy.Duration(5))),
                   ("past", ('world', 'base', t0 - rospy.Duration(5)))]:
    try:
        buf.lookup_transform(*args)
    except tf2_ros.LookupException:
        print(name, "LookupException")
    except tf2_ros.ExtrapolationException:
        print(name, "ExtrapolationException")
br.sendTransform(tf('elsewhere', 'island', t0, 1.0, 0.0))
rospy.sleep(0.5)
try:
    buf.lookup_transform('world', 'island', rospy.Time(0), rospy.Duration(0.5))
except tf2_ros.ConnectivityException:
    print("island ConnectivityException")
except tf2_ros.TransformException as e:
    print("island", type(e).__name__)
print("timeout", bool(buf.can_transform('world', 'late', rospy.Time(0), rospy.Duration(0.3))))
full = buf.lookup_transform_full('base', t0 + rospy.Duration(0.2), 'base', t0 + rospy.Duration(0.6), 'world')
print("full", fmt(full))
