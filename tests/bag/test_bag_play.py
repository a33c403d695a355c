"""``bag play``'s engine (schedule, windows, rate, loop, clock, pause/step, merge) on an in-process sink."""

from __future__ import annotations

import os
import threading
import time

import pytest
from bag_helpers import overloaded, string_bytes, write_small_bag

from hrc_bridge.bag import Writer
from hrc_bridge.bag.play import Keyboard, Player, PlayOptions


class Enough(Exception):
    pass


class CollectingSink:
    """Collects (topic, wall time, bytes) of every publication; optionally stops after ``limit``."""

    def __init__(self, limit: int | None = None) -> None:
        self.got: list[tuple[str, float, bytes]] = []
        self.clocks: list[tuple[float, int]] = []
        self.advertised: dict[str, tuple[str, str, bool]] = {}
        self.limit = limit

    def advertise(self, topic, conn, latch):
        self.advertised[topic] = (conn.type, conn.md5sum, latch)

        def publish(data: bytes) -> None:
            if self.limit is not None and len(self.got) >= self.limit:
                raise Enough
            self.got.append((topic, time.perf_counter(), data))

        return publish

    def clock(self, stamp_ns):
        self.clocks.append((time.perf_counter(), stamp_ns))

    def close(self):
        pass


def spaced_bag(path, n=20, step_ms=20, topic="/x", start_s=100):
    with Writer(path) as w:
        c = w.add_connection(topic, "std_msgs/String", callerid="/p", latching=topic == "/latched")
        for i in range(n):
            w.write(c, start_s * 10**9 + i * step_ms * 10**6, string_bytes(f"{topic}{i}"))
    return path


def test_bag_play_follows_the_schedule(tmp_path):
    bag = spaced_bag(tmp_path / "a.bag", n=25, step_ms=20)
    sink = CollectingSink()
    assert Player([bag], PlayOptions(delay=0), sink).run() == 25
    assert [d for _, _, d in sink.got] == [string_bytes(f"/x{i}") for i in range(25)]
    sink2 = CollectingSink()
    Player([bag], PlayOptions(delay=0, rate=4.0), sink2).run()
    span = sink2.got[-1][1] - sink2.got[0][1]
    assert span >= 0.11  # 0.48 s of bag at rate 4: never early
    if reason := overloaded():
        pytest.skip(reason)
    t0 = sink.got[0][1]
    offsets = [t - t0 for _, t, _ in sink.got]
    assert all(abs(off - i * 0.020) < 0.015 for i, off in enumerate(offsets)), offsets
    assert span < 0.2


def test_bag_play_windows_topics_remap_latch(tmp_path):
    bag = write_small_bag(tmp_path / "s.bag", "lz4", n=100)  # 10 ms apart, from t=50 s
    sink = CollectingSink()
    Player(
        [bag],
        PlayOptions(
            immediate=True,
            delay=0,
            start=0.2,
            duration=0.3,
            topics=["/chatter", "/state"],
            remap={"/chatter": "/talk"},
        ),
        sink,
    ).run()
    talk = [d for topic, _, d in sink.got if topic == "/talk"]
    assert talk == [string_bytes(f"message {i}") for i in range(20, 50)]
    assert {t for t, _, _ in sink.got} == {"/talk", "/state"}
    assert sink.advertised["/state"] == (
        "human_robot_collaboration_msgs/ArmState",
        "970438bec580bc76d6e5b3ec112e3e7b",
        True,
    )
    assert sink.advertised["/talk"][2] is False


def test_bag_play_merges_bags_in_time_order_and_loops(tmp_path):
    a = spaced_bag(tmp_path / "a.bag", n=5, step_ms=10, topic="/a", start_s=10)
    b = spaced_bag(tmp_path / "b.bag", n=5, step_ms=10, topic="/b", start_s=10)
    sink = CollectingSink()
    Player([a, b], PlayOptions(immediate=True, delay=0), sink).run()
    assert [d for _, _, d in sink.got] == [string_bytes(f"/{k}{i}") for i in range(5) for k in "ab"]
    looped = CollectingSink(limit=25)
    with pytest.raises(Enough):
        Player([a], PlayOptions(immediate=True, delay=0, loop=True), looped).run()
    assert [d for _, _, d in looped.got] == [string_bytes(f"/a{i}") for i in range(5)] * 5


def test_bag_play_clock(tmp_path):
    bag = spaced_bag(tmp_path / "c.bag", n=16, step_ms=20)
    sink = CollectingSink()
    Player([bag], PlayOptions(delay=0, clock=True, hz=100), sink).run()
    stamps = [s for _, s in sink.clocks]
    assert len(stamps) >= 15 and stamps == sorted(stamps)
    assert 100 * 10**9 <= stamps[0] and stamps[-1] <= 100 * 10**9 + 300 * 10**6
    # the clock tracks the bag's time: wall offset * rate ~ bag offset
    (w0, s0), (w1, s1) = sink.clocks[0], sink.clocks[-1]
    assert abs((w1 - w0) - (s1 - s0) / 1e9) < 0.03


def test_bag_play_pause_and_step_keys(tmp_path):
    bag = spaced_bag(tmp_path / "k.bag", n=6, step_ms=10)
    r, w = os.pipe()
    sink = CollectingSink()
    player = Player([bag], PlayOptions(delay=0, pause=True), sink, keyboard=Keyboard(r))
    thread = threading.Thread(target=player.run, daemon=True)
    thread.start()

    def settle(count: int) -> None:
        deadline = time.monotonic() + 10
        while len(sink.got) < count and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.2)  # and nothing more comes while paused
        assert len(sink.got) == count

    try:
        time.sleep(0.3)
        assert sink.got == []  # paused from the start
        os.write(w, b"s")
        settle(1)  # one step, still paused
        os.write(w, b"s")
        settle(2)
        os.write(w, b" ")  # resume
        thread.join(10)
        assert not thread.is_alive() and len(sink.got) == 6
        resumed = [t for _, t, _ in sink.got[2:]]
        assert 0.02 <= resumed[-1] - resumed[0] < 1.0  # the schedule (30 ms) continues after the steps
    finally:
        os.close(r)
        os.close(w)


def test_bag_play_empty_bag_and_bad_rate(tmp_path):
    empty = tmp_path / "e.bag"
    with Writer(empty):
        pass
    assert Player([empty], PlayOptions(delay=0), CollectingSink()).run() == 0
    from hrc_bridge.bag import BagError

    with pytest.raises(BagError, match="rate"):
        Player([empty], PlayOptions(rate=0), CollectingSink())


def _read_ahead_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "bag-play-read-ahead" and t.is_alive()]


def test_bag_play_reads_ahead_and_restores_the_interpreter(tmp_path):
    import gc
    import sys

    from hrc_bridge.bag.reader import VIEW_BYTES
    from hrc_bridge.msg import get_message_class, serialize

    image = get_message_class("sensor_msgs/Image")
    path = tmp_path / "img.bag"
    frames = [bytes([i]) * (2 * VIEW_BYTES) for i in range(4)]
    with Writer(path, compression="lz4") as w:
        cam = w.add_connection("/cam", "sensor_msgs/Image")
        for i, pixels in enumerate(frames):
            img = image(height=2, width=VIEW_BYTES, encoding="mono8", step=VIEW_BYTES, data=pixels)
            w.write(cam, 10**9 + i * 5_000_000, serialize(img))
    interval = sys.getswitchinterval()
    sink = CollectingSink()
    player = Player([path], PlayOptions(delay=0), sink)
    assert player.run() == 4
    # big messages arrive as the reader's views copied to bytes, in order, and nothing is left over
    assert all(type(d) is bytes for _, _, d in sink.got)
    assert [image().deserialize(d).data for _, _, d in sink.got] == frames
    assert len(player.lateness) == 4 and player.started > 0
    assert sys.getswitchinterval() == interval and gc.get_freeze_count() == 0
    assert _read_ahead_threads() == []
    # a sink that fails mid-play stops the read-ahead thread too
    long_bag = spaced_bag(tmp_path / "s.bag", n=3000, step_ms=1)
    with pytest.raises(Enough):
        Player([long_bag], PlayOptions(delay=0), CollectingSink(limit=5)).run()
    assert _read_ahead_threads() == [] and gc.get_freeze_count() == 0


def test_bag_play_corrupt_chunk_is_raised_not_hung(tmp_path):
    from hrc_bridge.bag import BagError, Reader

    path = write_small_bag(tmp_path / "c.bag", "lz4", n=80)
    with Reader(path) as r:
        victim = r.chunks[3]
    data = bytearray(path.read_bytes())
    mid = victim.data_pos + victim.data_len // 2
    data[mid : mid + 8] = b"\xde\xad\xbe\xef" * 2
    path.write_bytes(bytes(data))
    sink = CollectingSink()
    t0 = time.monotonic()
    with pytest.raises(BagError, match=f"chunk at offset {victim.pos}"):
        Player([path], PlayOptions(delay=0, rate=20.0), sink).run()
    assert time.monotonic() - t0 < 10 and 0 < len(sink.got) and _read_ahead_threads() == []
