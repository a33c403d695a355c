"""``bag info``: a bag's summary laid out exactly like ``rosbag info`` (text, ``--yaml``, ``--freq``).

The layout, rounding and units are those of Debian's ``rosbag`` 1.15 (``Bag.__str__`` and
``_get_yaml_info``), so scripts that parse its output keep working; tests compare the two on the
same bags. Start and end are the first chunk's start and the last chunk's end, as rosbag reports
them (with stamps going backwards they differ from the minimum and maximum stamp). A damaged or
unindexed bag is summarised from what can be read, and each problem is reported on stderr.
"""

from __future__ import annotations

import argparse
import heapq
import itertools
import sys
import time
from pathlib import Path

from .reader import Reader
from .records import BagError


def _human_size(size: float) -> str:
    for suffix in ("KB", "MB", "GB", "TB", "PB", "EB", "ZB", "YB"):
        size /= 1024.0
        if size < 1024.0:
            return f"{size:.1f} {suffix}"
    return "-"


def _human_freq(freq: float) -> str:
    for suffix in ("Hz", "kHz", "MHz", "GHz", "THz", "PHz", "EHz", "ZHz", "YHz"):
        if freq < 1000.0:
            return f"{freq:.1f} {suffix}"
        freq /= 1000.0
    return "-"


def _time_str(secs: float) -> str:
    frac = f"{secs - int(secs):.2f}"[1:]
    return time.strftime("%b %d %Y %H:%M:%S", time.localtime(secs)) + frac


def _median(values: list[float]) -> float:
    values = sorted(values)
    n = len(values)
    if n % 2:
        return values[n // 2]
    return (values[n // 2 - 1] + values[n // 2]) / 2


def topic_frequencies(reader: Reader) -> dict[str, float]:
    """Median message rate per topic (Hz), from the index as ``rosbag info --freq`` computes it."""
    # rosbag's per-connection index: sorted within each chunk, chunks in file order
    per_conn: dict[int, list[int]] = {c.id: [] for c in reader.connections}
    for chunk in reader.chunks:
        in_chunk: dict[int, list[int]] = {}
        for t, _, cid in chunk.entries:
            in_chunk.setdefault(cid, []).append(t)
        for cid, stamps in in_chunk.items():
            per_conn[cid].extend(sorted(stamps))
    freqs: dict[str, float] = {}
    for topic, info in reader.topics.items():
        secs = [t / 1e9 for t in heapq.merge(*(per_conn[c.id] for c in info.connections))]
        if len(secs) > 1:
            period = _median([b - a for a, b in itertools.pairwise(secs)])
            if period > 0.0:
                freqs[topic] = 1.0 / period
    return freqs


def _compression(reader: Reader) -> tuple[dict[str, int], dict[str, int], dict[str, int]]:
    counts: dict[str, int] = {}
    unc: dict[str, int] = {}
    comp: dict[str, int] = {}
    for chunk in reader.chunks:
        counts[chunk.compression] = counts.get(chunk.compression, 0) + 1
        unc[chunk.compression] = unc.get(chunk.compression, 0) + chunk.size
        comp[chunk.compression] = comp.get(chunk.compression, 0) + chunk.data_len
    return counts, unc, comp


def _types(reader: Reader) -> list[tuple[str, str]]:
    seen: dict[str, str] = {}
    for conn in reader.connections:
        seen.setdefault(conn.type, conn.md5sum)
    return sorted(seen.items())


def format_text(reader: Reader, name: str, freq: bool = False) -> str:
    """The text of ``rosbag info [--freq]``."""
    rows: list[tuple[str, str]] = [("path", name), ("version", reader.version)]
    if not reader.chunks:
        rows.append(("size", _human_size(reader.size)))
    else:
        start, end = reader.start_time / 1e9, reader.end_time / 1e9
        duration = end - start
        secs, mins = duration % 60, int(duration / 60)
        hrs = int(mins / 60)
        if hrs > 0:
            dur = "%dhr %d:%02ds (%ds)" % (hrs, mins % 60, secs, duration)  # noqa: UP031 (rosbag's format)
        elif mins > 0:
            dur = "%d:%02ds (%ds)" % (mins, secs, duration)  # noqa: UP031
        else:
            dur = f"{duration:.1f}s"
        rows += [
            ("duration", dur),
            ("start", f"{_time_str(start)} ({start:.2f})"),
            ("end", f"{_time_str(end)} ({end:.2f})"),
            ("size", _human_size(reader.size)),
            ("messages", str(reader.message_count)),
        ]
        counts, unc, comp = _compression(reader)
        total = len(reader.chunks)
        parts = []
        for count, kind in sorted(((v, k) for k, v in counts.items()), reverse=True):
            if kind != "none":
                parts.append(f"{kind} [{count}/{total} chunks; {100.0 * comp[kind] / unc[kind]:.2f}%]")
            else:
                parts.append(f"{kind} [{count}/{total} chunks]")
        rows.append(("compression", ", ".join(parts)))
        if any(k != "none" for k in counts):
            tu, tc = sum(unc.values()), sum(comp.values())
            su, sc = _human_size(tu), _human_size(tc)
            width = max(len(su), len(sc))
            if duration > 0:
                ru, rc = _human_size(tu / duration), _human_size(tc / duration)
                rw = max(len(ru), len(rc))
                rows.append(("uncompressed", f"{su:>{width}} @ {ru:>{rw}}/s"))
                rows.append(("compressed", f"{sc:>{width}} @ {rc:>{rw}}/s ({100.0 * tc / tu:.2f}%)"))
            else:
                rows.append(("uncompressed", f"{su:>{width}}"))
                rows.append(("compressed", f"{sc:>{width}}"))
        types = _types(reader)
        topics = reader.topics
        freqs = topic_frequencies(reader) if freq else {}
        tw = max((len(t) for t in topics), default=0)
        dw = max((len(t) for t, _ in types), default=0)
        cw = max((len(str(i.count)) for i in topics.values()), default=0)
        fw = max((len(_human_freq(f)) for f in freqs.values()), default=0)
        for i, (typ, md5) in enumerate(types):
            rows.append(("types" if i == 0 else "", f"{typ:<{dw}} [{md5}]"))
        for i, (topic, info) in enumerate(topics.items()):
            s = f"{topic:<{tw}}   {info.count:>{cw}d} {'msgs' if info.count > 1 else 'msg '}"
            s += f" @ {_human_freq(freqs[topic]):>{fw}}" if topic in freqs else "   " + " " * fw
            s += f" : {info.type:<{dw}}"
            if len(info.connections) > 1:
                s += f" ({len(info.connections)} connections)"
            rows.append(("topics" if i == 0 else "", s))
    width = max(len(k) for k, _ in rows) + 1
    return "\n".join(f"{(k + ':') if k else '':<{width}} {v}" for k, v in rows).rstrip()


def format_yaml(reader: Reader, name: str, freq: bool = False) -> str:
    """The text of ``rosbag info --yaml [--freq]`` (ends with a newline, as rosbag's)."""
    s = f"path: {name}\nversion: {reader.version}\n"
    if not reader.chunks:
        return s + f"size: {reader.size}\nindexed: False\n"
    start, end = reader.start_time / 1e9, reader.end_time / 1e9
    s += f"duration: {end - start:.6f}\nstart: {start:.6f}\nend: {end:.6f}\nsize: {reader.size}\n"
    s += f"messages: {reader.message_count}\nindexed: True\n"
    counts, unc, comp = _compression(reader)
    main = sorted(((v, k) for k, v in counts.items()), reverse=True)[0][1]
    s += f"compression: {main}\n"
    if any(k != "none" for k in counts):
        s += f"uncompressed: {sum(unc.values())}\ncompressed: {sum(comp.values())}\n"
    s += "types:\n"
    for typ, md5 in _types(reader):
        s += f"    - type: {typ}\n      md5: {md5}\n"
    s += "topics:\n"
    freqs = topic_frequencies(reader) if freq else {}
    for topic, info in reader.topics.items():
        s += f"    - topic: {topic}\n      type: {info.type}\n      messages: {info.count}\n"
        if len(info.connections) > 1:
            s += f"      connections: {len(info.connections)}\n"
        if topic in freqs:
            s += f"      frequency: {freqs[topic]:.4f}\n"
    return s


def info_text(path: str | Path, *, yaml: bool = False, freq: bool = False) -> tuple[str, list[str]]:
    """Summary of the bag at ``path`` and the list of problems met reading it."""
    with Reader(path, recover=True) as reader:
        text = format_yaml(reader, str(path), freq) if yaml else format_text(reader, str(path), freq)
        return text, list(reader.problems)


def _key(text: str, key: str) -> str | None:
    """``rosbag info -y -k KEY``: one value (dotted path, list indexes allowed) of the YAML summary."""
    import yaml as pyyaml

    value: object = pyyaml.safe_load(text)
    for part in key.replace("]", "").replace("[", ".").split("."):
        if isinstance(value, dict) and part in value:
            value = value[part]
        elif isinstance(value, list) and part.lstrip("-").isdigit() and -len(value) <= int(part) < len(value):
            value = value[int(part)]
        else:
            return None
    if isinstance(value, (dict, list)):
        return pyyaml.safe_dump(value, default_flow_style=False).rstrip()
    return str(value)


def main(argv: list[str]) -> int:
    """``hrc-bridge bag info [-y [-k KEY]] [--freq] BAG ...``"""
    parser = argparse.ArgumentParser(
        prog="hrc-bridge bag info", description="Summarize the contents of one or more bag files."
    )
    parser.add_argument("bags", nargs="+", metavar="BAGFILE")
    parser.add_argument("-y", "--yaml", action="store_true", help="print information in YAML format")
    parser.add_argument("-k", "--key", help="print information on the given key (with --yaml)")
    parser.add_argument("--freq", action="store_true", help="display topic message frequency statistics")
    args = parser.parse_args(argv)
    if args.key and not args.yaml:
        parser.error("You can only specify key when printing in YAML format.")
    status = 0
    for i, path in enumerate(args.bags):
        try:
            text, problems = info_text(path, yaml=args.yaml, freq=args.freq)
        except BagError as exc:
            print(f"hrc-bridge bag info: {exc}", file=sys.stderr)
            status = 1
            continue
        if args.key:
            value = _key(text, args.key)
            if value is not None:
                print(value)
        else:
            print(text)
        for problem in problems:
            print(f"hrc-bridge bag info: {path}: {problem}", file=sys.stderr)
            status = 1
        if i < len(args.bags) - 1:
            print("---")
    return status
