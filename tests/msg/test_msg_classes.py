"""genpy-compatible class behaviour: constructors, defaults, constants, headers, Time/Duration, AnyMsg."""

from __future__ import annotations

import copy
import io
import pickle

import pytest

import hrc_bridge.msg as m
from hrc_bridge.msg import Duration, Time

String = m.get_message_class("std_msgs/String")
Header = m.get_message_class("std_msgs/Header")
Image = m.get_message_class("sensor_msgs/Image")
JointState = m.get_message_class("sensor_msgs/JointState")
ArmState = m.get_message_class("human_robot_collaboration_msgs/ArmState")
Pose = m.get_message_class("geometry_msgs/PoseWithCovariance")


def test_msg_classes_constructors_positional_keyword_defaults():
    h = Header(3, Time(1, 2), "base")
    assert (h.seq, h.stamp, h.frame_id) == (3, Time(1, 2), "base")
    assert Header(frame_id="x").seq == 0 and Header(frame_id="x").stamp == Time(0, 0)
    assert Header(seq=None).seq == 0  # None means "default", as in genpy
    img = Image()
    assert img.data == b"" and img.encoding == "" and isinstance(img.header, Header)
    assert Image().header is not Image().header  # defaults are per instance
    assert Pose().covariance == [0.0] * 36
    with pytest.raises(TypeError, match="positional"):
        Header(1, 2)
    with pytest.raises(TypeError, match="positional OR keyword"):
        Header(1, Time(), "x", seq=2)
    with pytest.raises(AttributeError, match="nope is not an attribute of Header"):
        Header(nope=1)


def test_msg_classes_genpy_class_attributes():
    assert Image.__slots__ == ("header", "height", "width", "encoding", "is_bigendian", "step", "data")
    assert Image._slot_types[0] == "std_msgs/Header" and Image._slot_types[-1] == "uint8[]"
    assert Image._type == "sensor_msgs/Image" and Image._md5sum == "060021388200f6f0f447d0fcd9c64743"
    assert Image._has_header and not String._has_header
    assert Image._full_text == m.full_text("sensor_msgs/Image")
    with pytest.raises(AttributeError):
        Image().not_a_field = 1  # __slots__


def test_msg_classes_constants_are_class_attributes():
    from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoActionRequest, DoActionResponse

    text = (m.registry().srvs["human_robot_collaboration_msgs/DoAction"]).text
    for line in text.splitlines():
        if "=" in line and not line.startswith("#"):
            name, value = (part.strip() for part in line.split(None, 1)[1].split("=", 1))
            owner = DoActionRequest if text.index(line) < text.index("---") else DoActionResponse
            assert getattr(owner, name) == value
    assert DoActionRequest.LIST_OBJECTS == "list_objects"
    assert DoActionResponse.ACT_FAILED == "Action failed"
    eff = m.get_message_class("baxter_core_msgs/EndEffectorState")
    assert isinstance(eff.STATE_TRUE, int)
    status = m.get_message_class("actionlib_msgs/GoalStatus")
    assert (status.PENDING, status.SUCCEEDED, status.LOST) == (0, 3, 9)


def test_msg_classes_service_class():
    srv = m.get_service_class("human_robot_collaboration_msgs/srv/DoAction")
    assert srv._type == "human_robot_collaboration_msgs/DoAction"
    assert srv._md5sum == "471f026e42cf92381858b42e43351d2a"
    assert srv._request_class()._type == "human_robot_collaboration_msgs/DoActionRequest"
    assert srv._response_class(True, "ok").success is True
    assert m.is_service("human_robot_collaboration_msgs/DoAction")
    assert not m.is_service("human_robot_collaboration_msgs/DoActionRequest")
    with pytest.raises(m.UnknownTypeError, match="std_msgs/String"):
        m.get_service_class("std_msgs/String")


def test_msg_classes_type_name_forms():
    assert m.get_message_class("std_msgs/msg/String") is String
    assert m.get_message_class("Header") is Header
    assert m.md5sum("std_msgs/msg/Header") == "2176decaecbce78abc3b96ef049fabed"


def test_msg_classes_serialize_buff_and_deserialize_in_place():
    msg = ArmState("WORKING", "get_pass", "leg")
    buff = io.BytesIO()
    msg.serialize(buff)
    assert buff.getvalue() == m.serialize(msg)
    target = ArmState()
    assert target.deserialize(buff.getvalue()) is target
    assert target == msg and target != ArmState("ERROR", "get_pass", "leg")
    assert m.deserialize(ArmState, memoryview(buff.getvalue())) == msg


def test_msg_classes_uint8_arrays_are_bytes_other_arrays_lists():
    img = Image(data=bytearray(b"\x01\x02"))
    back = m.deserialize(Image, m.serialize(img))
    assert back.data == b"\x01\x02" and type(back.data) is bytes
    assert m.serialize(Image(data=[1, 2])) == m.serialize(img)  # lists of ints accepted, as genpy
    js = m.deserialize(JointState, m.serialize(JointState(name=["a"], position=(1.5,))))
    assert js.position == [1.5] and isinstance(js.position, list)
    np = pytest.importorskip("numpy")
    arr = JointState(position=np.array([1.0, 2.0]))
    assert m.deserialize(JointState, m.serialize(arr)).position == [1.0, 2.0]
    assert m.serialize(Image(data=np.frombuffer(b"\x01\x02", dtype=np.uint8))) == m.serialize(img)


def test_msg_classes_unicode_strings_round_trip():
    msg = String("h\u00e9llo \u2713")
    assert m.serialize(msg) == b"\x0a\x00\x00\x00" + "h\u00e9llo \u2713".encode()
    assert m.deserialize(String, m.serialize(msg)).data == msg.data
    raw = b"\x02\x00\x00\x00\xff\xfe"  # not UTF-8: kept losslessly
    assert m.serialize(m.deserialize(String, raw)) == raw


def test_msg_classes_time_duration_genpy_semantics():
    assert Time(1, -5) == Time(0, 999_999_995)  # negative nsecs canonicalised, as genpy
    assert Duration(-1, 2_500_000_000) == Duration(1, 500_000_000)
    assert Time(1.5) == Time(1, 500_000_000) and Time.from_sec(2.25).to_nsec() == 2_250_000_000
    assert Time(2, 5).to_sec() == pytest.approx(2.000000005)
    with pytest.raises(TypeError):
        Time(-1)
    with pytest.raises(ValueError):
        Time(1.5, 3)
    assert Time(10) - Time(4) == Duration(6)
    assert Time(10) + Duration(0.5) == Time(10, 500_000_000)
    assert Duration(3) * 2 == Duration(6) and Duration(3) / 2 == Duration(1.5)
    assert -Duration(1, 5) == Duration(-1, -5) and abs(Duration(-2)) == Duration(2)
    assert Time(1) < Time(2) and Duration(1) >= Duration(1)
    assert Time(1) != Duration(1)
    with pytest.raises(TypeError):
        _ = Time(1) < Duration(2)
    assert repr(Time(1, 2)) == "genpy.Time[1000000002]" and str(Duration(1)) == "1000000000"
    assert hash(Time(3, 4)) == hash(Time(3, 4))
    assert pickle.loads(pickle.dumps(Time(5, 6))) == Time(5, 6)
    # deserialised times are canonical (genpy calls canon()); nsecs >= 1e9 on the wire folds in
    raw = bytes(4) + (1).to_bytes(4, "little") + (2_000_000_001).to_bytes(4, "little") + bytes(4)
    assert m.deserialize(Header, raw).stamp == Time(3, 1)


def test_msg_classes_header_and_repr_like_genpy():
    h = Header(1, Time(2, 3), "base")
    assert str(h) == 'seq: 1\nstamp: \n  secs: 2\n  nsecs:         3\nframe_id: "base"'
    assert str(String("")) == "data: ''"
    assert "data: [1, 2]" in str(Image(data=b"\x01\x02"))


def test_msg_classes_copy_pickle_eq():
    msg = JointState(Header(1, Time(2), "b"), ["j"], [1.0], [2.0], [3.0])
    assert copy.deepcopy(msg) == msg
    assert pickle.loads(pickle.dumps(msg)) == msg
    assert msg != String("x")


def test_msg_classes_any_msg():
    raw = m.serialize(String("hi"))
    any_msg = m.AnyMsg().deserialize(raw)
    assert m.serialize(any_msg) == raw and any_msg._type == "*"
    typed = m.AnyMsg(raw, "std_msgs/String", String._md5sum, String._full_text)
    assert (typed._type, typed._md5sum) == ("std_msgs/String", String._md5sum)
    assert m.AnyMsg._type == "*"  # per instance, the class is untouched
    cls = m.any_msg_class("foo_msgs/Bar", "0123", "int32 x\n")
    assert (cls._type, cls._md5sum, cls._full_text) == ("foo_msgs/Bar", "0123", "int32 x\n")
    assert m.any_msg_class("foo_msgs/Bar", "0123", "int32 x\n") is cls
    assert m.serialize(m.deserialize(cls, raw)) == raw
    with pytest.raises(m.SerializationError):
        m.serialize(m.AnyMsg())


def test_msg_classes_field_names_that_shadow_constructor_locals():
    cls = m.register_definition("odd_msgs/Odd", "int32 args\nint32 kwds\nstring self\nint32 pos\n")
    msg = cls(kwds=2, self="x")
    assert (msg.args, msg.kwds, msg.self) == (0, 2, "x")
    assert m.deserialize(cls, m.serialize(cls(1, 2, "y", 3))) == cls(1, 2, "y", 3)
