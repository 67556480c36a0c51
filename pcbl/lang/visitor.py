"""One way to walk the AST: dispatch on a node's class to a method named after it.

Every pass that treats each kind of node differently -- typing
(:mod:`pcbl.lang.typecheck`), constant evaluation (:mod:`pcbl.lang.consteval`), rule
checks (:mod:`pcbl.lang.behaviors`), the ``--emit afsm`` text (:mod:`pcbl.compile.afsm`)
and code generation (:mod:`pcbl.compile.codegen`) -- subclasses :class:`Visitor` and
writes ``_Binary(self, node, ...)`` for :class:`pcbl.lang.ast.Binary` and so on.  A
node kind without a method raises :class:`MissingHandler` at once (a compiler bug,
reported as an internal error), never a silent default; ``tests/test_architecture.py``
checks that every visitor handles every kind of expression and statement.
"""
from __future__ import annotations

from typing import Any, Callable, ClassVar


class MissingHandler(TypeError):
    """A visitor met a node kind it has no method for: a bug in the compiler."""


class Visitor:
    """Calls ``self._<NodeClass>(node, *args)`` for ``visit(node, *args)``."""

    _handlers: ClassVar[dict[type, Callable[..., Any]]]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls._handlers = {}            # per class: node class -> function, found once

    def visit(self, node: Any, *args: Any) -> Any:
        kind = type(node)
        function = self._handlers.get(kind)
        if function is None:
            function = getattr(type(self), "_" + kind.__name__, None)
            if function is None:
                raise MissingHandler(f"{type(self).__name__} has no handler for "
                                     f"{kind.__name__} nodes")
            self._handlers[kind] = function
        return function(self, node, *args)

    @classmethod
    def missing(cls, kinds: tuple[type, ...]) -> list[str]:
        """The names of the node classes in ``kinds`` this visitor has no method for."""
        return [k.__name__ for k in kinds if not callable(getattr(cls, "_" + k.__name__, None))]
