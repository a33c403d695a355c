"""``rospy.msg``: ``AnyMsg`` and rospy's message framing helpers.

``serialize_message(b, seq, msg)`` writes one length-prefixed message at the buffer's position (as
TCPROS frames it), stamping ``header.seq`` and a missing ``frame_id`` like rospy;
``deserialize_messages(b, queue, cls)`` reads every complete frame from position 0 to the buffer's
position into ``queue`` and keeps the incomplete rest at the start of the buffer.
"""

from __future__ import annotations

import struct
from typing import Any

from hrc_bridge.msg import AnyMsg, DeserializationError, Message
from hrc_bridge.transport.exceptions import ROSSerializationException

__all__ = ["AnyMsg", "args_kwds_to_message", "deserialize_messages", "serialize_message"]


def args_kwds_to_message(data_class: type[Message], args: Any, kwds: Any) -> Message:
    """The message ``publish(*args, **kwds)`` means: an instance, or fields positionally or by name.

    Raises:
        TypeError: both positional and keyword fields, or an instance of another type.
    """
    if args and kwds:
        raise TypeError("publish() can be called with arguments or keywords, but not both.")
    if kwds:
        return data_class(**kwds)
    if len(args) == 1 and isinstance(args[0], Message):
        arg = args[0]
        if arg._type != data_class._type and not issubclass(data_class, AnyMsg):
            raise TypeError(f"expected [{data_class._type}] but got [{arg._type}]")
        return arg
    return data_class(*(args or ()))


def serialize_message(b: Any, seq: int, msg: Message) -> None:
    """Write ``msg`` with its 4-byte length at ``b``'s position (``header.seq`` set to ``seq``)."""
    if getattr(msg, "_has_header", False):
        header = msg.header
        header.seq = seq
        if header.frame_id is None:
            header.frame_id = "0"
    try:
        body = msg._serialize()
    except Exception as exc:
        raise ROSSerializationException(f"cannot serialize {msg._type}: {exc}") from exc
    b.write(struct.pack("<I", len(body)))
    b.write(body)


def deserialize_messages(b: Any, msg_queue: list, data_class: type[Message],
                         queue_size: int | None = None, max_msgs: int | None = None,
                         start: int = 0) -> None:
    """Read the complete frames of ``b`` (up to its position) into ``msg_queue`` (rospy's contract)."""
    if b is None:
        raise DeserializationError("buffer is None")
    if msg_queue is None:
        raise DeserializationError("msg_queue is None")
    end = b.tell()
    b.seek(0)
    data = b.read(end)
    pos = start
    count = 0
    while end - pos >= 4 and (max_msgs is None or count < max_msgs):
        (size,) = struct.unpack_from("<I", data, pos)
        if end - pos - 4 < size:
            break
        msg = data_class()
        msg.deserialize(data[pos + 4 : pos + 4 + size])
        msg_queue.append(msg)
        if queue_size is not None and len(msg_queue) > queue_size:
            del msg_queue[0]
        count += 1
        pos += 4 + size
    rest = data[pos:]
    b.seek(0)
    b.truncate(0)
    if rest:
        b.write(rest)  # the position stays after the unread bytes, as rospy leaves it
