"""fill_message_args (rostopic pub YAML arguments, genpy semantics), to_dict, numpy variants."""

from __future__ import annotations

import random

import pytest

import hrc_bridge.msg as m
from hrc_bridge.msg.spec import split_type

Header = m.get_message_class("std_msgs/Header")


def _value(type_: str, rng: random.Random) -> object:
    base, array, length = split_type(type_)
    if array:
        count = length if length is not None else rng.randint(0, 2)
        if base in ("uint8", "char"):
            return bytes(rng.randrange(256) for _ in range(count))
        return [_value(base, rng) for _ in range(count)]
    if base == "string":
        return rng.choice(["", "abc", "\u00e9"])
    if base == "bool":
        return True
    if base.startswith("float"):
        return rng.randint(0, 99) / 4
    if base == "time":
        return m.Time(rng.randrange(10**6), rng.randrange(10**9))
    if base == "duration":
        return m.Duration(rng.randrange(-(10**6), 10**6), rng.randrange(10**9))
    if base in m.message_types() or "/" in base:
        cls = m.get_message_class(base)
        return cls(*[_value(t, rng) for t in cls._slot_types])
    return rng.randint(0, 100)


def test_msg_convert_to_dict_and_fill_round_trip_every_type():
    rng = random.Random(11)
    for name in m.message_types():
        cls = m.get_message_class(name)
        msg = cls(*[_value(t, rng) for t in cls._slot_types])
        filled = cls()
        m.fill_message_args(filled, [m.to_dict(msg)])
        assert m.serialize(filled) == m.serialize(msg), name


def test_msg_convert_fill_like_genpy():
    String = m.get_message_class("std_msgs/String")
    s = String()
    m.fill_message_args(s, ["hello"])  # positional, as `rostopic pub /t std_msgs/String hello`
    assert s.data == "hello"
    h = Header()
    m.fill_message_args(h, [{"stamp": "now", "frame_id": "base"}], {"now": m.Time(5, 6)})
    assert h.stamp == m.Time(5, 6) and h.frame_id == "base"
    m.fill_message_args(h, [{"stamp": 1_500_000_000}])  # an integer time is nanoseconds
    assert h.stamp == m.Time(1, 500_000_000)
    pose = m.get_message_class("geometry_msgs/PoseArray")()
    m.fill_message_args(pose, [{"poses": [{"position": {"x": 1.0}}, {}]}])
    assert len(pose.poses) == 2 and pose.poses[0].position.x == 1.0
    with pytest.raises(m.MessageError, match=r"No field name \[header.nope\]"):
        m.fill_message_args(m.get_message_class("sensor_msgs/Image")(), [{"header": {"nope": 1}}])
    with pytest.raises(m.MessageError, match="Not enough arguments"):
        m.fill_message_args(Header(), [1])
    with pytest.raises(m.MessageError, match=r"No key named \[later\]"):
        m.fill_message_args(Header(), [{"stamp": "later"}])
    with pytest.raises(m.MessageError, match="incorrect number of elements"):
        m.fill_message_args(m.get_message_class("geometry_msgs/PoseWithCovariance")(),
                            [{"covariance": [1.0]}])


def test_msg_convert_numpy_variants():
    np = pytest.importorskip("numpy")
    JointState = m.get_message_class("sensor_msgs/JointState")
    msg = JointState(Header(), ["a", "b"], [1.0, 2.0], [], [0.5, 0.25])
    back = JointState().deserialize_numpy(m.serialize(msg), np)
    assert isinstance(back.position, np.ndarray) and back.position.tolist() == [1.0, 2.0]
    assert m.serialize(back) == m.serialize(msg)
