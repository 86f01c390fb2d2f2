"""``python -m soar``: the ``soar`` command line."""
import sys

from soar.cli import main

sys.exit(main())
