"""Bad input: unknown types, truncated/garbage bytes, wrong field values, bad definitions."""

from __future__ import annotations

import random

import pytest

import hrc_bridge.msg as m
from hrc_bridge.msg import Time

Image = m.get_message_class("sensor_msgs/Image")
JointState = m.get_message_class("sensor_msgs/JointState")
Header = m.get_message_class("std_msgs/Header")
String = m.get_message_class("std_msgs/String")
MarkerArray = m.get_message_class("aruco_msgs/MarkerArray")


def test_msg_errors_unknown_type_names_it():
    for call in (m.get_message_class, m.get_service_class, m.md5sum, m.full_text):
        with pytest.raises(m.UnknownTypeError, match="foo_msgs/Nope"):
            call("foo_msgs/Nope")
    assert issubclass(m.UnknownTypeError, ValueError)


def _samples() -> list[m.Message]:
    Marker = m.get_message_class("aruco_msgs/Marker")
    return [
        Image(Header(1, Time(2, 3), "cam"), 2, 3, "rgb8", 0, 9, bytes(range(18))),
        JointState(Header(), ["a", "b"], [1.0, 2.0], [3.0], []),
        MarkerArray(Header(frame_id="base"), [Marker(id=150), Marker(id=151)]),
        m.get_message_class("human_robot_collaboration_msgs/DoActionRequest")("get", [1, 2]),
    ]


def test_msg_errors_every_truncation_raises_deserialization_error_naming_type():
    for msg in _samples():
        data = m.serialize(msg)
        for n in range(len(data)):
            with pytest.raises(m.DeserializationError, match=msg._type):
                m.deserialize(type(msg), data[:n])
        with pytest.raises(m.DeserializationError, match="trailing"):
            m.deserialize(type(msg), data + b"\x00")


def test_msg_errors_garbage_never_crashes_or_hangs():
    rng = random.Random(7)
    for msg in _samples():
        data = bytearray(m.serialize(msg))
        for _ in range(300):
            mutated = bytearray(data)
            for _ in range(rng.randint(1, 4)):
                mutated[rng.randrange(len(mutated))] = rng.randrange(256)
            try:
                m.deserialize(type(msg), bytes(mutated))
            except m.DeserializationError:
                pass
    with pytest.raises(m.DeserializationError, match="expected bytes"):
        m.deserialize(String, "not bytes")


def test_msg_errors_huge_lengths_fail_fast():
    # a length prefix of 2**32-1 elements must not allocate or loop
    with pytest.raises(m.DeserializationError, match="aruco_msgs/MarkerArray"):
        m.deserialize(MarkerArray, m.serialize(Header()) + b"\xff\xff\xff\xff")
    empty_array = m.register_definition("test_msgs/Empties", "std_msgs/Empty[] items\n")
    with pytest.raises(m.DeserializationError, match="implausible"):
        m.deserialize(empty_array, b"\xff\xff\xff\xff")


@pytest.mark.parametrize(
    ("msg", "needle"),
    [
        (String(5), "field 'data' (string)"),
        (Image(height="x"), "field 'height' (uint32)"),
        (Image(height=-1), "out of range"),
        (Image(header=5), "field 'header' (std_msgs/Header)"),
        (JointState(position=["a"]), "field 'position[0]' (float64)"),
        (JointState(name=[1]), "field 'name[0]' (string)"),
        (m.get_message_class("geometry_msgs/PoseWithCovariance")(covariance=[1.0] * 3), "needs 36"),
        (Header(stamp=1.5), "field 'stamp' (time)"),
        (m.get_message_class("std_msgs/UInt8MultiArray")(data="abc"), "field 'data' (uint8[])"),
        (m.get_message_class("std_msgs/Int8")(200), "field 'data' (int8)"),
    ],
)
def test_msg_errors_wrong_field_value_names_field_and_type(msg, needle):
    with pytest.raises(m.SerializationError) as info:
        m.serialize(msg)
    assert needle in str(info.value) and msg._type in str(info.value)
    assert isinstance(info.value, TypeError)
    assert "\n" not in str(info.value)


def test_msg_errors_attribute_set_to_none_after_construction():
    msg = String("x")
    msg.data = None
    with pytest.raises(m.SerializationError, match="field 'data'"):
        m.serialize(msg)


def test_msg_errors_bad_definitions():
    with pytest.raises(m.InvalidDefinitionError, match="bad_msgs/Bad"):
        m.register_definition("bad_msgs/Bad", "int32 a b c\n")
    with pytest.raises(m.InvalidDefinitionError, match="nope_msgs/Missing"):
        m.register_definition("bad_msgs/Bad2", "nope_msgs/Missing m\n")
    with pytest.raises(m.InvalidDefinitionError, match="out of bounds"):
        m.register_definition("bad_msgs/Bad3", "uint8 X=300\n")


@pytest.mark.parametrize("name", ["", "foo", "/", "a/b/c/d", "pkg/"])
def test_msg_errors_register_definition_rejects_bad_type_names(name: str) -> None:
    """A damaged bag's connection type gets InvalidDefinitionError naming it, never an IndexError."""
    with pytest.raises(m.InvalidDefinitionError, match="definition of"):
        m.register_definition(name, "int32 x\n")
