"""PCBL: a Brooks-style Behavior Language for robot controllers.

The embedding API (see ``docs/embedding.md``)::

    import pcbl
    program = pcbl.load("controllers/examples/cart_follow.pcbl")
    session = program.bind("cart")
    session.run(200)

The pipeline, one folder per phase (docs/architecture.md): :mod:`pcbl.lang` (parser,
checker: source to a linked program) -> :mod:`pcbl.compile` (machines, Python) ->
:mod:`pcbl.runtime` (slices); :mod:`pcbl.api` is the embedding API re-exported here,
:mod:`pcbl.cli` the ``pcbl`` command.
"""
from __future__ import annotations

__version__ = "0.1.0"

from pcbl.api import DECLARED, JsonlTracer, Program, Session, load, loads, register_robot  # noqa: E402
from pcbl.core.source import Diagnostic, PCBLError, RuntimeFault, Span  # noqa: E402
from pcbl.runtime.trace import ListTracer  # noqa: E402

__all__ = ["DECLARED", "Diagnostic", "JsonlTracer", "ListTracer", "PCBLError", "Program", "RuntimeFault",
           "Session", "Span", "__version__", "load", "loads", "register_robot"]
