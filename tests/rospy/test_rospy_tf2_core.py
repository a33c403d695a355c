"""tf2's buffer against Debian's (``tf2_ros.BufferCore``, tf2's C++ core): the same transforms in,
the same lookups out, for interpolation, chains, latest-common time, cache length and errors."""

from __future__ import annotations

import subprocess
import sys

import oracle
import pytest

SCRIPT = r"""
import math
import rospy, tf2_ros
from geometry_msgs.msg import TransformStamped

def tf(parent, child, secs, x, yaw):
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = parent, child
    t.header.stamp = rospy.Time.from_sec(secs)
    t.transform.translation.x, t.transform.translation.y = x, 0.5 * x
    t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return t

def show(label, call):
    try:
        t = call()
    except tf2_ros.TransformException as e:
        for cls in (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException,
                    tf2_ros.InvalidArgumentException):
            if isinstance(e, cls):
                print(label, cls.__name__)
                return
        print(label, "TransformException")
        return
    p, q = t.transform.translation, t.transform.rotation
    s = 1 if q.w >= 0 else -1
    print(label, t.header.frame_id, t.child_frame_id, "%.6f" % t.header.stamp.to_sec(),
          " ".join("%.4f" % v for v in (p.x, p.y, p.z, s * q.x, s * q.y, s * q.z, s * q.w)))

b = tf2_ros.BufferCore(rospy.Duration(2.0))
for i in range(31):
    b.set_transform(tf('map', 'odom', 10 + 0.1 * i, 0.2 * i, 0.05 * i), 'test')
for i in range(0, 31, 3):
    b.set_transform(tf('odom', 'base', 10 + 0.1 * i, 1.0, -0.1 * i), 'test')
b.set_transform_static(tf('base', 'laser', 0, 0.3, 1.0), 'test')
b.set_transform_static(tf('other', 'thing', 0, 1.0, 0.0), 'test')
for label, secs in (("t12.05", 12.05), ("t13.0", 13.0), ("t11.0", 11.0), ("t10.5", 10.5), ("t13.5", 13.5),
                    ("t0", 0)):
    show("map-base " + label, lambda: b.lookup_transform_core('map', 'base', rospy.Time.from_sec(secs)))
    show("laser-map " + label, lambda: b.lookup_transform_core('laser', 'map', rospy.Time.from_sec(secs)))
show("static", lambda: b.lookup_transform_core('base', 'laser', rospy.Time.from_sec(500)))
show("unknown", lambda: b.lookup_transform_core('map', 'nowhere', rospy.Time(0)))
show("island", lambda: b.lookup_transform_core('map', 'thing', rospy.Time(0)))
show("slash", lambda: b.lookup_transform_core('/map', 'base', rospy.Time(0)))
show("full", lambda: b.lookup_transform_full_core('base', rospy.Time.from_sec(12.0), 'base',
                                                  rospy.Time.from_sec(12.6), 'map'))
print("can", bool(b.can_transform_core("map", "laser", rospy.Time.from_sec(12.5))[0]),
      bool(b.can_transform_core("map", "laser", rospy.Time.from_sec(9.0))[0]))
"""


@oracle.requires_ros1
def test_tf2_buffer_core_as_debians(tmp_path):
    ours = subprocess.run([sys.executable, "-m", "hrc_bridge", "exec", "--", "python", "-c", SCRIPT],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert ours.returncode == 0, ours.stderr
    real = oracle.run_py(SCRIPT)
    if real.returncode != 0 and b"No module named 'tf2_ros'" in real.stderr:
        pytest.skip("Debian's python3-tf2-ros is not installed")
    assert real.returncode == 0, real.stderr.decode()
    assert ours.stdout.splitlines() == real.stdout.decode().splitlines()
