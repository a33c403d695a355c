#!/usr/bin/env python
# A tf2 user of the simulated Baxter: the gripper in the robot's base frame, and one hand relative
# to the other, checked against a /tf message at its own stamp.
import math
import threading

import rospy
import tf2_ros
from tf2_msgs.msg import TFMessage

rospy.init_node('robot_tf_user')
buf = tf2_ros.Buffer(rospy.Duration(30))
listener = tf2_ros.TransformListener(buf)
raw = []
have = threading.Event()


def on_tf(msg):
    for t in msg.transforms:
        if t.child_frame_id == 'left_gripper' and not raw:
            raw.append(t)
            have.set()


sub = rospy.Subscriber('/tf', TFMessage, on_tf)
t = buf.lookup_transform('base', 'left_gripper', rospy.Time(0), rospy.Duration(60))
p = t.transform.translation
print("latest", t.header.frame_id, t.child_frame_id, all(math.isfinite(v) for v in (p.x, p.y, p.z)))
print("have raw", have.wait(30))
sample = raw[0]
at = buf.lookup_transform('base', 'left_gripper', sample.header.stamp, rospy.Duration(10))
d = [abs(a - b) for a, b in ((at.transform.translation.x, sample.transform.translation.x),
                             (at.transform.translation.y, sample.transform.translation.y),
                             (at.transform.translation.z, sample.transform.translation.z))]
print("at stamp equal", max(d) < 1e-9, at.header.stamp == sample.header.stamp)
hands = buf.lookup_transform('left_gripper', 'right_gripper', rospy.Time(0), rospy.Duration(10))
h = hands.transform.translation
print("hands apart %.2f m" % math.sqrt(h.x ** 2 + h.y ** 2 + h.z ** 2) if h.y or h.x else "hands together")
print("camera", buf.can_transform('base', 'right_hand_camera', rospy.Time(0), rospy.Duration(10)))
