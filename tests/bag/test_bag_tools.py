"""The ``hrc-bridge bag`` verbs and the Python API on bags of ours."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import subprocess
import sys
from pathlib import Path

import pytest
from bag_helpers import string_bytes, write_small_bag

from hrc_bridge.bag import Bag, BagError, Reader, Writer
from hrc_bridge.bag.cli import main as bag_main
from hrc_bridge.msg import Time, full_text, get_message_class, md5sum, serialize


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """``hrc-bridge bag ARGS`` in this process (what the console script runs), output captured."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = bag_main(list(args))
        except SystemExit as exc:  # argparse errors and --help
            code = exc.code if isinstance(exc.code, int) else 1
    return subprocess.CompletedProcess(["hrc-bridge", "bag", *args], code, out.getvalue(), err.getvalue())


def run_process(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "hrc_bridge", "bag", *args], capture_output=True, text=True, timeout=60
    )


def raw_messages(path: Path, order: str = "time") -> list[tuple[str, str, str, int, bytes]]:
    with Reader(path) as r:
        return [(c.topic, c.type, c.md5sum, t, d) for c, t, d in r.messages(order=order)]


@pytest.mark.parametrize("compression", ["none", "bz2", "lz4"])
def test_bag_writer_reader_round_trip(tmp_path, compression):
    path = write_small_bag(tmp_path / "a.bag", compression, n=100)
    msgs = raw_messages(path)
    assert len(msgs) == 205
    with Reader(path) as r:
        assert len(r.chunks) > 5 and {c.compression for c in r.chunks} == {compression}
        chat = r.topics["/chatter"].connections[0]
        # the C++ recorder's connection header, definition byte-identical to genmsg's full text
        assert list(chat.header) == ["callerid", "latching", "md5sum", "message_definition", "topic", "type"]
        state = r.topics["/state"].connections[0]
        assert state.latching and state.definition == full_text("human_robot_collaboration_msgs/ArmState")
        assert state.md5sum == md5sum("human_robot_collaboration_msgs/ArmState")
        num = r.topics["/num"].connections[0]
        assert list(num.header) == ["topic", "type", "md5sum", "message_definition"]  # like Python Bag.write
    if compression == "lz4":
        assert b"\x04\x22\x4d\x18\x64" in path.read_bytes()


def test_bag_time_order_several_connections_and_backwards_stamps(tmp_path):
    path = tmp_path / "b.bag"
    with Writer(path, chunk_threshold=200) as w:
        a = w.add_connection("/x", "std_msgs/String", callerid="/a")
        b = w.add_connection("/x", "std_msgs/String", callerid="/b")
        for i in range(50):
            w.write(a, 10**9 * (100 - i), string_bytes(f"a{i}"))  # backwards across chunks
            w.write(b, 10**9 * (50 + i), string_bytes(f"b{i}"))
    msgs = raw_messages(path)
    stamps = [m[3] for m in msgs]
    assert stamps == sorted(stamps) and len(msgs) == 100
    file_order = raw_messages(path, order="file")
    assert [m[4] for m in file_order[:2]] == [string_bytes("a0"), string_bytes("b0")]
    with Reader(path) as r:
        assert len(r.topics["/x"].connections) == 2
        assert r.start_time == r.chunks[0].start  # rosbag info's start: the first chunk's
    text = run_cli("info", str(path)).stdout
    assert "(2 connections)" in text


def test_bag_api_rosbag_style(tmp_path):
    path = tmp_path / "api.bag"
    pose_cls = get_message_class("geometry_msgs/PoseStamped")
    with Bag(path, "w", compression="lz4") as bag:
        for i in range(10):
            p = pose_cls()
            p.header.frame_id = "base"
            p.pose.position.x = float(i)
            bag.write("/pose", p, Time(10 + i))
        bag.write("/chatter", get_message_class("std_msgs/String")(data="hi"), Time(30))
    with Bag(path) as bag:
        assert bag.get_message_count() == 11 and bag.get_message_count("/pose") == 10
        assert bag.get_start_time() == 10.0 and bag.get_end_time() == 30.0
        info = bag.get_type_and_topic_info()
        assert info.topics["/pose"].msg_type == "geometry_msgs/PoseStamped"
        assert info.topics["/pose"].frequency == pytest.approx(1.0)
        got = list(bag.read_messages(topics="/pose", start_time=Time(12), end_time=Time(14)))
        assert [m.message.pose.position.x for m in got] == [2.0, 3.0, 4.0]
        assert got[0].timestamp == Time(12)
        raw = next(bag.read_messages(topics=["/chatter"], raw=True))
        assert raw.message[0] == "std_msgs/String" and raw.message[1] == string_bytes("hi")


def test_bag_empty_and_thousands_of_chunks(tmp_path):
    empty = tmp_path / "empty.bag"
    with Writer(empty):
        pass
    with Reader(empty) as r:
        assert r.message_count == 0 and list(r.messages()) == []
    many = tmp_path / "many.bag"
    with Writer(many, compression="lz4", chunk_threshold=10) as w:
        c = w.add_connection("/n", "std_msgs/Int32")
        for i in range(3000):
            w.write(c, 10**9 + i * 10**6, i.to_bytes(4, "little"))
    with Reader(many) as r:
        assert len(r.chunks) == 3000
        assert [int.from_bytes(d, "little") for _, _, d in r.messages()] == list(range(3000))


@pytest.mark.parametrize("compression", ["none", "lz4", "bz2"])
def test_bag_big_messages_are_zero_copy_views(tmp_path, compression):
    from hrc_bridge.bag.reader import VIEW_BYTES

    image = get_message_class("sensor_msgs/Image")
    pixels = bytes(range(256)) * (VIEW_BYTES // 128)
    path = tmp_path / "img.bag"
    with Writer(path, compression=compression) as w:
        cam = w.add_connection("/cam", "sensor_msgs/Image")
        num = w.add_connection("/num", "std_msgs/Int32")
        for i in range(3):
            width = len(pixels) - i
            img = image(height=1, width=width, encoding="mono8", step=width, data=pixels[i:])
            w.write(cam, 10**9 + i, serialize(img))
            w.write(num, 10**9 + i, i.to_bytes(4, "little"))
    reader = Reader(path)
    with reader:
        got = list(reader.messages())
    # read after close: the views keep their memory (mapping or decompressed chunk) alive
    big = [d for c, _, d in got if c.topic == "/cam"]
    small = [d for c, _, d in got if c.topic == "/num"]
    assert all(isinstance(d, memoryview) and d.readonly for d in big)
    assert all(isinstance(d, bytes) for d in small) and small == [i.to_bytes(4, "little") for i in range(3)]
    from hrc_bridge.bag import Decoder

    dec = Decoder()
    for i, d in enumerate(big):
        msg = dec.decode(reader.topics["/cam"].connections[0], d)
        assert msg.data == pixels[i:] and msg.width == len(pixels) - i
    # the rosbag-style API hands out bytes, as rosbag does
    with Bag(path) as bag:
        raws = [m.message[1] for m in bag.read_messages(topics=["/cam"], raw=True)]
    assert all(type(d) is bytes for d in raws) and raws == [bytes(d) for d in big]


def test_bag_decoder_gives_views_of_big_byte_arrays(tmp_path):
    from hrc_bridge.bag import Decoder
    from hrc_bridge.bag.reader import VIEW_BYTES

    cloud_cls, field_cls = (
        get_message_class("sensor_msgs/PointCloud2"),
        get_message_class("sensor_msgs/PointField"),
    )
    payload = bytes(range(251)) * (VIEW_BYTES // 100)
    cloud = cloud_cls(
        height=1,
        width=len(payload) // 16,
        point_step=16,
        row_step=len(payload),
        data=payload,
        fields=[field_cls(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate("xyz")],
        is_dense=True,
    )
    cloud.header.frame_id = "base"
    jpeg = get_message_class("sensor_msgs/CompressedImage")(format="jpeg", data=payload[::-1])
    path = tmp_path / "big.bag"
    with Writer(path, compression="bz2") as w:
        for topic, msg in (("/cloud", cloud), ("/jpeg", jpeg)):
            w.write(w.add_connection(topic, msg._type), 10**9, serialize(msg))
    with Reader(path) as r:
        got = {c.topic: (c, d) for c, _, d in r.messages()}
    decoder = Decoder()
    for topic, original in (("/cloud", cloud), ("/jpeg", jpeg)):
        conn, data = got[topic]
        msg = decoder.decode(conn, data)
        assert isinstance(msg.data, memoryview) and msg.data == original.data
        assert msg == original and serialize(msg) == serialize(original)  # every other field intact
        plain = Decoder(views=False).decode(conn, data)
        assert type(plain.data) is bytes and plain == msg
    # a damaged payload still fails with the named error, not a half-decoded message
    conn, data = got["/cloud"]
    with pytest.raises(BagError, match="does not decode as sensor_msgs/PointCloud2"):
        decoder.decode(conn, memoryview(bytes(data)[:-3]))
    with Bag(path) as bag:
        assert all(type(m.message.data) is bytes for m in bag.read_messages())


def test_bag_info_cli(tmp_path):
    path = write_small_bag(tmp_path / "i.bag", "lz4")
    out = run_cli("info", str(path))
    assert out.returncode == 0 and out.stdout.startswith(f"path:         {path}\n")
    assert "/state      3 msgs    : human_robot_collaboration_msgs/ArmState" in out.stdout
    yml = run_cli("info", "--yaml", "--freq", str(path)).stdout
    assert "frequency: 100.0000" in yml and "compression: lz4" in yml
    assert run_cli("info", "-y", "-k", "messages", str(path)).stdout.strip() == "123"
    assert run_cli("info", "-k", "messages", str(path)).returncode == 2  # key needs --yaml, as rosbag


def test_bag_echo_filter_check(tmp_path):
    path = write_small_bag(tmp_path / "e.bag", "bz2", n=30)
    out = run_cli("echo", str(path), "/state", "-n", "1")
    assert out.returncode == 0 and out.stdout == 'state: "START"\naction: "home"\nobject: \'\'\n---\n'
    assert run_cli("echo", str(path), "/nope").returncode == 1
    filtered = tmp_path / "f.bag"
    res = run_cli("filter", str(path), str(filtered), "topic == '/num' and m.data % 2 == 0")
    assert res.returncode == 0, res.stderr
    with Reader(filtered) as r:
        assert r.topics["/num"].count == 15 and list(r.topics) == ["/num"]
        assert r.chunks[0].compression == "bz2"
    bad = run_cli("filter", str(path), str(tmp_path / "g.bag"), "m.nonexistent > 1")
    assert bad.returncode == 1 and "expression failed" in bad.stderr and len(bad.stderr.splitlines()) == 1
    assert run_cli("filter", str(path), str(tmp_path / "h.bag"), "topic ==").returncode == 1
    ok = run_cli("check", str(path))
    assert ok.returncode == 0 and "does not need any migrations" in ok.stdout
    assert run_cli("check", "--messages", str(path)).returncode == 0


def test_bag_check_finds_md5_and_definition_mismatches(tmp_path):
    path = tmp_path / "m.bag"
    with Writer(path) as w:
        stripped = w.add_connection(
            "/a", "std_msgs/Header", callerid="/x", definition="uint32 seq\ntime stamp\nstring frame_id"
        )
        wrong = w.add_connection("/b", "std_msgs/String", md5sum="0" * 32, definition="string data\n")
        trunc = w.add_connection("/c", "std_msgs/String")
        w.write(stripped, 1, serialize(get_message_class("std_msgs/Header")()))
        w.write(wrong, 2, string_bytes("x"))
        w.write(trunc, 3, string_bytes("hello")[:-2])  # a truncated payload
    out = run_cli("check", "--messages", str(path))
    assert out.returncode == 1
    assert "/a [std_msgs/Header]: definition differs" in out.stdout
    assert "/b [std_msgs/String]: md5 mismatch" in out.stdout
    assert "/c [std_msgs/String]: at" in out.stdout


def test_bag_compress_decompress_keep_messages(tmp_path):
    path = write_small_bag(tmp_path / "c.bag", "none")
    before = raw_messages(path)
    assert run_cli("compress", "--lz4", str(path)).returncode == 0
    assert (tmp_path / "c.orig.bag").exists()
    with Reader(path) as r:
        assert {c.compression for c in r.chunks} == {"lz4"}
    assert raw_messages(path) == before
    assert bag_main(["compress", "--output-dir", str(tmp_path / "out"), str(path)]) == 1  # no such dir
    (tmp_path / "out").mkdir()
    assert bag_main(["compress", "-q", "--output-dir", str(tmp_path / "out"), str(path)]) == 0
    with Reader(tmp_path / "out" / "c.bag") as r:
        assert {c.compression for c in r.chunks} == {"bz2"}
    assert bag_main(["decompress", "-f", str(path)]) == 0
    with Reader(path) as r:
        assert {c.compression for c in r.chunks} == {"none"}
    assert raw_messages(path) == before


def test_bag_export_csv_jsonl_png(tmp_path):
    path = tmp_path / "x.bag"
    image = get_message_class("sensor_msgs/Image")
    with Bag(path, "w") as bag:
        for i in range(3):
            bag.write(
                "/cam",
                image(height=4, width=5, encoding="rgb8", step=15, data=bytes([i * 40] * 60)),
                Time(1 + i),
            )
        bag.write("/chatter", get_message_class("std_msgs/String")(data="a,b"), Time(2))
    assert run_cli("export", str(path), "/cam", "-f", "png", "-o", str(tmp_path / "png")).returncode == 0
    import cv2

    frames = sorted((tmp_path / "png").glob("*.png"))
    assert len(frames) == 3 and cv2.imread(str(frames[2])).shape == (4, 5, 3)
    assert int(cv2.imread(str(frames[2]))[0, 0, 0]) == 80
    assert run_cli("export", str(path), "/chatter", "-o", str(tmp_path / "c.csv")).returncode == 0
    rows = list(csv.reader((tmp_path / "c.csv").open()))
    assert rows == [["%time", "field.data"], ["2000000000", "a,b"]]
    lines = run_cli("export", str(path), "/cam", "-f", "jsonl").stdout.splitlines()
    assert len(lines) == 3 and json.loads(lines[0])["msg"]["encoding"] == "rgb8"
    res = run_cli("export", str(path), "/chatter", "-f", "png", "-o", str(tmp_path / "p2"))
    assert res.returncode == 1 and "not an image topic" in res.stderr


def test_bag_cli_errors_and_help(tmp_path):
    assert run_process("--help").returncode == 0  # the real console entry point
    for verb in (
        "info",
        "check",
        "filter",
        "compress",
        "decompress",
        "reindex",
        "echo",
        "export",
        "play",
        "record",
    ):
        assert run_cli(verb, "--help").returncode == 0, verb
    res = run_process("frobnicate")
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 1
    with pytest.raises(BagError, match="exists already"):
        Writer(write_small_bag(tmp_path / "w.bag"))
