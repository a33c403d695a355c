"""Finding the system's real ``rospy`` without making hrc_bridge depend on ROS.

hrc_bridge imports ``rospy`` only here, and only when the bridge runs. Search order:

1. ``rospy`` already importable (a sourced ROS Noetic ``setup.bash`` puts it on ``PYTHONPATH``);
2. ``/opt/ros/$ROS_DISTRO/lib/python3/dist-packages``, then any other ``/opt/ros/*`` install;
3. Debian's ``/usr/lib/python3/dist-packages`` (``python3-rospy``).

A directory is *appended* to ``sys.path``, so the packages of this interpreter (zenoh, numpy, ...)
keep precedence over the system's copies. ``HRC_BRIDGE_ROSPY_PATH`` (directories separated by
``:``) replaces steps 2 and 3, for a ROS installed somewhere else.
"""

from __future__ import annotations

import glob
import os
import sys
from types import ModuleType

ENV_PATH = "HRC_BRIDGE_ROSPY_PATH"
DEBIAN_PATH = "/usr/lib/python3/dist-packages"

# modules a failed attempt may leave half-imported
_ROS_MODULES = ("rospy", "rosgraph", "genpy", "genmsg", "roslib", "rospkg", "std_msgs", "rosgraph_msgs")


class RospyUnavailable(RuntimeError):
    """No usable ``rospy``; the message says what to install."""


def candidate_paths() -> list[str]:
    """Directories searched for ``rospy`` after the interpreter's own path (see the module doc)."""
    override = os.environ.get(ENV_PATH)
    if override is not None:
        return [p for p in override.split(":") if p]
    paths = []
    distro = os.environ.get("ROS_DISTRO", "").strip()
    if distro:
        paths.append(f"/opt/ros/{distro}/lib/python3/dist-packages")
    paths.extend(sorted(glob.glob("/opt/ros/*/lib/python3/dist-packages")))
    paths.append(DEBIAN_PATH)
    seen: list[str] = []
    for p in paths:
        if p not in seen:
            seen.append(p)
    return seen


def _forget_ros_modules() -> None:
    for name in list(sys.modules):
        if name.split(".")[0] in _ROS_MODULES:
            del sys.modules[name]


def _real(module: ModuleType) -> ModuleType:
    """``module`` unless it is hrc_bridge's own facade (``hrc-bridge exec`` maps ``rospy`` to it)."""
    if "hrc_bridge" in (getattr(module, "__name__", "") + getattr(module, "__file__", "")):
        raise RospyUnavailable("'import rospy' gives hrc_bridge's own rospy here (under hrc-bridge exec?): "
                               "run hrc-bridge ros1-bridge directly")
    return module


def import_rospy() -> ModuleType:
    """Import and return the real ``rospy`` (``RospyUnavailable`` naming what is missing)."""
    override = os.environ.get(ENV_PATH) is not None
    if not override:
        try:
            import rospy

            return _real(rospy)
        except ImportError:
            _forget_ros_modules()
    errors = []
    for path in candidate_paths():
        if not os.path.isdir(os.path.join(path, "rospy")):
            continue
        added = path not in sys.path
        if added:
            sys.path.append(path)
        try:
            import rospy

            return _real(rospy)
        except RospyUnavailable:
            raise
        except Exception as exc:  # a broken install: try the next one, report all if none works
            errors.append(f"{path}: {exc}")
            _forget_ros_modules()
            if added:
                sys.path.remove(path)
    searched = ", ".join(candidate_paths()) or "(none)"
    where = f"{ENV_PATH}={searched}" if override else f"the Python path and {searched}"
    detail = f" ({'; '.join(errors)})" if errors else ""
    raise RospyUnavailable(
        f"no ROS 1 rospy found (searched {where}){detail}: "
        "install python3-rospy (Debian) or source a ROS Noetic setup.bash")
