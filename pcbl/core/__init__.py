"""The core: what every phase shares, and nothing that knows a phase.

Source text, spans and diagnostics (``path:line:col: error: ...``, caret, hint),
:class:`~pcbl.core.source.PCBLError` and :class:`~pcbl.core.source.RuntimeFault`
(:mod:`~pcbl.core.source`); run-time values and how they print (:mod:`~pcbl.core.values`);
every resource limit (:mod:`~pcbl.core.limits`); the built-in function library that
the checker types, the constant evaluator runs and generated code calls
(:mod:`~pcbl.core.builtins`); where the shipped grammar and controllers are
(:mod:`~pcbl.core.resources`); empty matplotlib figures for the layers that plot
(:mod:`~pcbl.core.figures`); frozen dataclasses cheap to define and make, for spans and
the AST (:mod:`~pcbl.core.frozen`).

May use: the standard library and :mod:`sim2d.robot` (the robot interface); no
other part of :mod:`pcbl`, no numpy (import-linter contracts in pyproject.toml).
"""
