"""Helpers of the bag room's tests (importable as ``bag_helpers``; tests/bag is put on sys.path)."""

from __future__ import annotations

from pathlib import Path


def string_bytes(text: str) -> bytes:
    data = text.encode()
    return len(data).to_bytes(4, "little") + data


def write_small_bag(path: Path, compression: str = "none", n: int = 60, chunk_threshold: int = 1500) -> Path:
    """A small bag of ours (String, Int32, a latched ArmState) for robustness tests."""
    from hrc_bridge.bag import Writer
    from hrc_bridge.msg import get_message_class, serialize

    arm = get_message_class("human_robot_collaboration_msgs/ArmState")
    with Writer(path, compression=compression, chunk_threshold=chunk_threshold) as w:
        chat = w.add_connection("/chatter", "std_msgs/String", callerid="/talker")
        num = w.add_connection("/num", "std_msgs/Int32")
        state = w.add_connection(
            "/state", "human_robot_collaboration_msgs/ArmState", callerid="/action_provider", latching=True
        )
        for i in range(n):
            t = 1_000_000_000 * 50 + i * 10_000_000
            w.write(chat, t, string_bytes(f"message {i}"))
            w.write(num, t + 1, i.to_bytes(4, "little", signed=True))
            if i % 20 == 0:
                w.write(state, t + 2, serialize(arm(state="START", action="home", object="")))
    return path


def overloaded() -> str | None:
    """Why millisecond timing cannot be judged right now (load above the core count), or None."""
    import os

    load = os.getloadavg()[0]
    if load > (os.cpu_count() or 1):
        return f"machine overloaded (load {load:.1f}): millisecond timing is not measurable now"
    return None
