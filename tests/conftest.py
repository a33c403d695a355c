"""Suite-wide pytest setup.

- ``tests/`` is importable, for the shared helpers (``oracle``: Debian's ROS 1 as a test oracle).
- The project's own pytest plugins are enabled as a user would enable them: ``ros_graph`` (an isolated
  loopback graph per test) and ``session_regress`` (re-plan recorded session bags).
- Commands the tests start by name (``hrc-bridge``) come from the interpreter running the tests: its
  ``bin`` folder goes first on ``PATH``, so an ``hrc-bridge`` installed elsewhere is never used.
- Tests skipped because the machine is too loaded to judge their timing are counted apart in the
  summary line ("N skipped under load"), so a quiet run and a loaded one can be told apart.
"""

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
os.environ["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])

pytest_plugins = ["hrc_bridge.testing.graph", "hrc_bridge.testing.plugin"]

#: the words of a skip reason that mean "the machine is too loaded now" (tests/bag/bag_helpers.overloaded)
LOAD_SKIP = "machine overloaded"


def pytest_report_teststatus(report: pytest.TestReport, config: pytest.Config):
    """Report skips caused by load as their own category, "skipped under load"."""
    if report.skipped and isinstance(report.longrepr, tuple) and LOAD_SKIP in str(report.longrepr[2]):
        return "skipped under load", "s", ("SKIPPED (load)", {"yellow": True})
    return None
