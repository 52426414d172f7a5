"""``python -m sdconsensus.cli``: the command line, as the console script runs it."""

import sys

from sdconsensus.cli import main

sys.exit(main())
