"""Recorded supportive sessions: the recording format, regression and replay.

* :mod:`~hrc_bridge.session.recording` - the session's topic and service names (written once),
  the config the controller latches, reading a session bag back;
* :mod:`~hrc_bridge.session.regress` - re-plan a recorded session offline (``hrc-bridge regress``);
* :mod:`~hrc_bridge.session.replay_peer` - serve a recorded robot and human to a live planner
  (``hrc-bridge replay-peer``);
* :mod:`~hrc_bridge.session.cli` - their command lines.
"""
