"""The language: from PCBL text to a checked, linked program.

The parser (:mod:`~pcbl.lang.parser`, with :mod:`~pcbl.lang.parse_tree`,
:mod:`~pcbl.lang.parse_messages`, the precomputed LALR tables of
:mod:`~pcbl.lang.grammar_tables` and the learner rule-line shortcut of
:mod:`~pcbl.lang.rule_lines`: the only modules that import lark) makes the AST
(:mod:`~pcbl.lang.ast`, dumped by :mod:`~pcbl.lang.astdump`); the checker
(:mod:`~pcbl.lang.checker`) merges includes (:mod:`~pcbl.lang.loader`), evaluates
constants (:mod:`~pcbl.lang.consteval`), types expressions (the type checker,
:mod:`~pcbl.lang.typecheck`), checks behavior members and statements
(:mod:`~pcbl.lang.behaviors`), lowers learner blocks to behaviors
(:mod:`~pcbl.lang.learner_lowering`, :mod:`~pcbl.lang.learner_spec`) and expands
replication and wires (:mod:`~pcbl.lang.wiring`) into the
:class:`~pcbl.lang.model.LinkedProgram` that the compiler trusts;
:mod:`~pcbl.lang.layers` cuts one to its lower layers (``--upto``); :mod:`~pcbl.lang.ide`
answers an editor's questions about a program (``pcbl lsp``).  Passes share
:mod:`~pcbl.lang.visitor` (node dispatch) and :mod:`~pcbl.lang.pass_helpers`.

May use: :mod:`pcbl.core` and :mod:`sim2d`'s robot interface and registry (robot
specs); never the compiler, the runtime, learning (numpy), experiments or the CLI.
"""
