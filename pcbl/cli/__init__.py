"""The ``pcbl`` command: argument parsing, output and exit codes (0 ok, 1 the
program or a check failed, 2 bad usage, 3 an internal error).

:mod:`~pcbl.cli.commands` holds the subcommands; :mod:`~pcbl.cli.learn` is
``pcbl learn``, :mod:`~pcbl.cli.lsp` is ``pcbl lsp`` (the language server),
:mod:`~pcbl.cli.plots` draws ``--plot``, :mod:`~pcbl.cli.usage` has the exit codes.  The top layer: it may use every other part of :mod:`pcbl`, and
nothing imports it.
"""
from pcbl.cli.commands import main

__all__ = ["main"]
