"""Write a bag as a real Baxter's ROS 1 system records it: ``python baxter_bag.py OUT.bag``.

Ten seconds of the left hand camera looking at the table top's ArUco marker (id 200) at 5 Hz:
``/cameras/left_hand_camera/image`` (rgb8 640x400, rendered by pybullet through the simulation's
camera model), its ``camera_info``, and ``/tf`` (base -> left_hand_camera), stamped in 2017 as the
original experiment's bags are, with no ``/clock`` (a real robot runs on wall time; ``bag play
--clock`` publishes the clock from the bag's stamps).
"""

from __future__ import annotations

import sys

from hrc_bridge.bag import Bag
from hrc_bridge.msg import Time
from hrc_bridge.vision import messages
from hrc_bridge.vision.camera import baxter_hand_camera
from hrc_bridge.vision.sim import Scene, camera_pose

START = 1_500_000_000  # 2017-07-14, seconds
RATE_HZ, SECONDS = 5, 10


def main(out: str) -> None:
    camera = baxter_hand_camera("left")
    with Scene() as scene:
        truth = scene.add_marker(200, [0.7, 0.15, -0.05], yaw_deg=30)
        T = camera_pose(truth[:3, 3], 0.3, 15, 40, 10)
        image = scene.render(T)
    with Bag(out, "w") as bag:
        for i in range(RATE_HZ * SECONDS):
            ns = START * 10**9 + i * 10**9 // RATE_HZ
            stamp = Time(ns // 10**9, ns % 10**9)
            tf = messages.transform_stamped(T, "base", "left_hand_camera", stamp)
            bag.write("/tf", messages.tf_message([tf]), stamp)
            bag.write("/cameras/left_hand_camera/camera_info",
                      messages.camera_info_message(camera, stamp, "/left_hand_camera"), stamp)
            bag.write("/cameras/left_hand_camera/image",
                      messages.array_to_image(image, "rgb8", stamp, "/left_hand_camera"), stamp)


if __name__ == "__main__":
    main(sys.argv[1])
