"""``rospy.numpy_msg``: message classes whose primitive arrays are numpy arrays.

As in rospy: ``numpy_msg(Floats)`` is a subclass of ``Floats`` with the same type and md5 (so it
talks to plain ``Floats`` endpoints) whose deserialized primitive arrays (``float32[]``...,
``uint8[]`` too) are numpy arrays of the field's dtype; numpy arrays are accepted when
serializing. Use it as the ``data_class`` of a ``Subscriber`` or ``Publisher``::

    from rospy.numpy_msg import numpy_msg
    rospy.Subscriber("floats", numpy_msg(Floats), callback)

Under ``hrc-bridge exec`` ``rospy.numpy_msg`` is the very same module object as
``hrc_bridge.rospy.numpy_msg`` (one class cache).
"""

from __future__ import annotations

import threading
from typing import Any

from hrc_bridge.msg import Message
from hrc_bridge.msg.message import _arrays_to_numpy

_numpy_msg_types: dict[type, type] = {}
_lock = threading.Lock()


def numpy_msg(msg_type: type[Message]) -> type[Message]:
    """The numpy variant of ``msg_type`` (cached: the same class for the same type)."""
    cls = _numpy_msg_types.get(msg_type)
    if cls is not None:
        return cls
    if not (isinstance(msg_type, type) and issubclass(msg_type, Message)):
        raise TypeError(f"numpy_msg() takes a ROS message class, not {msg_type!r}")
    base_deserialize_into = msg_type._deserialize_into

    def _deserialize_into(self: Any, data: Any) -> int:
        end = base_deserialize_into(self, data)
        _arrays_to_numpy(self)
        return end

    with _lock:
        cls = _numpy_msg_types.get(msg_type)
        if cls is None:
            cls = type(f"Numpy_{msg_type._type.replace('/', '__')}", (msg_type,), {
                # rospy's numpy classes repeat the slots (tools iterate ``__slots__``)
                "__slots__": msg_type.__slots__, "__module__": __name__,
                "_slot_types": msg_type._slot_types, "_md5sum": msg_type._md5sum,
                "_type": msg_type._type, "_has_header": msg_type._has_header,
                "_full_text": msg_type._full_text,
                # hrc_bridge.msg.deserialize (the transport's path) runs _deserialize_into
                "_deserialize_into": _deserialize_into,
            })
            _numpy_msg_types[msg_type] = cls
    return cls

