"""``python -m uavplan``: the same as the ``uavplan`` console script."""

import sys

from uavplan.cli import main

sys.exit(main())
