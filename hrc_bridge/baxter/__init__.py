"""The robot side: a pybullet Baxter in the modular-furniture scene, its action provider and the human.

Modules, one job each:

- ``model``: the Baxter URDF and meshes of ``example-robot-data``, loaded into pybullet;
- ``world``: tables, pools, the task's objects (ArUco-marked table top and legs, HSV-coloured
  screwdriver and boxes), the human's hand, the hand-camera renderer and the simulated clock;
- ``arm``: IK and the original's motion primitives (``goToPose``, ``homePoseStrict``, ``moveArm``...);
- ``gripper``: the left vacuum gripper and the right electric gripper;
- ``perception``: the vision library run in-process on the rendered hand-camera images;
- ``actions``: ``Robot`` and the per-arm ``ArmController`` (the original ArmCtrl behaviour);
- ``robot_node`` / ``action_provider``: the robot process (``hrc-bridge action-provider``);
- ``tts``, ``display``: the ``svox_tts`` service and Baxter's head display;
- ``builder``: the simulated human (``hrc-bridge builder``).

Only ``robot_node``, ``action_provider`` and ``builder`` use the transport.
"""
