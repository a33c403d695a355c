"""Smoke test of the contract API: every known type builds, round-trips, and matches the test vectors."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

import hrc_bridge.msg as m

DATA = Path(__file__).resolve().parents[1] / "data"


def _vectors() -> list[tuple[str, str, str]]:
    rows = []
    for line in (DATA / "MD5SUMS").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, kind, md5 = line.split()
            rows.append((name, kind, md5))
    return rows


def test_msg_smoke_md5_and_full_text_match_vectors():
    full = json.loads((DATA / "FULLTEXT.json").read_text())
    for name, kind, md5 in _vectors():
        assert m.md5sum(name) == md5, name
        if kind == "msg":
            assert m.get_message_class(name)._md5sum == md5
            assert m.full_text(name) == full[name], name
        else:
            assert m.get_service_class(name)._md5sum == md5


def test_msg_smoke_every_type_round_trips_with_defaults():
    for name in m.message_types():
        cls = m.get_message_class(name)
        msg = cls()
        data = m.serialize(msg)
        buff = io.BytesIO()
        msg.serialize(buff)
        assert buff.getvalue() == data
        assert m.deserialize(cls, data) == msg, name
        assert cls().deserialize(data) == msg


def test_msg_smoke_virtual_modules_and_constants():
    from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionRequest, DoActionResponse
    from hrc_bridge.msgs.std_msgs.msg import String

    assert DoAction._request_class is DoActionRequest
    assert DoAction._response_class is DoActionResponse
    assert DoActionRequest._type == "human_robot_collaboration_msgs/DoActionRequest"
    assert DoActionRequest.ACTION_HOME == "home"
    assert DoActionResponse.NO_OBJ == "No object detected"
    assert m.serialize(String("hi")) == b"\x02\x00\x00\x00hi"


def test_msg_smoke_unknown_type():
    with pytest.raises(m.UnknownTypeError, match="nope_msgs/Nope"):
        m.get_message_class("nope_msgs/Nope")
