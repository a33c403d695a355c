"""Virtual message modules: ``from hrc_bridge.msgs.std_msgs.msg import String``.

``hrc_bridge.msgs.<pkg>`` exists for every known message package, with submodules ``msg`` and
``srv`` whose attributes are generated on first access, so importing one type builds only that type,
and whose ``__all__`` lists every type (``from ... import *``). This package is only their namespace:
the modules are made by :mod:`hrc_bridge.msg.modules`, and the import finder of
:mod:`hrc_bridge.msg.compat` (registered when this package is imported) hands them out, and the
same modules under the top-level names rospy code uses.
"""

from __future__ import annotations

from hrc_bridge.msg import compat as _compat

_compat.register()
