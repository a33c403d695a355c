"""``message_filters``: filters that cache and synchronize messages by ``header.stamp``.

As ROS 1's ``message_filters`` Python module: a filter takes messages in (``connectInput`` on
an upstream filter) and passes them on to the callbacks registered with ``registerCallback(cb,
*args)`` (called ``cb(*msgs, *args)``).

- :class:`Subscriber`: a ``rospy.Subscriber`` as the source of a chain;
- :class:`Cache`: keeps the last ``cache_size`` messages, queried by time;
- :class:`TimeSynchronizer`: calls back with one message per input whose stamps are equal;
- :class:`ApproximateTimeSynchronizer`: the same within ``slop`` seconds (rospy's algorithm: the
  newest message is matched against the others' queued messages nearest in time);
- :class:`SimpleFilter`: the base class, for filters of your own.

Synchronizers with ``reset=True`` clear their queues when ROS time jumps backwards (a bag looped
with ``--clock``). Headerless messages are dropped with a warning unless ``allow_headerless``
(then stamped with ``rospy.Time.now()``).
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable, Sequence
from functools import reduce
from typing import TYPE_CHECKING, Any

from hrc_bridge.transport.clock import Duration, Time
from hrc_bridge.transport.rosout import logwarn
from hrc_bridge.transport.topics import Subscriber as _RospySubscriber

__all__ = ["ApproximateTimeSynchronizer", "Cache", "SimpleFilter", "Subscriber", "TimeSynchronizer"]


class SimpleFilter:
    """A filter's output: the registered callbacks."""

    def __init__(self) -> None:
        self.callbacks: dict[int, tuple[Callable[..., Any], tuple]] = {}

    def registerCallback(self, cb: Callable[..., Any], *args: Any) -> int:
        """Call ``cb(*msgs, *args)`` on every output; returns a connection id (for ``disconnect``)."""
        conn = len(self.callbacks)
        self.callbacks[conn] = (cb, args)
        return conn

    def signalMessage(self, *msg: Any) -> None:
        for cb, args in list(self.callbacks.values()):
            cb(*(msg + args))


class Subscriber(SimpleFilter):
    """``rospy.Subscriber(*args, **kwargs)`` whose messages are this filter's output."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__()
        self.topic = args[0]
        kwargs["callback"] = self.callback
        self.sub = _RospySubscriber(*args, **kwargs)

    def callback(self, msg: Any) -> None:
        self.signalMessage(msg)

    def getTopic(self) -> str:
        """The topic as given to the constructor."""
        return self.topic

    def unregister(self) -> None:
        self.sub.unregister()

    def __getattr__(self, key: str) -> Any:
        """Anything else is the subscriber's (``get_num_connections``...)."""
        if key == "sub":
            raise AttributeError(key)
        return getattr(self.sub, key)


def _stamp(msg: Any, allow_headerless: bool, who: str) -> Time | None:
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is not None:
        return stamp
    if not allow_headerless:
        logwarn(
            f"{who}: cannot use message filters with non-stamped messages "
            "(use the 'allow_headerless' constructor option to auto-assign ROS time)"
        )
        return None
    return Time.now()


class Cache(SimpleFilter):
    """The last ``cache_size`` messages of ``f`` (in arrival order), each passed on as it arrives."""

    def __init__(self, f: SimpleFilter, cache_size: int = 1, allow_headerless: bool = False) -> None:
        super().__init__()
        self.connectInput(f)
        self.cache_size = cache_size
        self.cache_msgs: list[Any] = []
        self.cache_times: list[Time] = []
        self.allow_headerless = allow_headerless
        self.lock = threading.Lock()

    def connectInput(self, f: SimpleFilter) -> None:
        self.incoming_connection = f.registerCallback(self.add)

    def add(self, msg: Any) -> None:
        stamp = _stamp(msg, self.allow_headerless, "Cache")
        if stamp is None:
            return
        with self.lock:
            self.cache_times.append(stamp)
            self.cache_msgs.append(msg)
            if len(self.cache_msgs) > self.cache_size:
                del self.cache_msgs[0]
                del self.cache_times[0]
        self.signalMessage(msg)

    def getInterval(self, from_stamp: Time, to_stamp: Time) -> list[Any]:
        """The messages stamped in ``[from_stamp, to_stamp]``."""
        with self.lock:
            return [
                m
                for m, t in zip(self.cache_msgs, self.cache_times, strict=True)
                if from_stamp <= t <= to_stamp
            ]

    def getElemAfterTime(self, stamp: Time) -> Any:
        """The first message stamped at or after ``stamp`` (``None`` if none)."""
        with self.lock:
            return next(
                (m for m, t in zip(self.cache_msgs, self.cache_times, strict=True) if t >= stamp), None
            )

    def getElemBeforeTime(self, stamp: Time) -> Any:
        """The last message stamped at or before ``stamp`` (``None`` if none)."""
        with self.lock:
            older = [m for m, t in zip(self.cache_msgs, self.cache_times, strict=True) if t <= stamp]
        return older[-1] if older else None

    def getLastestTime(self) -> Time | None:
        """The newest stamp (the original's spelling)."""
        with self.lock:
            return self.cache_times[-1] if self.cache_times else None

    def getOldestTime(self) -> Time | None:
        with self.lock:
            return self.cache_times[0] if self.cache_times else None

    def getLast(self) -> Any:
        with self.lock:
            return self.cache_msgs[-1] if self.cache_msgs else None


class _Synchronizer(SimpleFilter):
    def __init__(self, fs: Sequence[SimpleFilter], queue_size: int, reset: bool) -> None:
        super().__init__()
        self.queue_size = queue_size
        self.lock = threading.Lock()
        self.enable_reset = reset
        self.last_added = Time()
        self.connectInput(fs)

    def connectInput(self, fs: Sequence[SimpleFilter]) -> None:
        self.queues: list[dict[Time, Any]] = [{} for _ in fs]
        self.input_connections = [
            f.registerCallback(self.add, q, i) for i, (f, q) in enumerate(zip(fs, self.queues, strict=True))
        ]

    if TYPE_CHECKING:
        # each synchronizer's own matching rule, the callback of every input
        def add(self, msg: Any, my_queue: dict[Time, Any], my_queue_index: int | None = None) -> None: ...

    def _check_reset(self) -> None:
        if not self.enable_reset:
            return
        now = Time.now()
        if now < self.last_added:
            logwarn("message_filters: ROS time moved backwards: the synchronizer's queues are cleared")
            for q in self.queues:
                q.clear()
        self.last_added = now

    def _insert(self, my_queue: dict[Time, Any], stamp: Time, msg: Any) -> None:
        my_queue[stamp] = msg
        while len(my_queue) > self.queue_size:
            del my_queue[min(my_queue)]


class TimeSynchronizer(_Synchronizer):
    """Calls back with one message of each filter in ``fs`` when their stamps are exactly equal."""

    def __init__(self, fs: Sequence[SimpleFilter], queue_size: int, reset: bool = False) -> None:
        super().__init__(fs, queue_size, reset)

    def add(self, msg: Any, my_queue: dict[Time, Any], my_queue_index: int | None = None) -> None:
        with self.lock:
            self._check_reset()
            self._insert(my_queue, msg.header.stamp, msg)
            common = reduce(set.intersection, [set(q) for q in self.queues])
            for t in sorted(common):
                msgs = [q[t] for q in self.queues]
                self.signalMessage(*msgs)
                for q in self.queues:
                    for old in [s for s in q if s <= t]:
                        del q[old]


class ApproximateTimeSynchronizer(_Synchronizer):
    """Calls back with one message of each filter when their stamps lie within ``slop`` seconds."""

    def __init__(
        self,
        fs: Sequence[SimpleFilter],
        queue_size: int,
        slop: float,
        allow_headerless: bool = False,
        reset: bool = False,
    ) -> None:
        super().__init__(fs, queue_size, reset)
        self.slop = Duration.from_sec(slop)
        self.allow_headerless = allow_headerless

    def add(self, msg: Any, my_queue: dict[Time, Any], my_queue_index: int | None = None) -> None:
        stamp = _stamp(msg, self.allow_headerless, "ApproximateTimeSynchronizer")
        if stamp is None:
            return
        with self.lock:
            self._check_reset()
            self._insert(my_queue, stamp, msg)
            if my_queue_index is None:
                search_queues = self.queues
            else:
                search_queues = self.queues[:my_queue_index] + self.queues[my_queue_index + 1 :]
            candidates = []  # per other queue: its stamps within slop, nearest first
            for queue in search_queues:
                near = sorted((s for s in queue if abs(s - stamp) <= self.slop), key=lambda s: abs(s - stamp))
                if not near:
                    return
                candidates.append(near)
            for combo in itertools.product(*candidates):
                vv = list(combo)
                if my_queue_index is not None:
                    vv.insert(my_queue_index, stamp)
                qt = list(zip(self.queues, vv, strict=True))
                if max(vv) - min(vv) < self.slop and all(t in q for q, t in qt):
                    msgs = [q[t] for q, t in qt]
                    self.signalMessage(*msgs)
                    for q, t in qt:
                        del q[t]
                    break
