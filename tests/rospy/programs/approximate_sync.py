#!/usr/bin/env python
# Stereo-style callbacks within a slop (ApproximateTimeSynchronizer), fed through SimpleFilters.
import message_filters
import rospy
import rospy.rostime
from sensor_msgs.msg import Image

rospy.rostime.set_rostime_initialized(True)  # filters read the clock; no node needed
left, right = message_filters.SimpleFilter(), message_filters.SimpleFilter()
sync = message_filters.ApproximateTimeSynchronizer([left, right], queue_size=5, slop=0.05)
out = []
sync.registerCallback(lambda l, r, tag: out.append((tag, l.header.stamp.to_nsec(), r.header.stamp.to_nsec())), "pair")


def image(stamp_ns):
    m = Image()
    m.header.stamp = rospy.Time(0, 0) + rospy.Duration(0, stamp_ns)
    return m


for i in range(5):
    left.signalMessage(image(1000000000 + i * 100000000))
    right.signalMessage(image(1000000000 + i * 100000000 + (20000000 if i % 2 else 80000000)))
for tag, a, b in out:
    print(tag, a, b, abs(a - b))
exact = message_filters.TimeSynchronizer([left, right], 3)
seen = []
exact.registerCallback(lambda l, r: seen.append(l.header.stamp.to_nsec()))
for ns in (5, 6, 7):
    right.signalMessage(image(ns * 1000000000))
for ns in (6, 7, 8):
    left.signalMessage(image(ns * 1000000000))
print("exact", seen)
