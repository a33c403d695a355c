"""The ros* command-line tools on hrc_bridge, one module each as in ROS 1.

``rostopic`` (``hrc-bridge topic``), ``rosservice`` (``service``), ``rosparam`` (``param``),
``rosnode`` (``node``) and ``rosmsg`` (``msg``/``srv``), with the plumbing they share in ``base`` and
the YAML-ish message text of echo, pub and call in ``message_text``. Each takes its own ``argv``; every
error is one line on stderr (``hrc-bridge <tool>: ...``) with exit code 1, usage errors exit 2.
"""
