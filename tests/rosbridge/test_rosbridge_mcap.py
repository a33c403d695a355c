"""``hrc-bridge bag export --format mcap``: read back with the mcap library (and mcap-ros1-support),
the same messages in the same order."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from hrc_bridge.bag import Reader
from hrc_bridge.bag.decode import Decoder

mcap_reader = pytest.importorskip("mcap.reader")
ros1_decoder = pytest.importorskip("mcap_ros1.decoder")

BAG = Path(__file__).resolve().parents[2] / "bags" / "session_B.bag"


def plain(value):
    """A decoded message of either library as plain data (times as (secs, nsecs))."""
    if hasattr(value, "secs") and hasattr(value, "nsecs"):
        return (value.secs, value.nsecs)
    if hasattr(value, "__slots__") and not isinstance(value, (str, bytes)):
        return {s: plain(getattr(value, s)) for s in value.__slots__}
    if isinstance(value, (bytes, bytearray, memoryview)):
        return bytes(value)
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def test_export_mcap_round_trip(tmp_path):
    out = tmp_path / "session_B.mcap"
    res = subprocess.run([sys.executable, "-m", "hrc_bridge", "bag", "export", str(BAG), "--format", "mcap",
                          "-o", str(out)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    with Reader(BAG) as bag:
        expected = [(c.topic, c.type, stamp, bytes(data)) for c, stamp, data in bag.messages()]
        definitions = {c.type: c.definition for c in bag.connections}
    with open(out, "rb") as f:
        reader = mcap_reader.make_reader(f)
        header = reader.get_header()
        got = [(ch.topic, sch.name, m.log_time, m.data) for sch, ch,
               m in reader.iter_messages(log_time_order=True)]
        summary = reader.get_summary()
    assert header.profile == "ros1"
    assert all(ch.message_encoding == "ros1" for ch in summary.channels.values())
    assert all(s.encoding == "ros1msg" and s.data.decode() == definitions[s.name]
               for s in summary.schemas.values())
    assert len(got) == len(expected) > 100
    assert got == expected  # same messages, same order, bytes unchanged

    # decoded by mcap-ros1-support from the schema alone: equal to our decoder's values
    decoder = Decoder()
    with Reader(BAG) as bag:
        ours = {}
        for c, _, data in bag.messages(topics=["/supportive_controller/decision", "/builder/state"]):
            ours.setdefault(c.topic, []).append(decoder.decode(c, data))
    with open(out, "rb") as f:
        reader = mcap_reader.make_reader(f, decoder_factories=[ros1_decoder.DecoderFactory()])
        theirs = {}
        for _, ch, _, msg in reader.iter_decoded_messages(topics=list(ours)):
            theirs.setdefault(ch.topic, []).append(msg)
    assert ours and set(ours) == set(theirs)
    for topic, msgs in ours.items():
        assert len(msgs) == len(theirs[topic])
        for a, b in zip(msgs, theirs[topic], strict=True):
            assert plain(a) == plain(b)


def test_export_mcap_unknown_topic_is_one_line(tmp_path):
    res = subprocess.run([sys.executable, "-m", "hrc_bridge", "bag", "export", str(BAG), "/nope", "-f",
                          "mcap",
                          "-o", str(tmp_path / "x.mcap")], capture_output=True, text=True, timeout=120)
    assert res.returncode != 0 and "no topic /nope" in res.stderr and "Traceback" not in res.stderr
