"""``bag export``: one topic of a bag to CSV, JSON Lines, or (images) PNG files.

* ``csv``: the ``rostopic echo -p`` layout (``%time`` in ns, then flattened ``field.*`` columns);
* ``jsonl``: one object per message, ``{"topic", "time" (ns), "type", "msg"}``, the message as
  plain data (times as ``{secs, nsecs}``, ``uint8[]`` as base64, as rosbridge does);
* ``png``: ``sensor_msgs/Image`` (rgb8, bgr8, rgba8, bgra8, mono8, mono16, 8UC1/3) and
  ``sensor_msgs/CompressedImage`` messages, one ``frame%06d.png`` per message in the output folder;
* ``mcap``: the whole bag (or the topics named) as MCAP with the ``ros1`` profile: one ``ros1msg``
  schema per type (the bag's full definition text), one ``ros1`` channel per connection (with its
  md5sum, callerid and latching as channel metadata), the messages' raw bytes unchanged in bag time
  order, log time = bag time (what Foxglove and ``mcap-ros1-support`` read).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .decode import Decoder, flatten, to_plain
from .progress import progress
from .reader import Reader
from .records import BagError

_CHANNELS = {
    "rgb8": 3,
    "bgr8": 3,
    "rgba8": 4,
    "bgra8": 4,
    "mono8": 1,
    "8UC1": 1,
    "8UC3": 3,
    "mono16": 1,
    "16UC1": 1,
}


def image_array(msg: Any) -> Any:
    """A ``sensor_msgs/Image`` as a numpy array in OpenCV's channel order (BGR)."""
    import cv2  # optional heavy dependency (LAZY_ALLOWED): only image export needs it

    enc = msg.encoding
    if enc not in _CHANNELS:
        raise BagError(f"image encoding {enc!r} is not supported (use one of {', '.join(_CHANNELS)})")
    depth = np.uint16 if enc in ("mono16", "16UC1") else np.uint8
    channels = _CHANNELS[enc]
    itemsize = np.dtype(depth).itemsize
    row = msg.width * channels * itemsize
    if msg.step < row or len(msg.data) < msg.step * msg.height:
        raise BagError(
            f"image of {msg.width}x{msg.height} {enc} has only {len(msg.data)} bytes (step {msg.step})"
        )
    buf = np.frombuffer(bytes(msg.data), dtype=np.uint8)[: msg.step * msg.height].reshape(
        msg.height, msg.step
    )
    img = buf[:, :row].copy().view(depth).reshape(msg.height, msg.width, channels)
    if depth is np.uint16 and msg.is_bigendian:
        img = img.byteswap()
    if enc == "rgb8":
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    elif enc == "rgba8":
        img = cv2.cvtColor(img, cv2.COLOR_RGBA2BGRA)
    return img


def export_mcap(bag: str, topics: list[str] | None, out: str) -> int:
    """Write ``bag`` (only ``topics`` if given) to the MCAP file ``out``; returns the message count."""
    from mcap.writer import CompressionType, Writer

    with Reader(bag) as reader:
        missing = [t for t in topics or [] if t not in reader.topics]
        if missing:
            raise BagError(f"{bag}: no topic {missing[0]} in the bag")
        total = sum(info.count for name, info in reader.topics.items() if not topics or name in topics)
        bar = progress(total, f"exporting {bag} to MCAP")
        n = 0
        with open(out, "wb") as stream:
            writer = Writer(stream, compression=CompressionType.ZSTD)
            writer.start(profile="ros1", library="hrc_bridge")
            schemas: dict[tuple[str, str], int] = {}
            channels: dict[int, int] = {}
            for conn in reader.connections:
                if topics and conn.topic not in topics:
                    continue
                key = (conn.type, conn.definition)
                if key not in schemas:
                    schemas[key] = writer.register_schema(conn.type, "ros1msg", conn.definition.encode())
                meta = {"md5sum": conn.md5sum, "latching": "1" if conn.latching else "0"}
                if conn.callerid:
                    meta["callerid"] = conn.callerid
                channels[conn.id] = writer.register_channel(conn.topic, "ros1", schemas[key], meta)
            seqs: dict[int, int] = {}
            for conn, stamp, data in reader.messages(topics=topics or None):
                channel = channels[conn.id]
                seqs[channel] = seqs.get(channel, -1) + 1
                writer.add_message(channel, log_time=stamp, data=bytes(data), publish_time=stamp,
                                   sequence=seqs[channel])
                n += 1
                bar.update(1)
            writer.finish()
        bar.close()
    return n


def export(bag: str, topic: str, fmt: str, out: str | None) -> int:
    """Export ``topic`` of ``bag``; returns the number of messages written."""
    decoder = Decoder()
    with Reader(bag) as reader:
        if topic not in reader.topics:
            raise BagError(f"{bag}: no topic {topic} in the bag")
        total = reader.topics[topic].count
        bar = progress(total, f"exporting {topic}")
        n = 0
        if fmt == "png":
            import cv2

            folder = Path(out or Path(bag).stem + topic.replace("/", "_"))
            folder.mkdir(parents=True, exist_ok=True)
            for conn, _, data in reader.messages(topics=[topic]):
                msg = decoder.decode(conn, data)
                name = folder / f"frame{n:06d}.png"
                if conn.type == "sensor_msgs/CompressedImage":
                    img = cv2.imdecode(np.frombuffer(bytes(msg.data), np.uint8), cv2.IMREAD_UNCHANGED)
                    if img is None:
                        raise BagError(f"compressed image {n} on {topic} does not decode")
                elif conn.type == "sensor_msgs/Image":
                    img = image_array(msg)
                else:
                    raise BagError(f"{topic} is {conn.type}, not an image topic")
                if not cv2.imwrite(str(name), img):
                    raise BagError(f"{name}: cannot write")
                n += 1
                bar.update(1)
            bar.close()
            return n
        stream = open(out, "w", newline="") if out else sys.stdout
        try:
            writer = csv.writer(stream) if fmt == "csv" else None
            for conn, stamp, data in reader.messages(topics=[topic]):
                msg = decoder.decode(conn, data)
                if writer is not None:
                    cols = flatten(msg)
                    if n == 0:
                        writer.writerow(["%time", *(name for name, _ in cols)])
                    writer.writerow([stamp, *(v for _, v in cols)])
                else:
                    stream.write(
                        json.dumps(
                            {"topic": conn.topic, "time": stamp, "type": conn.type, "msg": to_plain(msg)}
                        )
                        + "\n"
                    )
                n += 1
                bar.update(1)
        finally:
            bar.close()
            if out:
                stream.close()
        return n


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge bag export",
        description="Export a topic of a bag to CSV (rostopic echo -p layout), JSON Lines, or PNG files.",
    )
    parser.add_argument("bag", metavar="BAGFILE")
    parser.add_argument("topic", metavar="TOPIC", nargs="*",
                        help="the topic (csv, jsonl, png: exactly one; mcap: any, default all)")
    parser.add_argument(
        "-f",
        "--format",
        choices=["csv", "jsonl", "png", "mcap"],
        default="csv",
        help="output format (default csv; png for image topics; mcap: the bag as MCAP, ROS 1 encoding)",
    )
    parser.add_argument(
        "-o", "--output", help="output file (csv, jsonl: default stdout; mcap: BAG.mcap) or folder (png)"
    )
    args = parser.parse_args(argv)
    if args.format == "mcap":
        out = args.output or str(Path(args.bag).with_suffix(".mcap"))
        n = export_mcap(args.bag, args.topic or None, out)
        print(f"{args.bag}: {n} messages -> {out}", file=sys.stderr)
        return 0
    if len(args.topic) != 1:
        parser.error(f"--format {args.format} exports exactly one topic")
    n = export(args.bag, args.topic[0], args.format, args.output)
    if args.output:
        print(f"{args.topic[0]}: {n} messages -> {args.output}", file=sys.stderr)
    return 0
