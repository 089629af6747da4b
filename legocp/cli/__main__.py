"""``python -m legocp.cli``: the ``legocp`` command."""

import sys

from . import main

sys.exit(main())
