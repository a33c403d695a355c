"""``bag echo``: the messages of topics in a bag as YAML, like ``rostopic echo -b BAG TOPIC``.

Each message is printed in genpy's YAML style followed by ``---``; ``-p`` prints
``rostopic echo -p`` CSV instead (``%time`` in ns, then ``field.*`` columns). Types the bundled
definitions lack decode from the bag's own definitions.
"""

from __future__ import annotations

import argparse
import sys

from .decode import Decoder, flatten
from .reader import Reader
from .records import BagError


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge bag echo", description="Print the messages of topics of a bag (rostopic echo -b)."
    )
    parser.add_argument("bag", metavar="BAGFILE")
    parser.add_argument("topics", nargs="+", metavar="TOPIC")
    parser.add_argument("-n", type=int, dest="count", help="print only the first N messages")
    parser.add_argument("-p", action="store_true", dest="plot", help="print in CSV (rostopic echo -p) format")
    parser.add_argument("--offset", action="store_true", help="print the bag time of each message")
    args = parser.parse_args(argv)
    decoder = Decoder()
    printed = 0
    out = sys.stdout
    with Reader(args.bag) as reader:
        missing = [t for t in args.topics if t not in reader.topics]
        if missing:
            raise BagError(f"{args.bag}: no topic {', '.join(missing)} in the bag")
        header_done = False
        for conn, stamp, data in reader.messages(topics=args.topics):
            if args.count is not None and printed >= args.count:
                break
            msg = decoder.decode(conn, data)
            if args.plot:
                cols = flatten(msg)
                if not header_done:
                    out.write(",".join(["%time", *(name for name, _ in cols)]) + "\n")
                    header_done = True
                out.write(",".join([str(stamp), *(str(v) for _, v in cols)]) + "\n")
            else:
                if args.offset:
                    out.write(f"# time: {stamp / 1e9:.9f} topic: {conn.topic}\n")
                out.write(f"{msg}\n---\n")
            printed += 1
    return 0
