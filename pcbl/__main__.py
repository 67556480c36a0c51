"""``python -m pcbl``: the same as the ``pcbl`` command."""
import sys

from pcbl.cli.commands import main

sys.exit(main())
