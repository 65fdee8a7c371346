"""``python -m jaxentry.cli``: the ``jaxentry`` command."""

import sys

from ._main import main

sys.exit(main())
