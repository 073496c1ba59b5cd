import sys

from wallchaos.cli import main

sys.exit(main())
