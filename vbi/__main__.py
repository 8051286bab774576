"""``python -m vbi``: the command-line interface (:mod:`vbi.cli`)."""
import sys

from .cli import main

sys.exit(main())
