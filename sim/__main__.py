"""``python -m sim`` is the ``soar`` command (handy where console scripts are not on PATH)."""
import sys

from sim.cli import main

sys.exit(main())
