"""The type store and registry: rosbags agreement, services, register_definition, virtual modules."""

from __future__ import annotations

import importlib
import json
import random
import subprocess
import sys
from pathlib import Path

import pytest

import hrc_bridge.msg as m
from hrc_bridge.msg.spec import SEPARATOR, split_type

DATA = Path(__file__).resolve().parents[1] / "data"


def _random_value(type_: str, rng: random.Random) -> object:
    base, array, length = split_type(type_)
    if array:
        count = length if length is not None else rng.randint(0, 3)
        if base in ("uint8", "char"):
            return bytes(rng.randrange(256) for _ in range(count))
        return [_random_value(base, rng) for _ in range(count)]
    if base == "bool":
        return rng.random() < 0.5
    if base in ("float32", "float64"):
        return rng.randint(-1000, 1000) / 8
    if base == "string":
        return rng.choice(["", "a", "h\u00e9llo", "x" * 40])
    if base == "time":
        return m.Time(rng.randrange(2**31), rng.randrange(10**9))
    if base == "duration":
        return m.Duration(rng.randrange(-(2**30), 2**30), rng.randrange(10**9))
    if base in ("int8", "byte"):
        return rng.randint(-128, 127)
    if base in ("uint8", "char"):
        return rng.randint(0, 255)
    if base.startswith("int"):
        bits = int(base[3:])
        return rng.randint(-(2 ** (bits - 1)), 2 ** (bits - 1) - 1)
    if base.startswith("uint"):
        return rng.randint(0, 2 ** int(base[4:]) - 1)
    cls = m.get_message_class(base)
    return cls(*[_random_value(t, rng) for t in cls._slot_types])


def test_msg_registry_typestore_has_noetic_and_bundled():
    store = m.typestore()
    assert store is m.typestore()
    for name in ("std_msgs/msg/String", "nav_msgs/msg/Odometry", "tf2_msgs/msg/TFMessage",
                 "baxter_core_msgs/msg/EndpointState", "human_robot_collaboration_msgs/msg/DoActionRequest",
                 "aruco_msgs/msg/MarkerArray"):
        assert name in store.types, name
    for name, kind, md5 in (line.split() for line in (DATA / "MD5SUMS").read_text().splitlines()
                            if line.strip() and not line.startswith("#")):
        if kind == "msg":
            pkg, short = name.split("/")
            assert store.generate_msgdef(f"{pkg}/msg/{short}")[1] == md5, name


def test_msg_registry_bytes_agree_with_rosbags_for_every_type():
    store = m.typestore()
    rng = random.Random(3)
    names = sorted(set(m.message_types()) | set(m.registry().service_halves))
    assert len(names) > 200
    for name in names:
        cls = m.get_message_class(name)
        pkg, short = name.split("/")
        if f"{pkg}/msg/{short}" not in store.types and name not in m.registry().bundled:
            continue  # registered by another test with a definition rosbags cannot take
        for _ in range(3):
            msg = cls(*[_random_value(t, rng) for t in cls._slot_types])
            data = m.serialize(msg)
            theirs = store.deserialize_ros1(data, f"{pkg}/msg/{short}")
            assert bytes(store.serialize_ros1(theirs, f"{pkg}/msg/{short}")) == data, name
            assert m.deserialize(cls, data) == msg, name
        assert cls._md5sum == store.generate_msgdef(f"{pkg}/msg/{short}")[1], name


def test_msg_registry_service_full_text_and_md5():
    full = m.full_text("human_robot_collaboration_msgs/DoAction")
    assert "---" in full and "ACTION_HOME" in full
    req = m.get_message_class("human_robot_collaboration_msgs/DoActionRequest")
    assert m.md5sum("human_robot_collaboration_msgs/DoActionRequest") == req._md5sum
    assert "human_robot_collaboration_msgs/DoAction" in m.service_types()
    assert "human_robot_collaboration_msgs/ArmState" in m.message_types("human_robot_collaboration_msgs")


def test_msg_registry_register_definition_known_type_returns_known_class():
    image = m.get_message_class("sensor_msgs/Image")
    assert m.register_definition("sensor_msgs/Image", image._full_text) is image
    # rosbags' comment-free text has the same md5: still the known class
    text, _ = m.typestore().generate_msgdef("sensor_msgs/msg/Image")
    assert m.register_definition("sensor_msgs/Image", text) is image


def test_msg_registry_register_definition_new_type(tmp_path):
    text = ("# a type nobody bundles\nHeader header\nstring CMD=go home  # not a comment\n"
            "extra_msgs/Inner[2] inner\n" + SEPARATOR + "MSG: extra_msgs/Inner\nint32 a\ntime t\n"
            + SEPARATOR + "MSG: std_msgs/Header\n" + m.registry().msgs["std_msgs/Header"].text)
    cls = m.register_definition("extra_msgs/Outer", text)
    assert cls._full_text == text and cls._has_header and cls.CMD == "go home  # not a comment"
    assert m.get_message_class("extra_msgs/Outer") is cls
    assert m.get_message_class("extra_msgs/Inner")().t == m.Time()
    msg = cls(inner=[cls._field_classes["inner"](5, m.Time(1, 2))] * 2)
    assert m.deserialize(cls, m.serialize(msg)) == msg
    module = importlib.import_module("hrc_bridge.msgs.extra_msgs.msg")
    assert module.Outer is cls
    assert "extra_msgs/msg/Outer" in m.typestore().types


def test_msg_registry_register_definition_conflict_builds_separate_class():
    # the pal-robotics aruco_msgs (no corners/center), as in bags from other setups
    header = m.registry().msgs["std_msgs/Header"].text
    pose = m.registry().msgs["geometry_msgs/PoseWithCovariance"].text
    text = ("Header header\naruco_msgs/Marker[] markers\n" + SEPARATOR + "MSG: aruco_msgs/Marker\n"
            "Header header\nuint32 id\ngeometry_msgs/PoseWithCovariance pose\nfloat64 confidence\n"
            + SEPARATOR + "MSG: std_msgs/Header\n" + header + SEPARATOR
            + "MSG: geometry_msgs/PoseWithCovariance\n" + pose)
    cls = m.register_definition("aruco_msgs/MarkerArray", text)
    assert cls._md5sum == "9d486b76ee1f72a8b0d33e8c66a97306"
    assert cls._field_classes["markers"]._md5sum == "3f1f32688aa7271ee1d9fa3bf0c33422"
    assert cls._full_text == text
    assert m.get_message_class("aruco_msgs/MarkerArray")._md5sum == "2ba636a64032bde66081032833e88eeb"
    msg = cls(markers=[cls._field_classes["markers"](id=7, confidence=0.5)])
    assert m.deserialize(cls, m.serialize(msg)) == msg


def test_msg_registry_full_texts_file_round_trips_through_register_definition():
    full = json.loads((DATA / "FULLTEXT.json").read_text())
    for name, text in full.items():
        assert m.register_definition(name, text) is m.get_message_class(name), name


_COMPAT_SCRIPT = r"""
from hrc_bridge.msg import compat
compat.install()
import std_msgs.msg
from std_msgs.msg import String
from human_robot_collaboration_msgs.srv import DoAction, DoActionRequest, DoActionResponse
from actionlib_msgs.msg import GoalStatus
import roslib
roslib.load_manifest("anything")
import roslib.message
import genpy
import hrc_bridge.msgs.std_msgs.msg as virtual
assert String is virtual.String is roslib.message.get_message_class("std_msgs/String")
assert DoAction._request_class is DoActionRequest and DoActionRequest.ACTION_HOME == "home"
assert GoalStatus.SUCCEEDED == 3 and genpy.Time(1) == virtual.Header().stamp.__class__(1)
try:
    from std_msgs.msg import NoSuchType
except ImportError as exc:
    assert "NoSuchType" in str(exc)
else:
    raise AssertionError("NoSuchType imported")
try:
    import rosbag  # never hijacked
except ImportError:
    pass
else:
    assert not rosbag.__name__.startswith("hrc_bridge")
print("OK")
"""

_COMPAT_CLIENT_LIBS = r"""
from hrc_bridge.msg import compat
compat.install()
import rospy
import hrc_bridge.rospy
assert rospy is hrc_bridge.rospy
import actionlib
import actionlib.msg
import hrc_bridge.actionlib as real
assert actionlib.SimpleActionClient is real.SimpleActionClient
assert actionlib.msg.TestAction._type == "actionlib/TestAction"
print("OK")
"""


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)


def test_msg_registry_compat_import_hook():
    result = _run(_COMPAT_SCRIPT)
    assert result.returncode == 0 and "OK" in result.stdout, result.stderr


def test_msg_registry_compat_rospy_and_actionlib():
    for module in ("hrc_bridge.rospy", "hrc_bridge.actionlib"):
        try:
            importlib.import_module(module)
        except ImportError as exc:
            pytest.skip(f"{module} not available yet: {exc}")
    result = _run(_COMPAT_CLIENT_LIBS)
    assert result.returncode == 0 and "OK" in result.stdout, result.stderr
