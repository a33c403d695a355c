"""``python -m hrc_bridge`` is ``hrc-bridge``."""

from hrc_bridge.cli import main

raise SystemExit(main())
