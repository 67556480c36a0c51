"""Frozen, value-equal dataclasses that are cheap to define and to make.

``@frozen`` makes what ``@dataclass(frozen=True)`` makes -- a dataclass (``fields``,
``replace``, ``is_dataclass`` and ``__match_args__`` work) whose fields cannot be
assigned or deleted (:class:`dataclasses.FrozenInstanceError`), equal by its compared
fields, hashable, with the same ``repr`` -- but two ways cheaper, which matters for the
AST (61 classes, made by the hundred thousand for a large learner):

- defining a class: ``dataclass`` compiles six methods per class from source (0.7 ms a
  class, 40 ms for the AST at every start); here only ``__init__`` is compiled, the
  other methods are the shared ones of :class:`FrozenBase`, which read the class's field
  names;
- making an instance: the ``__init__`` of a frozen dataclass sets each field through
  ``object.__setattr__``; this one stores the fields in the instance's ``__dict__``
  (a third less time for a node).

A class must not define ``__init__``, ``__eq__``, ``__hash__``, ``__repr__``,
``__setattr__`` or ``__delattr__`` itself, nor use ``default_factory``,
``init=False`` or ``__post_init__`` (it is refused).  The classes are not marked frozen
for ``dataclasses`` (``__dataclass_params__.frozen`` is false): a frozen dataclass
cannot inherit from one of them.
"""
from __future__ import annotations

import inspect
from dataclasses import MISSING, FrozenInstanceError, dataclass, fields
from operator import attrgetter

_OWN = ("__init__", "__eq__", "__hash__", "__repr__", "__setattr__", "__delattr__",
        "__post_init__")


class FrozenBase:
    """The methods every :func:`frozen` class shares."""

    __slots__ = ()
    _compared = staticmethod(lambda self: ())     # the compared fields' values, per class
    _shown: tuple[str, ...] = ()                  # the fields repr shows, per class

    def __setattr__(self, name, value):
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name):
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __eq__(self, other):
        if other.__class__ is self.__class__:
            return self._compared(self) == other._compared(other)
        return NotImplemented

    def __hash__(self):
        return hash(self._compared(self))

    def __repr__(self):
        shown = ", ".join(f"{n}={getattr(self, n)!r}" for n in self._shown)
        return f"{self.__class__.__qualname__}({shown})"


def frozen(cls: type) -> type:
    """The class as a frozen dataclass (see the module's docstring); it must derive
    from :class:`FrozenBase`."""
    if not issubclass(cls, FrozenBase) or any(name in cls.__dict__ for name in _OWN):
        raise TypeError(f"{cls.__name__}: a @frozen class derives from FrozenBase and "
                        f"defines none of {', '.join(_OWN)}")
    documented = bool(cls.__dict__.get("__doc__"))
    cls = dataclass(cls, init=False, repr=False, eq=False)
    params, stores, defaults = [], [], {}
    for f in fields(cls):
        if f.default_factory is not MISSING or not f.init:
            raise TypeError(f"{cls.__name__}.{f.name}: no default_factory or init=False here")
        if f.default is MISSING:
            params.append(f.name)
        else:
            defaults[f"_default_{f.name}"] = f.default
            params.append(f"{f.name}=_default_{f.name}")
        stores.append(f"    d[{f.name!r}] = {f.name}\n")
    source = f"def __init__(self, {', '.join(params)}):\n    d = self.__dict__\n" + "".join(stores)
    namespace: dict = {}
    exec(source, defaults, namespace)
    init = namespace["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__module__ = cls.__module__
    init.__annotations__ = {**{f.name: f.type for f in fields(cls)}, "return": None}
    cls.__init__ = init
    compared = tuple(f.name for f in fields(cls) if f.compare)
    cls._compared = staticmethod(attrgetter(*compared) if len(compared) > 1 else
                                 (lambda self, _get=attrgetter(compared[0]): (_get(self),))
                                 if compared else (lambda self: ()))
    cls._shown = tuple(f.name for f in fields(cls) if f.repr)
    if not documented:                 # as dataclass writes it: the class's signature
        cls.__doc__ = cls.__name__ + str(inspect.signature(cls)).replace(" -> None", "")
    return cls
