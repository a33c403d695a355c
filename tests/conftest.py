"""Suite-wide pytest setup.

- ``tests/`` is importable, for the shared helpers (``oracle``: Debian's ROS 1 as a test oracle).
- The project's own pytest plugins are enabled as a user would enable them: ``ros_graph`` (an isolated
  loopback graph per test) and ``session_regress`` (re-plan recorded session bags).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

pytest_plugins = ["hrc_bridge.testing.graph", "hrc_bridge.testing.plugin"]
