"""Subsumption layers: run a controller with only its lower competences.

A PCBL controller is built layer by layer (``layer NAME { ... }``); the layers are
kept in include/declaration order in :attr:`pcbl.lang.model.LinkedProgram.layers`.
A layer may span files (each file adds to it with its own ``layer NAME { ... }``
block); it is one layer, placed where its first block appears, and cut as one.
:func:`upto` cuts a checked program down to the layers up to and including one of
them, so each level can be tested alone with the levels above it switched off, as
the dissertation does with Genghis II (section 3.7.2: "the performance of each level
can be easily tested simply by deactivating all levels above it")::

    import pcbl
    program = pcbl.load("controllers/genghis/genghis.pcbl")
    standing = program.upto("posture")     # balances only, no walking (pcbl.api.Program.upto)
    standing.bind(seed=3).run(100)

What is kept:

* every behavior instance of a kept layer;
* every wire (``connect``, ``inhibit``) between kept instances, to kept inputs or
  to motors, wherever it was declared;
* the top-level behaviors (outside any layer), except one all of whose wires
  touched dropped behaviors (it would only talk to nobody, e.g. an option switch of
  a dropped layer);
* constants, defs and shared registers (they cost nothing and may be read by
  the kept behaviors).

``pcbl run FILE --upto LAYER`` is this function on the command line.
"""
from __future__ import annotations

from dataclasses import replace

from pcbl.core.source import PCBLError, Span, error, nearest_name
from pcbl.lang.model import InputEnd, LinkedProgram


def names(linked: LinkedProgram) -> tuple[str, ...]:
    """The layer names, bottom layer first."""
    return tuple(linked.layers)


def upto(linked: LinkedProgram, layer: str) -> LinkedProgram:
    """``linked`` with only the layers up to and including ``layer``.  An unknown
    layer is a :class:`PCBLError` that names the layers there are."""
    order = list(linked.layers)
    if layer not in order:
        known = ", ".join(f"`{name}`" for name in order) or "none"
        near = nearest_name(layer, order)
        hint = (f"did you mean `{near}`? " if near else "") + f"layers (bottom first): {known}"
        raise PCBLError([error(Span(linked.path, 1, 1), f"unknown layer `{layer}`", hint)],
                        linked.sources)
    kept_layers = set(order[: order.index(layer) + 1])
    in_layers = {i.name for i in linked.instances
                 if i.layer is not None and i.layer in kept_layers}
    dropped = {i.name for i in linked.instances
               if i.layer is not None and i.layer not in kept_layers}

    def ends(channel) -> set[str]:
        out = {channel.source}
        if isinstance(channel.target, InputEnd):
            out.add(channel.target.instance)
        return out

    top = set()
    for inst in linked.instances:
        if inst.layer is not None:
            continue
        touching = [ends(c) - {inst.name} for c in linked.channels if inst.name in ends(c)]
        touching += [{i.instance, i.by_instance} - {inst.name} for i in linked.inhibitions
                     if inst.name in (i.instance, i.by_instance)]
        if touching and all(other & dropped for other in touching):
            continue                       # it only talked to dropped behaviors
        top.add(inst.name)
    keep = in_layers | top
    instances = tuple(i for i in linked.instances if i.name in keep)
    channels = tuple(c for c in linked.channels if ends(c) <= keep)
    inhibitions = tuple(i for i in linked.inhibitions
                        if i.instance in keep and i.by_instance in keep)
    return replace(linked, instances=instances, channels=channels, inhibitions=inhibitions,
                   layers=tuple(name for name in order if name in kept_layers))

