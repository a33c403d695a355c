"""Errors with one root: every exception class hrc_bridge defines derives from ``HrcBridgeError``
(keeping the rospy, rosbag and rosbags names users catch), and the bag writer raises writer errors."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest
from rosbags.rosbag1 import ReaderError, WriterError

import hrc_bridge
from hrc_bridge.bag import BagError, Writer
from hrc_bridge.errors import HrcBridgeError


def _modules() -> list[str]:
    return [m.name for m in pkgutil.walk_packages(hrc_bridge.__path__, "hrc_bridge.")
            if ".definitions" not in m.name and not m.name.endswith("__main__")]


def test_every_exception_class_derives_from_the_root():
    classes, bad = 0, []
    for name in _modules():
        module = importlib.import_module(name)
        for attr, obj in vars(module).items():
            if inspect.isclass(obj) and issubclass(obj, BaseException) and obj.__module__ == name:
                classes += 1
                if not issubclass(obj, HrcBridgeError):
                    bad.append(f"{name}.{attr}")
    assert classes > 40
    assert not bad, f"exception classes outside HrcBridgeError: {bad}"


def test_the_writer_raises_writer_errors(tmp_path):
    writer = Writer(tmp_path / "x.bag")
    with pytest.raises(BagError) as info:
        writer.write(None, 0, b"")  # not open
    assert isinstance(info.value, WriterError) and not isinstance(info.value, ReaderError)
