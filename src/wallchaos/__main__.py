"""``python -m wallchaos`` is the ``wallchaos`` command."""

import sys

from .cli import main

sys.exit(main())
