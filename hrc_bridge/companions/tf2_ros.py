"""``tf2_ros``: a transform buffer over ``/tf`` and ``/tf_static``, with its listener and broadcasters.

As ROS 1's ``tf2_ros`` (its ``BufferCore`` in pure Python, with numpy):

- :class:`Buffer` (``BufferCore`` too) keeps, per child frame, the transforms to its parent for
  the last ``cache_time`` (default 10 s) of their stamps; static transforms hold at every time.
  ``lookup_transform(target, source, time, timeout)`` chains them through the frames' common
  ancestor, interpolating each link at ``time`` (translation linearly, rotation by slerp);
  ``time`` 0 (``rospy.Time()``) means the latest time every link of the chain has.
  ``lookup_transform_full`` goes through ``fixed_frame`` between two times. ``can_transform*``
  answer the same questions with a bool. A ``timeout`` waits (wall time) for the data to arrive.
- Errors, all :class:`TransformException`: :class:`LookupException` (an unknown frame),
  :class:`ConnectivityException` (frames in two unconnected trees),
  :class:`ExtrapolationException` (a time outside a link's cache), :class:`InvalidArgumentException`
  (a frame id starting with ``/``, an empty one, a non-normalized rotation), and
  :class:`TimeoutException`.
- :class:`TransformListener` fills a buffer from ``/tf`` and ``/tf_static``;
  :class:`TransformBroadcaster` publishes on ``/tf``, :class:`StaticTransformBroadcaster` latched on
  ``/tf_static``.
- ``Buffer.transform(obj, target_frame, timeout)`` transforms a ``PointStamped``,
  ``PoseStamped`` or ``Vector3Stamped`` (see :mod:`hrc_bridge.companions.tf2_geometry_msgs`).
"""

from __future__ import annotations

import bisect
import copy
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hrc_bridge.companions import tf2_geometry_msgs
from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.msg import get_message_class
from hrc_bridge.transport.clock import Duration, Time
from hrc_bridge.transport.topics import Publisher, Subscriber

__all__ = [
    "Buffer",
    "BufferCore",
    "ConnectivityException",
    "ExtrapolationException",
    "InvalidArgumentException",
    "LookupException",
    "StaticTransformBroadcaster",
    "TimeoutException",
    "TransformBroadcaster",
    "TransformException",
    "TransformListener",
]

TransformStamped = get_message_class("geometry_msgs/TransformStamped")
TFMessage = get_message_class("tf2_msgs/TFMessage")


class TransformException(HrcBridgeError):
    """Base of tf2's errors."""


class LookupException(TransformException):
    """A frame that the buffer does not know."""


class ConnectivityException(TransformException):
    """Two frames with no common ancestor."""


class ExtrapolationException(TransformException):
    """A time outside the data one link of the chain has."""


class InvalidArgumentException(TransformException):
    """A frame id or transform that tf2 refuses."""


class TimeoutException(TransformException):
    """The data did not arrive within the timeout."""


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def _quat_conj(q: np.ndarray) -> np.ndarray:
    return np.array([-q[0], -q[1], -q[2], q[3]])


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return _quat_mul(_quat_mul(q, np.array([v[0], v[1], v[2], 0.0])), _quat_conj(q))[:3]


def _slerp(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    dot = float(np.dot(a, b))
    if dot < 0.0:
        b, dot = -b, -dot
    if dot > 0.9995:
        q = a + t * (b - a)
        return q / np.linalg.norm(q)
    theta = np.arccos(min(dot, 1.0))
    return (np.sin((1 - t) * theta) * a + np.sin(t * theta) * b) / np.sin(theta)


@dataclass
class _Tf:
    """A rigid transform: ``p_parent = rotate(q, p_child) + t``."""

    t: np.ndarray
    q: np.ndarray

    def __mul__(self, other: _Tf) -> _Tf:
        return _Tf(self.t + _rotate(self.q, other.t), _quat_mul(self.q, other.q))

    def inverse(self) -> _Tf:
        qi = _quat_conj(self.q)
        return _Tf(-_rotate(qi, self.t), qi)


IDENTITY = _Tf(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))


@dataclass
class _FrameCache:
    """The transforms of one child frame to its parent, sorted by stamp (nanoseconds)."""

    static: bool = False
    stamps: list[int] = field(default_factory=list)
    samples: list[tuple[str, _Tf]] = field(default_factory=list)
    authority: str = ""

    def insert(self, stamp: int, parent: str, tf: _Tf, cache_ns: int) -> None:
        if self.static:
            self.stamps, self.samples = [0], [(parent, tf)]
            return
        if self.stamps and stamp < self.stamps[-1] - cache_ns:
            return  # older than the cache keeps: tf2 drops it (with a warning)
        i = bisect.bisect_left(self.stamps, stamp)
        if i < len(self.stamps) and self.stamps[i] == stamp:
            self.samples[i] = (parent, tf)
        else:
            self.stamps.insert(i, stamp)
            self.samples.insert(i, (parent, tf))
        horizon = self.stamps[-1] - cache_ns
        cut = bisect.bisect_left(self.stamps, horizon)
        if cut:
            del self.stamps[:cut]
            del self.samples[:cut]

    def latest(self) -> int:
        return 0 if self.static or not self.stamps else self.stamps[-1]

    def parent_at(self, stamp: int) -> str | None:
        if not self.samples:
            return None
        if self.static or stamp == 0:
            return self.samples[-1][0]
        i = min(bisect.bisect_left(self.stamps, stamp), len(self.stamps) - 1)
        return self.samples[i][0]

    def at(self, stamp: int, child: str) -> tuple[str, _Tf]:
        """The parent and the (interpolated) transform at ``stamp`` (0: the latest)."""
        if self.static or stamp == 0 or (len(self.stamps) == 1 and self.stamps[0] == stamp):
            return self.samples[-1] if stamp == 0 or self.static else self.samples[0]
        first, last = self.stamps[0], self.stamps[-1]
        if stamp < first or stamp > last:
            when = "past" if stamp < first else "future"
            edge = first if stamp < first else last
            raise ExtrapolationException(
                f"Lookup would require extrapolation into the {when}.  Requested time {stamp / 1e9:.9f} but "
                f"the {'earliest' if when == 'past' else 'latest'} data is at time {edge / 1e9:.9f}, "
                f"when looking up transform from frame [{child}]"
            )
        i = bisect.bisect_left(self.stamps, stamp)
        if self.stamps[i] == stamp:
            return self.samples[i]
        (p0, a), (p1, b) = self.samples[i - 1], self.samples[i]
        ratio = (stamp - self.stamps[i - 1]) / (self.stamps[i] - self.stamps[i - 1])
        if p0 != p1:  # reparented between the samples: tf2 takes the nearer one
            return (p0, a) if ratio < 0.5 else (p1, b)
        return p0, _Tf(a.t + ratio * (b.t - a.t), _slerp(a.q, b.q, ratio))


def _ns(t: Any) -> int:
    if isinstance(t, (int, float)):
        return int(t * 1e9)
    return t.to_nsec()


def _secs(d: Any) -> float:
    return d.to_sec() if hasattr(d, "to_sec") else float(d)


class BufferCore:
    """The transform tree (see the module docstring). Thread-safe.

    Args:
        cache_time: how long (``Duration`` or seconds of stamps) each frame's history is kept.
    """

    MAX_DEPTH = 1000

    def __init__(self, cache_time: Any = None) -> None:
        self.cache_time = (
            Duration(10)
            if cache_time is None
            else (cache_time if isinstance(cache_time, Duration) else Duration.from_sec(float(cache_time)))
        )
        self._cache_ns = self.cache_time.to_nsec()
        self._frames: dict[str, _FrameCache] = {}
        self._cond = threading.Condition()

    # --- input -----------------------------------------------------------------------------------------
    def set_transform(self, transform: Any, authority: str) -> bool:
        """Add one ``TransformStamped`` (False, and nothing stored, if tf2 refuses it)."""
        return self._set(transform, authority, static=False)

    def set_transform_static(self, transform: Any, authority: str) -> bool:
        """Add a transform that holds at every time."""
        return self._set(transform, authority, static=True)

    def _set(self, transform: Any, authority: str, static: bool) -> bool:
        child = transform.child_frame_id.lstrip("/")
        parent = transform.header.frame_id.lstrip("/")
        if not child or not parent or child == parent:
            return False
        r = transform.transform.rotation
        q = np.array([r.x, r.y, r.z, r.w], dtype=float)
        v = transform.transform.translation
        t = np.array([v.x, v.y, v.z], dtype=float)
        norm = float(np.linalg.norm(q))
        if not np.all(np.isfinite(q)) or not np.all(np.isfinite(t)) or abs(norm - 1.0) > 1e-2:
            return False
        with self._cond:
            cache = self._frames.get(child)
            if cache is None or (static and not cache.static):
                cache = self._frames[child] = _FrameCache(static=static)
            cache.authority = authority
            cache.insert(transform.header.stamp.to_nsec(), parent, _Tf(t, q / norm), self._cache_ns)
            self._frames.setdefault(parent, _FrameCache())
            self._cond.notify_all()
        return True

    def clear(self) -> None:
        """Forget every non-static transform."""
        with self._cond:
            for name in list(self._frames):
                if not self._frames[name].static:
                    self._frames[name] = _FrameCache()

    # --- queries -------------------------------------------------------------------------------------
    def _check_frame(self, frame: str, arg: str) -> str:
        if not frame:
            raise InvalidArgumentException(
                f"Invalid argument passed to lookupTransform argument {arg} in tf2 frame_ids cannot be empty"
            )
        if frame.startswith("/"):
            raise InvalidArgumentException(
                f'Invalid argument "{frame}" passed to lookupTransform argument '
                f"{arg} - in tf2 frame_ids cannot start with a '/'"
            )
        if frame not in self._frames:
            raise LookupException(f'"{frame}" passed to lookupTransform argument {arg} does not exist. ')
        return frame

    def _chain(self, frame: str, stamp: int) -> list[str]:
        chain = [frame]
        while len(chain) < self.MAX_DEPTH:
            parent = self._frames[chain[-1]].parent_at(stamp)
            if parent is None:
                return chain
            chain.append(parent)
        raise LookupException(f"the tf tree has a loop through [{frame}]")

    def _latest_common(self, links: list[str]) -> int:
        stamps = [self._frames[f].latest() for f in links if not self._frames[f].static]
        return min(stamps) if stamps else 0

    def _resolve(self, target: str, source: str, stamp: int) -> tuple[_Tf, int]:
        """``T_target_source`` at ``stamp`` (0: latest common) and the stamp used."""
        if target == source:
            return IDENTITY, stamp
        up_source, up_target = self._chain(source, stamp), self._chain(target, stamp)
        common = next((f for f in up_target if f in up_source), None)
        if common is None:
            raise ConnectivityException(
                f"Could not find a connection between '{target}' and '{source}' because they are not part of "
                "the same tree.Tf has two or more unconnected trees."
            )
        links = up_source[: up_source.index(common)] + up_target[: up_target.index(common)]
        if stamp == 0:
            stamp = self._latest_common(links)

        def to_common(chain: list[str]) -> _Tf:
            tf = IDENTITY
            for child in chain[: chain.index(common)]:
                try:
                    _, link = self._frames[child].at(stamp, child)
                except ExtrapolationException as exc:
                    raise ExtrapolationException(f"{exc} to frame [{target}]") from exc
                tf = link * tf
            return tf

        return to_common(up_target).inverse() * to_common(up_source), stamp

    def _wait(self, predicate: Any, timeout: Any) -> None:
        secs = _secs(timeout) if timeout is not None else 0.0
        if secs <= 0:
            return
        deadline = time.monotonic() + secs
        with self._cond:
            while not predicate():
                left = deadline - time.monotonic()
                if left <= 0:
                    return
                self._cond.wait(min(left, 0.05))

    def lookup_transform_core(self, target_frame: str, source_frame: str, time_: Any) -> Any:
        with self._cond:
            target = self._check_frame(target_frame, "target_frame")
            source = self._check_frame(source_frame, "source_frame")
            tf, stamp = self._resolve(target, source, _ns(time_))
        return _to_msg(tf, target_frame, source_frame, stamp)

    def lookup_transform(self, target_frame: str, source_frame: str, time: Any, timeout: Any = None) -> Any:
        """The ``TransformStamped`` taking data in ``source_frame`` to ``target_frame`` at ``time``."""
        self._wait(lambda: self._can(target_frame, source_frame, time), timeout)
        return self.lookup_transform_core(target_frame, source_frame, time)

    def lookup_transform_full(
        self,
        target_frame: str,
        target_time: Any,
        source_frame: str,
        source_time: Any,
        fixed_frame: str,
        timeout: Any = None,
    ) -> Any:
        """``source_frame`` at ``source_time`` to ``target_frame`` at ``target_time``, via ``fixed_frame``."""
        self._wait(
            lambda: self._can_full(target_frame, target_time, source_frame, source_time, fixed_frame), timeout
        )
        with self._cond:
            target = self._check_frame(target_frame, "target_frame")
            source = self._check_frame(source_frame, "source_frame")
            fixed = self._check_frame(fixed_frame, "fixed_frame")
            fixed_source, _ = self._resolve(fixed, source, _ns(source_time))
            target_fixed, stamp = self._resolve(target, fixed, _ns(target_time))
        return _to_msg(target_fixed * fixed_source, target_frame, source_frame, stamp)

    def _can(self, target: str, source: str, time_: Any) -> bool:
        try:
            self.lookup_transform_core(target, source, time_)
        except TransformException:
            return False
        return True

    def _can_full(self, target: str, target_time: Any, source: str, source_time: Any, fixed: str) -> bool:
        try:
            self.lookup_transform_full(target, target_time, source, source_time, fixed)
        except TransformException:
            return False
        return True

    def can_transform(
        self,
        target_frame: str,
        source_frame: str,
        time: Any,
        timeout: Any = None,
        return_debug_tuple: bool = False,
    ) -> Any:
        """True when ``lookup_transform`` would succeed (waiting up to ``timeout`` for it)."""
        self._wait(lambda: self._can(target_frame, source_frame, time), timeout)
        try:
            self.lookup_transform_core(target_frame, source_frame, time)
        except TransformException as exc:
            return (False, str(exc)) if return_debug_tuple else False
        return (True, "") if return_debug_tuple else True

    def can_transform_full(
        self,
        target_frame: str,
        target_time: Any,
        source_frame: str,
        source_time: Any,
        fixed_frame: str,
        timeout: Any = None,
        return_debug_tuple: bool = False,
    ) -> Any:
        self._wait(
            lambda: self._can_full(target_frame, target_time, source_frame, source_time, fixed_frame), timeout
        )
        try:
            self.lookup_transform_full(target_frame, target_time, source_frame, source_time, fixed_frame)
        except TransformException as exc:
            return (False, str(exc)) if return_debug_tuple else False
        return (True, "") if return_debug_tuple else True

    def can_transform_core(self, target_frame: str, source_frame: str, time: Any) -> tuple[bool, str]:
        """tf2's core call: ``(possible, error message)`` without waiting."""
        return self.can_transform(target_frame, source_frame, time, return_debug_tuple=True)

    def lookup_transform_full_core(
        self, target_frame: str, target_time: Any, source_frame: str, source_time: Any, fixed_frame: str
    ) -> Any:
        return self.lookup_transform_full(target_frame, target_time, source_frame, source_time, fixed_frame)

    def _frame_exists(self, frame_id: str) -> bool:
        with self._cond:
            return frame_id in self._frames

    def all_frames_as_yaml(self) -> str:
        """One entry per child frame: parent, broadcaster, latest stamp, buffer length."""
        lines = []
        with self._cond:
            for child, cache in sorted(self._frames.items()):
                if not cache.samples:
                    continue
                oldest = 0 if cache.static else cache.stamps[0]
                lines += [
                    f"{child}:",
                    f"  parent: '{cache.samples[-1][0]}'",
                    f"  broadcaster: '{cache.authority}'",
                    f"  most_recent_transform: {cache.latest() / 1e9:.6f}",
                    f"  oldest_transform: {oldest / 1e9:.6f}",
                    f"  buffer_length: {(cache.latest() - oldest) / 1e9:.3f}",
                ]
        return "\n".join(lines) + ("\n" if lines else "")

    def all_frames_as_string(self) -> str:
        with self._cond:
            return "".join(
                f"Frame {child} exists with parent {cache.samples[-1][0]}.\n"
                for child, cache in sorted(self._frames.items())
                if cache.samples
            )

    def _getFrameStrings(self) -> list[str]:
        with self._cond:
            return sorted(self._frames)


def _to_msg(tf: _Tf, target: str, source: str, stamp: int) -> Any:
    msg = TransformStamped()
    msg.header.frame_id = target
    msg.header.stamp = Time.from_nsec(stamp)
    msg.child_frame_id = source
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = map(float, tf.t)
    r = msg.transform.rotation
    r.x, r.y, r.z, r.w = map(float, tf.q)
    return msg


class Buffer(BufferCore):
    """``tf2_ros.Buffer``: :class:`BufferCore` plus ``transform()`` of stamped geometry messages.

    Args:
        cache_time: history kept per frame (default 10 s).
        debug: accepted (the original then serves ``~tf2_frames``; not offered here).
    """

    def __init__(self, cache_time: Any = None, debug: bool = True) -> None:
        super().__init__(cache_time)

    def transform(
        self, object_stamped: Any, target_frame: str, timeout: Any = None, new_type: Any = None
    ) -> Any:
        """``object_stamped`` expressed in ``target_frame`` (at its own stamp)."""
        do = tf2_geometry_msgs.TRANSFORMS.get(object_stamped._type)
        if do is None:
            raise TypeError(f"Type {object_stamped._type} is not loaded or supported")
        transform = self.lookup_transform(
            target_frame, object_stamped.header.frame_id, object_stamped.header.stamp, timeout
        )
        return do(object_stamped, transform)

    def transform_full(
        self,
        object_stamped: Any,
        target_frame: str,
        target_time: Any,
        fixed_frame: str,
        timeout: Any = None,
        new_type: Any = None,
    ) -> Any:
        do = tf2_geometry_msgs.TRANSFORMS.get(object_stamped._type)
        if do is None:
            raise TypeError(f"Type {object_stamped._type} is not loaded or supported")
        transform = self.lookup_transform_full(
            target_frame,
            target_time,
            object_stamped.header.frame_id,
            object_stamped.header.stamp,
            fixed_frame,
            timeout,
        )
        return do(object_stamped, transform)


class TransformListener:
    """Fills ``buffer`` from ``/tf`` and ``/tf_static`` until ``unregister()``.

    Args:
        buffer: the :class:`Buffer` to fill.
        queue_size: the subscribers' queue (default unbounded, as the original's ``None``).
    """

    def __init__(
        self,
        buffer: BufferCore,
        queue_size: int | None = None,
        buff_size: int = 65536,
        tcp_nodelay: bool = False,
    ) -> None:
        self.buffer = buffer
        self.tf_sub = Subscriber("/tf", TFMessage, self.callback, queue_size=queue_size)
        self.tf_static_sub = Subscriber("/tf_static", TFMessage, self.static_callback, queue_size=queue_size)

    def unregister(self) -> None:
        self.tf_sub.unregister()
        self.tf_static_sub.unregister()

    def _authority(self, msg: Any) -> str:
        header = getattr(msg, "_connection_header", None) or {}
        return header.get("callerid", "default_authority")

    def callback(self, data: Any) -> None:
        who = self._authority(data)
        for transform in data.transforms:
            self.buffer.set_transform(transform, who)

    def static_callback(self, data: Any) -> None:
        who = self._authority(data)
        for transform in data.transforms:
            self.buffer.set_transform_static(transform, who)


def _as_list(transform: Any) -> list[Any]:
    return list(transform) if isinstance(transform, (list, tuple)) else [transform]


class TransformBroadcaster:
    """Publishes ``TransformStamped`` messages on ``/tf``."""

    def __init__(self, queue_size: int = 100) -> None:
        self.pub_tf = Publisher("/tf", TFMessage, queue_size=queue_size)

    def sendTransform(self, transform: Any) -> None:
        """Publish one transform or a list of them."""
        self.pub_tf.publish(TFMessage(_as_list(transform)))


class StaticTransformBroadcaster:
    """Publishes transforms latched on ``/tf_static`` (each call replaces what the latch holds)."""

    def __init__(self, queue_size: int = 100) -> None:
        self.pub_tf = Publisher("/tf_static", TFMessage, queue_size=queue_size, latch=True)

    def sendTransform(self, transform: Any) -> None:
        self.pub_tf.publish(TFMessage([copy.copy(t) for t in _as_list(transform)]))
