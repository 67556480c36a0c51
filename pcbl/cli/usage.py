"""How the ``pcbl`` command ends: its exit codes, and the error for a mistake in how
it was called (shared by :mod:`pcbl.cli.commands` and :mod:`pcbl.cli.plots`)."""
from __future__ import annotations

OK, ERRORS, USAGE, INTERNAL = 0, 1, 2, 3


class UsageError(Exception):
    """A mistake in how ``pcbl`` was called (exit code 2)."""
