"""Serialization speed of hrc_bridge.msg vs rosbags' serialize_ros1/deserialize_ros1 (same messages).

Run: ``python bench/msg.py [--seconds S]``. Prints messages/s and MB/s per type for both, and the ratio.
Both sides are checked to produce the same bytes first. rosbags deserializes ``uint8[]`` as a zero-copy
numpy view; hrc_bridge returns ``bytes`` (one copy, genpy semantics), which is why Image reads are
slower than rosbags' while still far above the transport's 300 MB/s goal.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import hrc_bridge.msg as m


def _rate(fn: Callable[[], object], seconds: float) -> float:
    """Calls per second of ``fn`` over about ``seconds`` (best of three rounds)."""
    best = 0.0
    for _ in range(3):
        n, start = 0, time.perf_counter()
        deadline = start + seconds / 3
        while True:
            for _ in range(50):
                fn()
            n += 50
            now = time.perf_counter()
            if now >= deadline:
                break
        best = max(best, n / (now - start))
    return best


def _samples() -> dict[str, m.Message]:
    String = m.get_message_class("std_msgs/String")
    Image = m.get_message_class("sensor_msgs/Image")
    JointState = m.get_message_class("sensor_msgs/JointState")
    ArmState = m.get_message_class("human_robot_collaboration_msgs/ArmState")
    Header = m.get_message_class("std_msgs/Header")
    joints = [f"{side}_{j}" for side in ("left", "right") for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]
    return {
        "std_msgs/String": String("x" * 100),
        "sensor_msgs/Image": Image(
            Header(7, m.Time(1, 2), "left_hand_camera"), 400, 640, "rgb8", 0, 1920, bytes(640 * 400 * 3)
        ),
        "human_robot_collaboration_msgs/ArmState": ArmState("WORKING", "get_pass", "leg"),
        "sensor_msgs/JointState": JointState(
            Header(1, m.Time(5, 6), "base"), joints, [0.1 * i for i in range(14)], [0.0] * 14, [1.5] * 14
        ),
    }


def _rosbags_msg(store, name: str, msg: m.Message):
    """The rosbags dataclass with the same values (built once, outside the timing)."""
    data = m.serialize(msg)
    return store.deserialize_ros1(data, name.replace("/", "/msg/", 1))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.5, help="time per measurement (default 1.5)")
    args = parser.parse_args(argv)
    store = m.typestore()
    print(f"{'type':42} {'op':5} {'hrc_bridge':>14} {'rosbags':>14} {'ratio':>7}  {'MB/s (ours)':>11}")
    for name, msg in _samples().items():
        cls = type(msg)
        data = m.serialize(msg)
        rb_name = name.replace("/", "/msg/", 1)
        rb_msg = _rosbags_msg(store, name, msg)
        assert bytes(store.serialize_ros1(rb_msg, rb_name)) == data, name
        for op, ours, theirs in (
            (
                "ser",
                lambda msg=msg: m.serialize(msg),
                lambda rb=rb_msg, n=rb_name: store.serialize_ros1(rb, n),
            ),
            (
                "deser",
                lambda cls=cls, d=data: m.deserialize(cls, d),
                lambda d=data, n=rb_name: store.deserialize_ros1(d, n),
            ),
        ):
            a = _rate(ours, args.seconds)
            b = _rate(theirs, args.seconds)
            print(f"{name:42} {op:5} {a:12,.0f}/s {b:12,.0f}/s {a / b:6.2f}x  {a * len(data) / 1e6:11,.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
