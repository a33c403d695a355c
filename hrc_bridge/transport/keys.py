"""Zenoh key expressions of the graph: the zenoh-bridge-ros1 wire format plus our own metadata.

Data (zenoh-bridge-ros1 ``topic_utilities.rs``, so a real ROS 1 graph behind that bridge sees us):

- topic / service: ``<hex(type)>/<md5>/<bridge_ns>/<name without outer slashes>``, payload = the raw
  ROS 1 body (no length prefix). Services are queryables on the same scheme with the srv type/md5.
- discovery beacons: ``ros1_discovery_info/*/<pub|sub|srv|cl>/<hex(type)>/<md5>/<bridge_ns>/<name>``
  with an empty payload, every second (the bridge's ALOHA protocol).

Ours (all under the verbatim chunk ``@hrc``, which no ``*`` of a data subscription can match):

- liveliness tokens, one per endpoint, so tools see endpoints appear and disappear:
  ``@hrc/lv/node/<node>/<pid>`` and ``@hrc/lv/<pub|sub|srv>/<name>/<node>/<hex(type)>/<md5>/<latched>/<id>``
  where ``<name>``/``<node>`` are the graph names with ``/`` written as ``%`` (one chunk each),
  ``latched`` is ``0``/``1`` and ``id`` makes two endpoints of one node on one name distinct.
- message definitions are too long for a key, so every node answers a queryable
  ``@hrc/meta/<node>`` with a JSON document of its endpoints including each full definition;
  tools fetch it only when they need the definition (recorder, ``topic info``).
- parameter server: queryable ``@hrc/param/<op>`` (see ``params``).
"""

from __future__ import annotations

from dataclasses import dataclass

DISCOVERY_PREFIX = "ros1_discovery_info"
LV_PREFIX = "@hrc/lv"
META_PREFIX = "@hrc/meta"
PARAM_PREFIX = "@hrc/param"


def type_hex(type_name: str) -> str:
    """Lowercase hex of the ROS type name (``std_msgs/String`` -> ``7374...``)."""
    return type_name.encode().hex()


def type_from_hex(chunk: str) -> str:
    return bytes.fromhex(chunk).decode()


def strip_name(name: str) -> str:
    """The graph name without outer slashes, as the bridge puts it in keys."""
    return name.strip("/")


def mangle(name: str) -> str:
    """A graph name as a single key chunk (``/a/b`` -> ``%a%b``)."""
    return name.replace("/", "%") or "%"


def unmangle(chunk: str) -> str:
    return chunk.replace("%", "/")


def data_key(type_name: str, md5: str, name: str, bridge_ns: str = "*") -> str:
    """Topic or service key; ``type_name == '*'`` (AnyMsg) gives ``*/*/ns/name``."""
    if type_name == "*":
        return f"*/*/{bridge_ns}/{strip_name(name)}"
    return f"{type_hex(type_name)}/{md5}/{bridge_ns}/{strip_name(name)}"


@dataclass(frozen=True)
class DataKey:
    """A parsed topic/service key."""

    type: str
    md5sum: str
    bridge_ns: str
    name: str


def parse_data_key(key: str) -> DataKey | None:
    """Parse a data key; ``None`` when it is not one (e.g. wildcards in the type chunk)."""
    parts = str(key).split("/", 3)
    if len(parts) != 4:
        return None
    try:
        type_name = type_from_hex(parts[0])
    except ValueError:
        return None
    return DataKey(type_name, parts[1], parts[2], "/" + parts[3])


def discovery_key(kind: str, type_name: str, md5: str, name: str, bridge_ns: str = "*") -> str:
    """ALOHA beacon key of the bridge; ``kind`` is ``pub``, ``sub``, ``srv`` or ``cl``."""
    return f"{DISCOVERY_PREFIX}/*/{kind}/{type_hex(type_name)}/{md5}/{bridge_ns}/{strip_name(name)}"


DISCOVERY_ALL = f"{DISCOVERY_PREFIX}/*/*/*/*/*/*/**"


def parse_discovery_key(key: str) -> tuple[str, DataKey] | None:
    parts = str(key).split("/", 6)
    if len(parts) != 7 or parts[0] != DISCOVERY_PREFIX:
        return None
    try:
        type_name = type_from_hex(parts[3])
    except ValueError:
        return None
    return parts[2], DataKey(type_name, parts[4], parts[5], "/" + parts[6])


def node_token(node: str, pid: int) -> str:
    return f"{LV_PREFIX}/node/{mangle(node)}/{pid}"


def endpoint_token(kind: str, name: str, node: str, type_name: str, md5: str, latched: bool, uid: str) -> str:
    return (
        f"{LV_PREFIX}/{kind}/{mangle(name)}/{mangle(node)}/{type_hex(type_name)}/{md5}/"
        f"{int(bool(latched))}/{uid}"
    )


def endpoint_query(kind: str = "*", name: str | None = None) -> str:
    """Liveliness selector of endpoints of ``kind`` (``*`` = all kinds), optionally one name."""
    return f"{LV_PREFIX}/{kind}/{mangle(name) if name else '*'}/**"


@dataclass(frozen=True)
class Token:
    """A parsed liveliness token: ``kind`` is ``node``, ``pub``, ``sub`` or ``srv``."""

    kind: str
    node: str
    name: str = ""
    type: str = ""
    md5sum: str = ""
    latched: bool = False
    pid: int = 0


def parse_token(key: str) -> Token | None:
    parts = str(key).split("/")
    if len(parts) < 4 or "/".join(parts[:2]) != LV_PREFIX:
        return None
    kind = parts[2]
    try:
        if kind == "node" and len(parts) == 5:
            return Token("node", unmangle(parts[3]), pid=int(parts[4]))
        if kind in ("pub", "sub", "srv") and len(parts) == 9:
            return Token(
                kind,
                node=unmangle(parts[4]),
                name=unmangle(parts[3]),
                type=type_from_hex(parts[5]),
                md5sum=parts[6],
                latched=parts[7] == "1",
            )
    except ValueError:
        return None
    return None


def meta_key(node: str) -> str:
    return f"{META_PREFIX}/{mangle(node)}"


META_ALL = f"{META_PREFIX}/*"


def param_key(op: str) -> str:
    return f"{PARAM_PREFIX}/{op}"
