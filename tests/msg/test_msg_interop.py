"""Interop with Debian's genpy: same bytes, and each side reads the other's messages.

For every type Debian's /usr/bin/python3 can import (its own packages plus the bundled custom packages,
generated with Debian's genmsg_py.py/gensrv_py.py by ``oracle.genpy_path()``), a sample message with a
non-default value in every field (unicode strings, arrays, nested messages, times, negative
durations, constant values) is built on both sides from one value tree, in one batch subprocess.
"""

from __future__ import annotations

import pickle

import oracle
import pytest

import hrc_bridge.msg as m
from hrc_bridge.msg.spec import split_type

pytestmark = oracle.requires_ros1

_INTS = {
    "int8": (-100, 1), "byte": (-7, 1), "uint8": (200, 1), "char": (65, 1), "int16": (-30000, 3),
    "uint16": (60000, 7), "int32": (-2_000_000_000, 11), "uint32": (4_000_000_000, 13),
    "int64": (-(2**62), 17), "uint64": (2**63, 19),
}


def sample_value(type_: str, k: int, constants: list) -> object:
    """A non-default value of ROS type ``type_`` (``k`` varies it between fields)."""
    base, array, length = split_type(type_)
    if array:
        count = length if length is not None else (2 if "/" in base else 3)
        if base in ("uint8", "char"):
            return bytes((k * 7 + i) % 256 for i in range(count))
        return [sample_value(base, k + i + 1, constants) for i in range(count)]
    for c in constants:
        if c.type_ == base:
            return c.value
    if base == "bool":
        return True
    if base in _INTS:
        start, step = _INTS[base]
        return start + (k * step) % 50
    if base in ("float32", "float64"):
        return k + 0.5 if base == "float32" else k * 1.25 + 0.001
    if base == "string":
        return f"s{k} \u00e9\u2713 ok"
    if base == "time":
        return ("__time__", 1_700_000_000 + k, 123_456_789 + k)
    if base == "duration":
        return ("__duration__", -5 - k, 500_000_000 + k)
    return sample_tree(base, k)


def sample_tree(type_name: str, k: int = 0) -> dict:
    cls = m.get_message_class(type_name)
    spec = cls._spec
    tree: dict = {"__type__": type_name}
    for i, f in enumerate(spec.fields):
        same_type = [c for c in spec.constants if c.type_ == f.base and not f.array]
        tree[f.name] = sample_value(f.type_, k + i + 1, same_type)
    return tree


def build(tree: object) -> object:
    """Value tree -> hrc_bridge message / value."""
    if isinstance(tree, dict):
        cls = m.get_message_class(tree["__type__"])
        return cls(**{key: build(v) for key, v in tree.items() if key != "__type__"})
    if isinstance(tree, tuple) and tree and tree[0] in ("__time__", "__duration__"):
        return (m.Time if tree[0] == "__time__" else m.Duration)(tree[1], tree[2])
    if isinstance(tree, list):
        return [build(v) for v in tree]
    return tree


def to_tree(value: object) -> object:
    if isinstance(value, m.Message):
        tree = {"__type__": value._type}
        tree.update({s: to_tree(getattr(value, s)) for s in value.__slots__})
        return tree
    if isinstance(value, m.Time):
        return ("__time__", value.secs, value.nsecs)
    if isinstance(value, m.Duration):
        return ("__duration__", value.secs, value.nsecs)
    if isinstance(value, (list, tuple)):
        return [to_tree(v) for v in value]
    return value


# Runs under Debian's python: builds each tree with genpy, serializes it, reads our bytes back.
_GENPY_SIDE = r"""
import importlib, io, pickle, sys
import genpy

def cls_of(name):
    pkg, short = name.split('/')
    for kind in ('msg', 'srv'):
        try:
            mod = importlib.import_module(pkg + '.' + kind)
        except ImportError:
            continue
        if hasattr(mod, short):
            return getattr(mod, short)
    return None

def build(tree):
    if isinstance(tree, dict):
        return cls_of(tree['__type__'])(**{k: build(v) for k, v in tree.items() if k != '__type__'})
    if isinstance(tree, tuple) and tree and tree[0] in ('__time__', '__duration__'):
        return (genpy.Time if tree[0] == '__time__' else genpy.Duration)(tree[1], tree[2])
    if isinstance(tree, list):
        return [build(v) for v in tree]
    return tree

def ser(msg):
    buff = io.BytesIO()
    msg.serialize(buff)
    return buff.getvalue()

out = {}
for name, tree, ours in pickle.load(sys.stdin.buffer):
    cls = cls_of(name)
    if cls is None:
        out[name] = None
        continue
    try:
        theirs = ser(build(tree))
        back = cls().deserialize(ours)
        out[name] = {'bytes': theirs, 'reserialized': ser(back), 'md5': cls._md5sum,
                     'full_text': cls._full_text, 'str': str(back), 'has_header': cls._has_header}
    except Exception as exc:
        out[name] = {'error': '%s: %s' % (type(exc).__name__, exc)}
sys.stdout.buffer.write(pickle.dumps(out, protocol=4))
"""


def _all_types() -> list[str]:
    reg = m.registry()
    return sorted(set(m.message_types()) | set(reg.service_halves))


@pytest.fixture(scope="module")
def genpy_results() -> tuple[dict, dict, dict]:
    trees = {name: sample_tree(name) for name in _all_types()}
    ours = {name: m.serialize(build(tree)) for name, tree in trees.items()}
    payload = pickle.dumps([(n, trees[n], ours[n]) for n in trees], protocol=4)
    result = oracle.run_py(_GENPY_SIDE, input=payload, timeout=120)
    assert result.returncode == 0, result.stderr.decode()[-3000:]
    return trees, ours, pickle.loads(result.stdout)


def test_msg_interop_every_bundled_type_is_compared(genpy_results):
    _trees, _, results = genpy_results
    reg = m.registry()
    bundled = {n for n in reg.bundled if n not in reg.srvs} | set(reg.service_halves)
    missing = sorted(n for n in bundled if results.get(n) is None)
    assert not missing, f"Debian genpy lacks bundled types: {missing}"
    assert len([n for n in results if results[n] is not None]) >= 150


def test_msg_interop_same_bytes_as_genpy(genpy_results):
    _trees, ours, results = genpy_results
    compared = 0
    for name, res in results.items():
        if res is None:
            continue
        assert "error" not in res, f"{name}: {res.get('error')}"
        assert res["bytes"] == ours[name], name
        assert res["reserialized"] == ours[name], name
        compared += 1
    assert compared >= 150


def test_msg_interop_we_read_genpy_bytes(genpy_results):
    trees, _, results = genpy_results
    for name, res in results.items():
        if res is None:
            continue
        cls = m.get_message_class(name)
        assert to_tree(m.deserialize(cls, res["bytes"])) == trees[name], name


def test_msg_interop_class_attributes_match_genpy(genpy_results):
    _, _, results = genpy_results
    reg = m.registry()
    for name, res in results.items():
        if res is None:
            continue
        cls = m.get_message_class(name)
        assert cls._md5sum == res["md5"], name
        assert cls._has_header == res["has_header"], name
        if name in reg.bundled or name in reg.service_halves:
            # Noetic-only types have rosbags' comment-free text; bundled ones are byte-exact
            assert cls._full_text == res["full_text"], name


def test_msg_interop_str_matches_genpy(genpy_results):
    _, ours, results = genpy_results
    for name, res in results.items():
        if res is None:
            continue
        msg = m.deserialize(m.get_message_class(name), ours[name])
        assert str(msg) == res["str"], name


_DYNAMIC_SIDE = r"""
import pickle, sys
import genpy.dynamic
out = {}
for name, full_text, ours in pickle.load(sys.stdin.buffer):
    try:
        cls = genpy.dynamic.generate_dynamic(name, full_text)[name]
        msg = cls().deserialize(ours)
        import io
        buff = io.BytesIO()
        msg.serialize(buff)
        out[name] = (cls._md5sum, buff.getvalue())
    except Exception as exc:
        out[name] = ('error', '%s: %s' % (type(exc).__name__, exc))
sys.stdout.buffer.write(pickle.dumps(out, protocol=4))
"""


def test_msg_interop_full_texts_work_with_genpy_dynamic():
    """What rosbag does with a bag's message_definition: genpy.dynamic on our full text."""
    reg = m.registry()
    names = sorted(n for n in reg.bundled if n not in reg.srvs)
    batch = []
    for name in names:
        cls = m.get_message_class(name)
        batch.append((name, cls._full_text, m.serialize(build(sample_tree(name)))))
    result = oracle.run_py(_DYNAMIC_SIDE, input=pickle.dumps(batch, protocol=4), timeout=120)
    assert result.returncode == 0, result.stderr.decode()[-3000:]
    out = pickle.loads(result.stdout)
    for name, _, ours in batch:
        md5, data = out[name]
        assert md5 == m.md5sum(name), (name, data)
        assert data == ours, name
