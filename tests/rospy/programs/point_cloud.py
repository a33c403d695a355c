#!/usr/bin/env python
# Point clouds: create_cloud/create_cloud_xyz32, published and read back with read_points.
import threading

import rospy
from sensor_msgs import point_cloud2
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

got = []
arrived = threading.Event()


def on_cloud(msg):
    got.append(msg)
    arrived.set()


rospy.init_node('cloud_user')
sub = rospy.Subscriber('cloud', PointCloud2, on_cloud)
pub = rospy.Publisher('cloud', PointCloud2, queue_size=1, latch=True)
header = Header(frame_id='camera')
fields = [PointField('x', 0, PointField.FLOAT32, 1), PointField('y', 4, PointField.FLOAT32, 1),
          PointField('z', 8, PointField.FLOAT32, 1), PointField('rgb', 16, PointField.UINT32, 1)]
points = [(0.5 * i, -0.25 * i, 1.0 + i, 0x00ff0000 + i) for i in range(5)]
points.append((float('nan'), 0.0, 0.0, 7))
cloud = point_cloud2.create_cloud(header, fields, points)
print("layout", cloud.height, cloud.width, cloud.point_step, cloud.row_step, len(cloud.data), cloud.is_dense)
pub.publish(cloud)
print("arrived", arrived.wait(10))
msg = got[0]
print("all", len(list(point_cloud2.read_points(msg))))
print("xyz", [tuple(round(v, 3) for v in p) for p in point_cloud2.read_points(msg, ('x', 'y', 'z'), skip_nans=True)])
print("rgb", [p[0] for p in point_cloud2.read_points(msg, ['rgb'])])
print("uvs", list(point_cloud2.read_points(msg, ('z',), uvs=[(1, 0), (3, 0)])))
lst = point_cloud2.read_points_list(msg, ['x', 'z'], skip_nans=True)
print("list", type(lst[0]).__name__, lst[1].x, lst[1].z)
xyz = point_cloud2.create_cloud_xyz32(header, [(1, 2, 3), (4, 5, 6)])
print("xyz32", xyz.point_step, [f.name for f in xyz.fields], list(point_cloud2.read_points(xyz)))
