"""The Baxter robot model: the real URDF and meshes of ``example-robot-data``, loaded into pybullet.

``example-robot-data`` 6.0.0 ships the complete Baxter (both arms, head, electric grippers with
prismatic fingers, every DAE mesh). Its URDF names meshes as
``package://example-robot-data/robots/baxter_description/...``; pybullet cannot resolve that package
name, so we write a copy of the URDF with those URIs rewritten to absolute paths into a per-user cache
directory and load that. The original text (``package://`` URIs kept) is what
:func:`robot_description` returns, for the ``/robot_description`` parameter.

The physics world never renders the robot (the hand cameras see only the table and the objects, see
``world.py``), so the model is loaded without its visual meshes by default: the load is many times
cheaper (figures in ``docs/decisions.md``) and nothing is lost in the images.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pybullet as p

from hrc_bridge.errors import HrcBridgeError

ARMS = ("left", "right")
JOINT_SUFFIXES = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
_PACKAGE_PREFIX = "package://example-robot-data/robots/baxter_description/"


class ModelError(HrcBridgeError, RuntimeError):
    """The Baxter model cannot be found or loaded."""


def description_dir() -> Path:
    """The ``baxter_description`` folder of the installed ``example-robot-data`` distribution."""
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelError(
            "the 'example-robot-data' package is not installed (pip install example-robot-data)"
        ) from exc
    for entry in files:
        if str(entry).endswith("baxter_description/urdf/baxter.urdf"):
            return Path(str(entry.locate())).parent.parent
    raise ModelError("example-robot-data has no baxter_description/urdf/baxter.urdf")


def robot_description() -> str:
    """The original URDF text (``package://`` mesh URIs), as ROS puts it in ``/robot_description``."""
    return (description_dir() / "urdf" / "baxter.urdf").read_text()


def resolved_urdf_path() -> Path:
    """A cached copy of the URDF whose mesh URIs are absolute paths pybullet can open."""
    root = description_dir()
    text = robot_description().replace(_PACKAGE_PREFIX, f"{root}/")
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    cache = Path(tempfile.gettempdir()) / f"hrc_bridge-{os.getuid()}"
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"baxter-{digest}.urdf"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        tmp.replace(path)  # atomic: parallel processes never read a half-written file
    return path


@dataclass
class BaxterModel:
    """A Baxter loaded in one pybullet client, with its joints and links by name."""

    client: int
    body: int
    joints: dict[str, int] = field(default_factory=dict)  # joint name -> index
    links: dict[str, int] = field(default_factory=dict)  # child link name -> index
    lower: dict[str, float] = field(default_factory=dict)
    upper: dict[str, float] = field(default_factory=dict)
    movable: list[str] = field(default_factory=list)  # pybullet's IK order (all non-fixed joints)

    def arm_joints(self, arm: str) -> list[str]:
        """The 7 joint names of an arm in Baxter's order (s0, s1, e0, e1, w0, w1, w2)."""
        return [f"{arm}_{suffix}" for suffix in JOINT_SUFFIXES]

    def finger_joints(self, arm: str) -> list[str]:
        """The two prismatic finger joints of an arm's electric gripper."""
        prefix = arm[0]
        return [f"{prefix}_gripper_l_finger_joint", f"{prefix}_gripper_r_finger_joint"]

    def positions(self, names: list[str]) -> list[float]:
        """Current joint positions of the named joints."""
        states = p.getJointStates(self.body, [self.joints[n] for n in names], physicsClientId=self.client)
        return [s[0] for s in states]

    def velocities(self, names: list[str]) -> list[float]:
        """Current joint velocities of the named joints."""
        states = p.getJointStates(self.body, [self.joints[n] for n in names], physicsClientId=self.client)
        return [s[1] for s in states]

    def efforts(self, names: list[str]) -> list[float]:
        """Applied motor torques/forces of the named joints (last step)."""
        states = p.getJointStates(self.body, [self.joints[n] for n in names], physicsClientId=self.client)
        return [s[3] for s in states]

    def link_pose(self, link: str) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """World position and quaternion (x, y, z, w) of a link frame (the URDF frame, not the CoM)."""
        state = p.getLinkState(
            self.body, self.links[link], computeForwardKinematics=True, physicsClientId=self.client
        )
        return tuple(state[4]), tuple(state[5])

    def link_velocity(self, link: str) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Linear and angular velocity of a link's CoM."""
        state = p.getLinkState(
            self.body, self.links[link], computeLinkVelocity=True, physicsClientId=self.client
        )
        return tuple(state[6]), tuple(state[7])


def load(client: int, *, visuals: bool = False) -> BaxterModel:
    """Load Baxter at the world origin (the ``/base`` frame) with a fixed base into ``client``."""
    flags = 0 if visuals else getattr(p, "URDF_IGNORE_VISUAL_SHAPES", 0)
    try:
        body = p.loadURDF(str(resolved_urdf_path()), useFixedBase=True, flags=flags, physicsClientId=client)
    except p.error as exc:
        raise ModelError(f"pybullet cannot load the Baxter URDF: {exc}") from exc
    model = BaxterModel(client=client, body=body)
    for index in range(p.getNumJoints(body, physicsClientId=client)):
        info = p.getJointInfo(body, index, physicsClientId=client)
        name, link = info[1].decode(), info[12].decode()
        model.joints[name] = index
        model.links[link] = index
        if info[2] != p.JOINT_FIXED:
            model.movable.append(name)
            model.lower[name], model.upper[name] = float(info[8]), float(info[9])
    # the original's TRAC-IK solver uses custom s1 limits [-1.35, 1.0] rad (its C++ robot interface)
    for arm in ARMS:
        model.lower[f"{arm}_s1"], model.upper[f"{arm}_s1"] = -1.35, 1.0
    return model
