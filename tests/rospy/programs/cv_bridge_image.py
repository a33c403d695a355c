#!/usr/bin/env python
# Camera images through cv_bridge: numpy in, sensor_msgs/Image over a topic, numpy out; JPEG/PNG too.
import hashlib
import threading

import numpy as np
import rospy
from cv_bridge import CvBridge, CvBridgeError
from sensor_msgs.msg import Image

bridge = CvBridge()
got = []
arrived = threading.Event()


def on_image(msg):
    got.append(msg)
    arrived.set()


def digest(a):
    return hashlib.sha1(np.ascontiguousarray(a).tobytes()).hexdigest()[:12]


rospy.init_node('image_user')
rospy.Subscriber('image', Image, on_image)
pub = rospy.Publisher('image', Image, queue_size=1, latch=True)
rgb = np.zeros((48, 64, 3), np.uint8)
rgb[..., 0] = np.arange(64, dtype=np.uint8)[None, :] * 4
rgb[..., 1] = np.arange(48, dtype=np.uint8)[:, None] * 5
rgb[10:20, 30:40, 2] = 200
msg = bridge.cv2_to_imgmsg(rgb, encoding="rgb8")
print("msg", msg.encoding, msg.height, msg.width, msg.step, msg.is_bigendian, len(msg.data))
pub.publish(msg)
print("arrived", arrived.wait(10))
back = bridge.imgmsg_to_cv2(got[0])
print("passthrough", back.shape, back.dtype, digest(back) == digest(rgb))
bgr = bridge.imgmsg_to_cv2(got[0], "bgr8")
print("bgr8", bgr.shape, digest(bgr) == digest(rgb[..., ::-1]))
mono = bridge.imgmsg_to_cv2(got[0], "mono8")
print("mono8", mono.shape, mono.dtype, digest(mono))
m16 = bridge.imgmsg_to_cv2(got[0], "mono16")
print("mono16", m16.dtype, int(m16.max()), digest(m16))
depth = (np.arange(12, dtype=np.float32).reshape(3, 4) / 4)
dmsg = bridge.cv2_to_imgmsg(depth)
print("depth", dmsg.encoding, dmsg.step, bridge.imgmsg_to_cv2(dmsg).tolist()[1])
u16 = np.arange(6, dtype=np.uint16).reshape(2, 3) * 1000
print("mono16 msg", bridge.cv2_to_imgmsg(u16, "mono16").encoding, bridge.imgmsg_to_cv2(bridge.cv2_to_imgmsg(u16, "mono16")).tolist())
print("mono16 to mono8", bridge.imgmsg_to_cv2(bridge.cv2_to_imgmsg(u16 + 128, "mono16"), "mono8").tolist())
print("mono16 to bgr8", bridge.imgmsg_to_cv2(bridge.cv2_to_imgmsg(u16, "mono16"), "bgr8")[1].tolist())
try:
    bridge.cv2_to_imgmsg(rgb, encoding="mono8")
except CvBridgeError as e:
    print("CvBridgeError", isinstance(e, TypeError))
try:
    bridge.cv2_to_imgmsg([1, 2, 3])
except TypeError:
    print("TypeError for a list")
png = bridge.cv2_to_compressed_imgmsg(rgb[..., ::-1], dst_format="png")
print("png", png.format, digest(bridge.compressed_imgmsg_to_cv2(png)) == digest(rgb[..., ::-1]))
print("png rgb8", digest(bridge.compressed_imgmsg_to_cv2(png, "rgb8")) == digest(rgb))
jpg = bridge.cv2_to_compressed_imgmsg(rgb[..., ::-1])
dec = bridge.compressed_imgmsg_to_cv2(jpg)
print("jpg", jpg.format, dec.shape, int(np.abs(dec.astype(int) - rgb[..., ::-1]).mean() < 8))
