"""``python -m wallchaos`` is the ``wallchaos`` command."""

import sys

from wallchaos.cli import main

sys.exit(main())
