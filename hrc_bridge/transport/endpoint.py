"""The lifecycle every endpoint of a node shares: attach, announce, rebind on adoption, close.

The role of rospy's shared ``rospy.topics.Topic`` base, for every kind of endpoint here:
``Publisher``, ``Subscriber`` and ``RawSubscriber`` (``topics``), ``Service`` and ``ServiceProxy``
(``services``) and ``Timer`` (``clock``). One mechanism, in this order:

1. ``_attach(node, name)`` (in the constructor): the endpoint's node (given, else the
   registry's, see ``registration.get_node``) and its name resolved by that node.
2. ``_announce()``: the endpoint's liveliness token and metadata on the graph, when
   :meth:`Endpoint._announcement` says what to announce (``Node.register``), and its place in
   the node: an *owned* endpoint is closed by its node at shutdown; a *follower*
   (``owned = False``: proxies, timers) only moves with it.
3. ``_rebind(node, name=None)``: ``Node.adopt`` hands the endpoint to the node ``init_node``
   created (rospy: endpoints made before ``init_node`` belong to its node). The name is resolved
   again by the new node (its remappings apply); :meth:`Endpoint._move` re-declares whatever
   depends on the node or the name, the endpoint is announced under the new node, then withdrawn
   from the old one, then the old Zenoh objects are released. A closed endpoint, or one that
   would not change, stays as it is.
4. ``close()``: once; withdraws the announcement, then :meth:`Endpoint._release` undeclares the
   Zenoh objects. Each kind keeps rospy's name for it (``unregister``, ``shutdown``).

Subclasses hold ``_node``, ``_given_name``, ``name``/``resolved_name`` (when named), ``_uid``
(the token's id, ``None`` when not announced) and ``_closed``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

from hrc_bridge.transport.registration import get_node

if TYPE_CHECKING:  # typing only: node is built on the modules that import this one
    from hrc_bridge.transport.node import Node


@dataclass(frozen=True)
class Announcement:
    """What an endpoint announces on the graph (the arguments of ``Node.register`` but its name)."""

    kind: str
    type: str
    md5sum: str
    definition: str
    latched: bool = False
    #: the zenoh-bridge-ros1 discovery beacon kind (``pub``/``sub``/``srv``), ``None`` for none
    beacon: str | None = None
    extra: dict[str, Any] | None = field(default=None, hash=False)


def undeclare(obj: Any) -> None:
    """Undeclare a Zenoh object (publisher, subscriber, queryable, querier...) if there is one;
    a session closed already has undeclared it."""
    if obj is not None:
        try:
            obj.undeclare()
        except Exception:  # session already closed
            pass


class Endpoint:
    """Base of the endpoints of a node; see the module docstring for the lifecycle."""

    #: closed by the node at shutdown (True), or only moved with it by ``Node.adopt`` (False)
    owned: ClassVar[bool] = True

    _node: Node
    _given_name: str | None
    _uid: int | None
    _closed: bool

    def _attach(self, node: Node | None, name: str | None) -> Node:
        """Bind to ``node`` (``None``: the registry's) and resolve ``name`` (``None``: unnamed)."""
        self._node = get_node(node)
        self._given_name = name
        self._uid = None
        self._closed = False
        if name is not None:
            self.resolved_name = self.name = self._node.resolve_name(name)
        return self._node

    def _announcement(self) -> Announcement | None:
        """What to announce on the graph; ``None``: nothing (the endpoint is only held by its node)."""
        return None

    def _announce(self) -> None:
        """Announce the endpoint under ``self._node`` and let the node hold it."""
        node = self._node
        reg = self._announcement()
        if reg is not None:
            self._uid = node.register(reg.kind, self.name, reg.type, reg.md5sum, reg.definition,
                                      reg.latched, beacon=reg.beacon, extra=reg.extra)
        node.attach(self)

    def _withdraw(self, node: Node, uid: int | None) -> None:
        """Withdraw the announcement ``uid`` from ``node`` and leave it."""
        if uid is not None:
            node.unregister(uid)
        node.detach(self)

    def _move(self, old: Node, renamed: bool) -> Callable[[], None] | None:
        """Re-declare what depends on the node (now ``self._node``) or, if ``renamed``, the name.

        Called by :meth:`_rebind` before the endpoint is announced under the new node; returns what
        releases the old Zenoh objects once it is (``None``: nothing to release).
        """
        return None

    def _rebind(self, node: Node, name: str | None = None) -> None:
        """Move to ``node`` (``Node.adopt``), with ``name`` instead of the given name if set."""
        given = self._given_name if name is None else name
        new_name = None if given is None else node.resolve_name(given)
        if self._closed or (node is self._node and (given is None or new_name == self.name)):
            return
        old, old_uid = self._node, self._uid
        renamed = given is not None and new_name != self.name
        self._node, self._given_name = node, given
        if new_name is not None:
            self.resolved_name = self.name = new_name
        release = self._move(old, renamed)
        self._announce()
        self._withdraw(old, old_uid)
        if release is not None:
            release()

    def _release(self) -> None:
        """Undeclare the endpoint's Zenoh objects (called once, by :meth:`close`)."""

    def close(self) -> None:
        """Withdraw the endpoint from the graph and release it; later calls do nothing."""
        if self._closed:
            return
        self._closed = True
        uid, self._uid = self._uid, None
        self._withdraw(self._node, uid)
        self._release()
