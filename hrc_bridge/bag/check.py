"""``bag check``: a bag's types against the bundled definitions (md5 and full definition text).

``rosbag check`` treats a type as current only when its md5 matches and its definition text is
the installed one (``old._full_text.strip() == new._full_text.strip()``); it prints what needs
migration and still exits 0. We report each mismatch on its own line and exit 1, so scripts can
rely on the exit code. ``--messages`` also decodes every message and re-serializes it: genpy does
not notice a truncated payload, a byte comparison does.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

from hrc_bridge import msg as hmsg

from .decode import Decoder
from .reader import Reader
from .records import BagError


@dataclass(frozen=True)
class Finding:
    topic: str
    type: str
    problem: str
    fatal: bool = True

    def __str__(self) -> str:
        return f"{self.topic} [{self.type}]: {self.problem}"


def check_types(reader: Reader) -> list[Finding]:
    """Mismatches between each connection's type and the bundled definitions."""
    findings: list[Finding] = []
    seen: set[tuple[str, str, str, str]] = set()
    for conn in reader.connections:
        key = (conn.topic, conn.type, conn.md5sum, conn.definition)
        if key in seen:
            continue
        seen.add(key)
        try:
            md5 = hmsg.md5sum(conn.type)
            text = hmsg.full_text(conn.type)
        except ValueError:
            findings.append(
                Finding(
                    conn.topic,
                    conn.type,
                    "unknown type (not in the bundled definitions); it decodes from the bag's own definition",
                    fatal=False,
                )
            )
            continue
        if md5 != conn.md5sum:
            findings.append(Finding(conn.topic, conn.type, f"md5 mismatch: bag {conn.md5sum}, bundled {md5}"))
        elif text.strip() != conn.definition.strip():
            findings.append(
                Finding(
                    conn.topic,
                    conn.type,
                    "definition differs from the bundled one (same md5): rosbag check would "
                    "ask for a migration",
                )
            )
    return findings


def check_messages(reader: Reader) -> list[Finding]:
    """Messages that do not decode, or do not re-serialize to their own bytes."""
    decoder = Decoder()
    findings: list[Finding] = []
    for conn, stamp, data in reader.messages():
        try:
            msg = decoder.decode(conn, data)
            again = hmsg.serialize(msg)
        except BagError as exc:
            findings.append(Finding(conn.topic, conn.type, f"at {stamp / 1e9:.9f}: {exc}"))
            continue
        if bytes(again) != bytes(data):
            findings.append(
                Finding(
                    conn.topic,
                    conn.type,
                    f"at {stamp / 1e9:.9f}: payload of {len(data)} bytes re-serializes to {len(again)} bytes",
                )
            )
    return findings


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge bag check",
        description="Check a bag's types against the bundled definitions (exit 1 on any mismatch).",
    )
    parser.add_argument("bag", metavar="BAGFILE")
    parser.add_argument(
        "--messages",
        action="store_true",
        help="also decode and re-serialize every message and compare the bytes",
    )
    args = parser.parse_args(argv)
    with Reader(args.bag) as reader:
        findings = check_types(reader)
        if args.messages:
            findings += check_messages(reader)
    for finding in findings:
        print(finding)
    if not any(f.fatal for f in findings):
        print("Bag file does not need any migrations.")
    return 1 if any(f.fatal for f in findings) else 0
