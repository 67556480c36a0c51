"""The compiler: a linked program to augmented finite state machines, then to Python.

:mod:`~pcbl.compile.afsm` lowers every rule to a machine (one state per ``wait``) and
every wire to channel tables, and prints them (``--emit afsm``);
:mod:`~pcbl.compile.codegen` generates one Python function per behavior instance from
the machines, never from user text (``--emit python``).

May use: :mod:`pcbl.lang` (the AST and the LinkedProgram), :mod:`pcbl.core` and
:mod:`pcbl.learning`'s block objects for the learner dump; never the checker's driver,
the parser, the runtime or anything above.
"""
