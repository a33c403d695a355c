"""Fixtures of tests/launch: build, in a temporary folder, catkin packages of the original system's shape.

The repository cannot ship the original's files, so these are written here: a
``human_robot_collaboration`` package (package.xml, ``launch/`` with the original's file names,
includes and node types, ``scripts/supportive.py`` and a Python module imported as catkin installs
it) and a message package. The launch files include ``$(find rosbridge_server)``,
``$(find svox_tts)`` and ``$(find ros_speech2text)`` as the original's do.
"""

from __future__ import annotations

import stat
import textwrap
from pathlib import Path

import pytest

PACKAGE_XML = """\
<package format="2">
  <name>{name}</name>
  <version>1.0.0</version>
  <description>test package of the original system's shape</description>
  <maintainer email="test@localhost">test</maintainer>
  <license>LGPLv2.1</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
"""

BAXTER_ARUCO = """\
<launch>
    <arg name="markerSize"      default= "0.05"/>
    <arg name="ref_frame"       default="/base"/>
    <arg name="arm"             default= "left"/>
    <node name="image_view_AR_$(arg arm)" pkg="image_view" type="image_view" respawn="false" output="log">
        <remap from="image" to="/baxter_aruco_$(arg arm)/result"/>
        <param name="autosize" value="true" />
    </node>
    <param name="baxter_aruco_$(arg arm)/image_is_rectified" value="True"/>
    <param name="baxter_aruco_$(arg arm)/marker_size"        value="$(arg markerSize)"/>
    <param name="baxter_aruco_$(arg arm)/reference_frame"    value="$(arg ref_frame)"/>
    <param name="baxter_aruco_$(arg arm)/camera_frame"       value="/$(arg arm)_hand_camera"/>
    <node pkg="aruco_ros" type="marker_publisher" name="baxter_aruco_$(arg arm)" respawn="true">
        <remap from="image" to="/cameras/$(arg arm)_hand_camera/image"/>
        <remap from="camera_info" to="/cameras/$(arg arm)_hand_camera/camera_info"/>
    </node>
</launch>
"""

BAXTER_DISPLAY = """\
<launch>
    <arg name="onscreen_duration"         default="8.0"/>
    <param name="baxter_display/onscreen_duration" value="$(arg onscreen_duration)"/>
    <param name="baxter_display/mic_icon_file" value="$(find human_robot_collaboration)/img/mic_icon.jpg"/>
    <node pkg="human_robot_collaboration" type="baxter_display"  name="baxter_display"  output="screen"/>
</launch>
"""

MODULAR_FURNITURE = """\
<launch>
    <include file="$(find human_robot_collaboration)/launch/baxter_aruco.launch">
        <arg name="arm" value= "left" />
    </include>
    <include file="$(find human_robot_collaboration)/launch/baxter_display.launch">
        <arg name="onscreen_duration" value = "16.0" />
    </include>
    <include file="$(find rosbridge_server)/launch/rosbridge_websocket.launch" />
    <node name="image_view_hsv" pkg="image_view" type="image_view" respawn="false" output="log">
        <remap from="image" to="/hsv_detector/image_result"/>
        <param name="autosize" value="true" />
    </node>
    <param name="hsv_detector/reference_frame" value="/base"/>
    <param name="hsv_detector/camera_frame"    value="/right_hand_camera"/>
    <param name="hsv_detector/area_threshold"  value="250"/>
    <node pkg="human_robot_collaboration" type="hsv_detector" name="hsv_detector" output="screen"
          respawn="true">
        <remap from="hsv_detector/image" to="/cameras/right_hand_camera/image"/>
        <remap from="hsv_detector/camera_info" to="/cameras/right_hand_camera/camera_info"/>
    </node>
    <rosparam param = "action_provider/objects_left">
        "table_top" : 200
        "leg_1"     : 150
        "leg_2"     : 151
        "leg_3"     : 152
        "leg_4"     : 153
    </rosparam>
    <rosparam param = "action_provider/objects_right">
        "screwdriver"  : 1
        "screws_box"   : 2
        "brackets_box" : 3
    </rosparam>
    <rosparam param = "hsv_detector/objects_db">
        "screwdriver" : { id: 1, size: [0.099, 0.030], HSV: { H: [160,  10], S: [ 70, 166], V: [10,  66] } }
        "screws_box"  : { id: 2, size: [0.111, 0.111], HSV: { H: [ 80, 130], S: [120, 216], V: [70, 146] } }
        "brackets_box": { id: 3, size: [0.111, 0.111], HSV: { H: [ 30, 100], S: [ 80, 246], V: [20,  96] } }
    </rosparam>
    <arg name="use_robot" default="true"/>
    <param name="action_provider/use_robot" value="$(arg use_robot)"/>
    <rosparam param="/print_level">0</rosparam>
    <node pkg="human_robot_collaboration" type="modular_action_provider" name="modular_action_provider"
          output="screen">
        <remap from="/markers/left"  to="/baxter_aruco_left/markers"/>
        <remap from="/markers/right" to="/hsv_detector/objects"/>
    </node>
    <include file="$(find svox_tts)/launch/svox_tts.launch" />
    <remap from="/speech_to_text/text" to="/svox_tts/speech_output"/>
    <include file="$(find ros_speech2text)/launch/ros_speech2text.launch"/>
</launch>
"""

FLATPACK = """\
<launch>
    <env name="ROSCONSOLE_CONFIG_FILE" value="$(find human_robot_collaboration)/rosconsole.conf"/>
    <include file="$(find human_robot_collaboration)/launch/baxter_aruco.launch" />
    <include file="$(find human_robot_collaboration)/launch/baxter_display.launch" />
    <include file="$(find rosbridge_server)/launch/rosbridge_websocket.launch"/>
    <include file="$(find svox_tts)/launch/svox_tts.launch" />
    <arg name="use_robot" default="true"/>
    <param name="action_provider/use_robot" value="$(arg use_robot)"/>
    <node pkg="human_robot_collaboration" type="flatpack_action_provider"
          name="flatpack_action_provider" output="screen"/>
</launch>
"""

TOWER = """\
<launch>
    <env name="ROSCONSOLE_CONFIG_FILE" value="$(find human_robot_collaboration)/rosconsole.conf"/>
    <include file="$(find human_robot_collaboration)/launch/baxter_aruco.launch" />
    <include file="$(find rosbridge_server)/launch/rosbridge_websocket.launch"/>
    <include file="$(find svox_tts)/launch/svox_tts.launch" />
    <arg name="internal_recovery" default="true"/>
    <param name="action_provider/internal_recovery" value="$(arg internal_recovery)"/>
    <node pkg="human_robot_collaboration" type="tower_action_provider"
          name="tower_action_provider" output="screen"/>
    <include file="$(find human_robot_collaboration)/launch/baxter_display.launch">
        <arg name="onscreen_duration" value = "20.0" />
    </include>
</launch>
"""

CHAIR = """\
<launch>
    <arg name="use_aruco" default="true"/>
    <arg name="use_tts" default="true"/>
    <arg name="use_stt" default="true"/>
    <arg name="use_rosbridge" default="true"/>
    <arg name="use_baxter_display" default="true"/>
    <group if="$(arg use_aruco)">
        <include file="$(find human_robot_collaboration)/launch/baxter_aruco.launch">
            <arg name="arm" value= "left" />
        </include>
        <include file="$(find human_robot_collaboration)/launch/baxter_aruco.launch">
            <arg name="arm" value="right" />
        </include>
    </group>
    <group if="$(arg use_baxter_display)">
        <include file="$(find human_robot_collaboration)/launch/baxter_display.launch"/>
    </group>
    <group if="$(arg use_rosbridge)">
        <include file="$(find rosbridge_server)/launch/rosbridge_websocket.launch"/>
    </group>
    <node pkg="human_robot_collaboration" type="chair_task_action_provider"
          name="chair_task_action_provider" output="screen">
        <remap from="/markers/left"  to="/baxter_aruco_left/markers"/>
        <remap from="/markers/right" to="/baxter_aruco_right/markers"/>
    </node>
    <group if="$(arg use_tts)">
        <include file="$(find svox_tts)/launch/svox_tts.launch" />
    </group>
    <group if="$(arg use_stt)">
        <include file="$(find ros_speech2text)/launch/ros_speech2text.launch" />
    </group>
</launch>
"""

# the catkin Python module of the package (the original's human_robot_collaboration.controller)
CONTROLLER = '''\
import rospy
from human_robot_collaboration_msgs.srv import DoAction, DoActionRequest
from svox_tts.srv import Speech, SpeechRequest


class BaseController(object):
    NODE_NAME = "experiment_controller"
    TTS_SERVICE = "/svox_tts/speech"
    ACTION_SERVICE_LEFT = "/action_provider/service_left"
    ACTION_SERVICE_RIGHT = "/action_provider/service_right"

    def __init__(self, timer_path=None):
        rospy.init_node(self.NODE_NAME, disable_signals=True)
        rospy.loginfo("Waiting for left service...")
        rospy.wait_for_service(self.ACTION_SERVICE_LEFT, timeout=60)
        self._action_left = rospy.ServiceProxy(self.ACTION_SERVICE_LEFT, DoAction)
        rospy.wait_for_service(self.ACTION_SERVICE_RIGHT, timeout=60)
        self._action_right = rospy.ServiceProxy(self.ACTION_SERVICE_RIGHT, DoAction)
        rospy.wait_for_service(self.TTS_SERVICE, timeout=60)
        self.speech = rospy.ServiceProxy(self.TTS_SERVICE, Speech)
        self.print_level = rospy.get_param("/print_level", 0)
        self.timer_path = timer_path

    def action_left(self, action, objects):
        return self._action_left(action, objects)

    def action_right(self, action, objects):
        return self._action_right(action, objects)

    def say(self, sentence):
        return self.speech(SpeechRequest.SAY, sentence, 0)
'''

SUPPORTIVE = '''\
#!/usr/bin/env python
"""Controller script of the original supportive.py's shape: arguments, params, services."""

from __future__ import print_function

import argparse
import json
import os
import sys

import rospy
from human_robot_collaboration_msgs.srv import DoActionRequest
from human_robot_collaboration.controller import BaseController

parser = argparse.ArgumentParser(description="Script to run users for the supportive experiment.")
parser.add_argument("path", help="path used for experiment")
parser.add_argument("user", help="user id, used for storing times")
args = parser.parse_args(rospy.myargv(sys.argv)[1:])


class POMCPController(BaseController):
    NODE_NAME = "supportive_controller"
    OBJECTS_LEFT = "action_provider/objects_left"
    OBJECTS_RIGHT = "action_provider/objects_right"

    def __init__(self, *a, **kw):
        super(POMCPController, self).__init__(*a, **kw)
        self.objects_left = rospy.get_param(self.OBJECTS_LEFT)
        self.objects_right = rospy.get_param(self.OBJECTS_RIGHT)
        print("Found {} on left and {} objects on right arm.".format(
            sorted(self.objects_left), sorted(self.objects_right)), flush=True)


controller = POMCPController(timer_path=os.path.join(args.path, "timer-{}.json".format(args.user)))
left = controller.action_left(DoActionRequest.LIST_ACTIONS, []).response
right = controller.action_right(DoActionRequest.LIST_ACTIONS, []).response
print("left actions:", left, flush=True)
print("right actions:", right, flush=True)
print("said:", controller.say("Let us build the table.").success, flush=True)
with open(controller.timer_path, "w") as f:
    json.dump({"left": left, "right": right, "node": rospy.get_name()}, f)
'''


def _write(path: Path, text: str, executable: bool = False) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text) if text.startswith("\n") else text)
    if executable:
        path.chmod(path.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return path


def build_workspace(root: Path) -> Path:
    """Write ``root/src/human_robot_collaboration`` (and a message package); returns ``root/src``."""
    src = root / "src"
    hrc = src / "human_robot_collaboration"
    _write(hrc / "package.xml", PACKAGE_XML.format(name="human_robot_collaboration"))
    _write(hrc / "rosconsole.conf", "log4j.logger.ros=INFO\n")
    for name, text in {
        "baxter_aruco.launch": BAXTER_ARUCO,
        "baxter_display.launch": BAXTER_DISPLAY,
        "modular_furniture.launch": MODULAR_FURNITURE,
        "flatpack_furniture.launch": FLATPACK,
        "tower_building.launch": TOWER,
        "chair_task.launch": CHAIR,
    }.items():
        _write(hrc / "launch" / name, text)
    _write(hrc / "human_robot_collaboration" / "__init__.py", "")
    _write(hrc / "human_robot_collaboration" / "controller.py", CONTROLLER)
    _write(hrc / "scripts" / "supportive.py", SUPPORTIVE, executable=True)
    setup = "from distutils.core import setup\nsetup(packages=['human_robot_collaboration'])\n"
    _write(hrc / "setup.py", setup)
    return src


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    """A catkin workspace's ``src`` with the original-shaped ``human_robot_collaboration``."""
    return build_workspace(tmp_path / "ws")


@pytest.fixture
def package_xml() -> str:
    """A ``package.xml`` template (``{name}``)."""
    return PACKAGE_XML
