"""Suite-wide pytest setup: make ``tests/`` importable for the shared helpers (``oracle``)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
