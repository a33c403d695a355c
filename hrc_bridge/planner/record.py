"""The planner record: everything that rebuilds a planner, as one JSON-able document.

A record names its format and holds the task (the HTM document), the model (``faithful`` and the
:class:`~hrc_bridge.planner.supportive.SupportiveParams`), the search parameters
(:class:`~hrc_bridge.planner.config.PlannerConfig`, seed included) and the history of
``[action, observation]`` pairs::

    {"format": "hrc_bridge.planner/1", "task": {...}, "model": {"faithful": false, "params": {...}},
     "planner": {"iterations": 500, "seed": 0, ...}, "history": [["bring leg", "none"], ...]}

This module is the only one that knows that layout: the runner writes records with :func:`encode`,
everything that rebuilds a planner (the controller node, ``regress``) reads them with
:func:`decode`, and :func:`apply_overrides` changes parameters by name (``--set NAME=VALUE``).
A session bag stores a record on ``/supportive_controller/config`` (:mod:`hrc_bridge.session`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import fields
from typing import Any

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.planner.config import PlannerConfig
from hrc_bridge.planner.htm import HTM, HTMError
from hrc_bridge.planner.supportive import SupportiveParams, SupportivePOMDP

__all__ = [
    "FORMAT",
    "RecordError",
    "apply_overrides",
    "check_override",
    "decode",
    "encode",
    "faithful_of",
    "history_of",
    "parse_override",
    "parse_overrides",
    "seed_of",
]

FORMAT = "hrc_bridge.planner/1"

#: Every parameter a record holds, by name: the search's first, then the model's (their names
#: do not overlap); the values are the defaults, whose types the overrides must match.
_SEARCH_DEFAULTS = {f.name: f.default for f in fields(PlannerConfig)}
_MODEL_DEFAULTS = {f.name: f.default for f in fields(SupportiveParams)}


class RecordError(HrcBridgeError, ValueError):
    """A planner record that cannot be read, or a parameter override that does not fit it."""


def encode(
    model: SupportivePOMDP, config: PlannerConfig, history: Sequence[Sequence[str]] = ()
) -> dict[str, Any]:
    """The record of a planner on ``model`` with ``config`` after ``history`` (JSON-able)."""
    return {
        "format": FORMAT,
        "task": model.htm.as_dictionary(),
        "model": {"faithful": model.faithful, "params": model.params.to_dict()},
        "planner": config.to_dict(),
        "history": [list(h) for h in history],
    }


def decode(doc: Any) -> tuple[SupportivePOMDP, PlannerConfig]:
    """The model and search parameters of a record (its history is not replayed).

    Raises:
        RecordError: ``doc`` is not a record of this format, or a value in it is invalid.
    """
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise RecordError(f"not a planner configuration (expected format {FORMAT!r})")
    try:
        htm = HTM.from_dictionary(doc["task"], "planner configuration")
        model = SupportivePOMDP(htm, SupportiveParams.from_dict(doc["model"]["params"]),
                                faithful=bool(doc["model"]["faithful"]))
        return model, PlannerConfig.from_dict(doc["planner"])
    except HTMError as exc:
        raise RecordError(str(exc)) from exc
    except KeyError as exc:
        raise RecordError(f"planner configuration: missing {exc}") from exc
    except (TypeError, ValueError) as exc:
        raise RecordError(f"planner configuration: {exc}") from exc


def seed_of(doc: Mapping[str, Any]) -> int:
    """The search seed of a record."""
    return int(doc["planner"]["seed"])


def faithful_of(doc: Mapping[str, Any]) -> bool:
    """Whether a record's search is the faithful one."""
    return bool(doc["planner"]["faithful"])


def history_of(doc: Mapping[str, Any]) -> list[list[str]]:
    """A record's ``[action, observation]`` pairs."""
    return [list(h) for h in doc.get("history", [])]


def parse_override(text: str) -> tuple[str, Any]:
    """``NAME=VALUE`` (the ``--set`` of the planner CLIs): VALUE as JSON when it parses, else as a
    string; :class:`RecordError` if there is no ``=`` or no name."""
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise RecordError("expected NAME=VALUE")
    try:
        return name, json.loads(value)
    except json.JSONDecodeError:
        return name, value


def check_override(name: str, value: Any) -> Any:
    """``value`` if it has the type of parameter ``name``, an int for a float parameter as a float.

    Raises:
        RecordError: the name is no parameter (``unknown planner parameter``), or the value is not
            of its type (``expected a number``, ``expected true or false``, ...). The message is
            the reason only; callers prefix what the user wrote.
    """
    if name in _SEARCH_DEFAULTS:
        default = _SEARCH_DEFAULTS[name]
    elif name in _MODEL_DEFAULTS:
        default = _MODEL_DEFAULTS[name]
    else:
        raise RecordError("unknown planner parameter")
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise RecordError("expected true or false")
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise RecordError("expected a whole number")
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise RecordError("expected a number")
        value = float(value)
    elif isinstance(default, str):
        if not isinstance(value, str):
            raise RecordError("expected a name")
    elif isinstance(default, tuple):
        if not isinstance(value, list) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            raise RecordError("expected a list of numbers, e.g. [0.3]")
    return value


def parse_overrides(texts: Sequence[str], flag: str = "--set") -> dict[str, Any]:
    """``NAME=VALUE`` texts (the command lines' repeated ``--set``), parsed and type-checked.

    Raises:
        RecordError: one line naming what the user wrote and why, e.g.
            ``--set cost_hold=abc: expected a number``.
    """
    out: dict[str, Any] = {}
    for text in texts:
        try:
            name, value = parse_override(text)
            out[name] = check_override(name, value)
        except RecordError as exc:
            raise RecordError(f"{flag} {text}: {exc}") from exc
    return out


def apply_overrides(doc: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of a record with parameters changed by name.

    A name is looked up among the search parameters (``iterations``, ``exploration``, ``seed``,
    ...) first, then among the model's (``cost_hold``, ``p_preferences``, ...).

    Raises:
        RecordError: an unknown name or a value of the wrong type (``NAME=VALUE: reason``).
    """
    out = json.loads(json.dumps(doc))
    for name, value in overrides.items():
        try:
            value = check_override(name, value)
        except RecordError as exc:
            raise RecordError(f"{name}={json.dumps(value)}: {exc}") from exc
        section = out["planner"] if name in _SEARCH_DEFAULTS else out["model"]["params"]
        section[name] = value
    return out
