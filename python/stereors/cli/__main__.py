"""``python -m stereors.cli``: the same as the ``stereors`` command."""

import sys

from . import main

sys.exit(main())
