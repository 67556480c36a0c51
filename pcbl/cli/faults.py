"""How ``pcbl run`` and ``pcbl learn`` report run-time faults: each one once, on stderr,
gcc-style with its source line and the slice it stopped its instance in, when it
happens.  The same fault again (the same message at the same place: another instance
of a replicated behavior, another seed of a scenario) is counted instead of printed,
and the count is printed when the command ends.  The fault's ``t=... runtime error``
line stays in the trace and in :attr:`pcbl.api.Session.logs`."""
from __future__ import annotations

import sys
from typing import Callable

from pcbl.core.source import RuntimeFault, Source
from pcbl.core.values import printable

NAMED = 6
"""Most instances named in the count of a repeated fault."""


class FaultReport:
    """The ``on_fault`` of :class:`pcbl.api.Session` for the command line; ``before``
    runs before a fault is printed (it erases the progress line)."""

    def __init__(self, sources: dict[str, Source], before: Callable[[], None] = lambda: None):
        self.sources = sources
        self._before = before
        self._instances: dict[tuple[str, str], list[str]] = {}
        """The instances each (place, message) stopped, in order."""

    def __call__(self, fault: RuntimeFault, t: int) -> None:
        from pcbl.api import render_fault

        key = (str(fault.span), fault.message)
        if key in self._instances:
            self._instances[key].append(fault.instance)
            return
        self._instances[key] = [fault.instance]
        self._before()
        print(render_fault(fault, self.sources, t), file=sys.stderr)

    def finish(self) -> None:
        """The count of each fault that happened more than once."""
        for (place, message), instances in self._instances.items():
            if len(instances) > 1:
                names = list(dict.fromkeys(instances))
                shown = ", ".join(names[:NAMED]) + (f" and {len(names) - NAMED} more"
                                                    if len(names) > NAMED else "")
                print(f"{place}: note: the fault above ({printable(message)}) happened "
                      f"{len(instances)} times in all, in {shown}", file=sys.stderr)
