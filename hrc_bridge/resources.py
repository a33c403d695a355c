"""The data hrc_bridge ships: its launch files and its recorded example sessions.

Both are package data (``hrc_bridge.launch_scripts`` and ``hrc_bridge.bags``), found through
:mod:`importlib.resources`, so they are there after ``pip install .`` or a wheel as in a checkout
(where an editable install maps them to the top-level ``launch_scripts/`` and ``bags/``).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def launch_dir() -> Path:
    """The folder of the shipped launch files (``supportive.launch``, ``modular_furniture.launch``, ...)."""
    return Path(str(files("hrc_bridge.launch_scripts")))


def bags_dir() -> Path:
    """The folder of the shipped session bags (``session_A.bag``, ``session_B.bag``)."""
    return Path(str(files("hrc_bridge.bags")))
