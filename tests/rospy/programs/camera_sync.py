#!/usr/bin/env python
# Synchronized camera callbacks: Image + CameraInfo with equal stamps (TimeSynchronizer), a Cache.
import threading

import message_filters
import rospy
from sensor_msgs.msg import CameraInfo, Image

pairs = []
done = threading.Event()


def callback(image, camera_info):
    pairs.append((image.header.stamp.to_sec(), camera_info.header.stamp.to_sec(), image.width, camera_info.width))
    if len(pairs) == 4:
        done.set()


rospy.init_node('camera_sync')
image_sub = message_filters.Subscriber('camera/image', Image)
info_sub = message_filters.Subscriber('camera/info', CameraInfo)
cache = message_filters.Cache(image_sub, 10)
ts = message_filters.TimeSynchronizer([image_sub, info_sub], 10)
ts.registerCallback(callback)
pub_img = rospy.Publisher('camera/image', Image, queue_size=20)
pub_info = rospy.Publisher('camera/info', CameraInfo, queue_size=20)
deadline = rospy.get_time() + 20
while (pub_img.get_num_connections() == 0 or pub_info.get_num_connections() == 0) and rospy.get_time() < deadline:
    rospy.sleep(0.05)
rospy.sleep(0.5)
for i in range(4):
    stamp = rospy.Time(10 + i)
    img = Image(width=640, height=480, encoding='rgb8')
    img.header.stamp = stamp
    info = CameraInfo(width=640, height=480)
    info.header.stamp = stamp
    pub_img.publish(img)
    if i != 2:
        pub_info.publish(info)
    else:  # an info with another stamp: no pair for 12
        info.header.stamp = rospy.Time(12, 500)
        pub_info.publish(info)
    rospy.sleep(0.1)
img = Image(width=640)
img.header.stamp = rospy.Time(14)
pub_img.publish(img)
info = CameraInfo(width=640)
info.header.stamp = rospy.Time(14)
pub_info.publish(info)
print("synced", done.wait(10))
for p in pairs:
    print("pair %.0f %.0f %d %d" % p)
print("cache", cache.getOldestTime().to_sec(), cache.getLastestTime().to_sec(),
      len(cache.getInterval(rospy.Time(11), rospy.Time(13))), cache.getElemAfterTime(rospy.Time(11, 1)).header.stamp.secs,
      cache.getElemBeforeTime(rospy.Time(11, 1)).header.stamp.secs)
