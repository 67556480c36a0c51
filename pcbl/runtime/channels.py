"""Message delivery: channel tables, priorities, suppression, inhibition, combine.

docs/language.md section 7, step 2: messages sent during slice t-1 are delivered in slice t.  At
each input only the messages of the highest-priority connections present survive;
several survivors are merged by the input's combine mode (``last``: the connection
declared last wins).  A ``suppress for N`` connection that delivers in slice s blocks
lower-priority connections to that input in s .. s+N-1, even while it is silent.
``inhibit X by Y for N`` drops every message X sends in s .. s+N-1 for each slice s in
which Y sent.  Step 4: motor connections are arbitrated the same way, in the slice of
the send.

Delivery is event driven: only outputs that sent are looked at.  An input fed by one
connection only (the common case) is written directly; the others collect their
arrivals and are arbitrated.  :class:`TracedRouter` does the same work and also
records every message for the trace; the runtime picks one of the two once.

Messages that their input's ``combine`` cannot merge (a str and an int to ``sum``,
maps to ``min``), or whose merge is over the run-time value limits, are a fault of the
receiving instance, located at the input's declaration, never of the whole run: the
router lists them in :attr:`Router.faults` (nothing is delivered to that input in that
slice) and the runtime stops those instances.
"""
from __future__ import annotations

import operator
from dataclasses import dataclass, field
from functools import reduce
from itertools import chain

from pcbl.compile.operations import sized
from pcbl.core.limits import MAX_VALUE_LENGTH
from pcbl.core.source import Span
from pcbl.core.values import ValueTooLarge, type_name
from pcbl.lang.model import InputEnd
from pcbl.runtime.trace import trace_value

#: Marks an empty slot of the send buffer.
NOTHING = object()

NEVER = -(1 << 60)
"""Slice number of "long ago" for suppression and inhibition clocks."""


def _sum(values):
    """Numbers and vectors added; strings and lists joined, their length checked before
    they are built (adding thousands of long lists one by one is quadratic)."""
    cls = values[0].__class__
    if cls in (str, tuple) and all(v.__class__ is cls for v in values):
        total = sum(map(len, values))
        if total > MAX_VALUE_LENGTH:
            raise ValueTooLarge(f"a {type_name(values[0])} of {total} elements is longer than "
                                f"{MAX_VALUE_LENGTH}")
        return "".join(values) if cls is str else tuple(chain.from_iterable(values))
    return reduce(operator.add, values)


#: Combine modes (docs/language.md section 7) over survivors in declaration order.
COMBINE = {
    "last": lambda values: values[-1],
    "sum": _sum,
    "min": min,
    "max": max,
    "any": lambda values: any(values),
    "all": lambda values: all(values),
}


@dataclass(eq=False)
class Link:
    """One channel as the router sees it."""

    number: int
    table: int
    priority: int
    suppress: int
    source: str
    """``Inst.output`` (for traces)."""
    blockers: tuple = ()
    """Suppressing links of the same table with a higher priority."""
    delivered: int = NEVER
    """Last slice this link delivered (suppression clock)."""
    owner: "Table | None" = None
    arrivals: list | None = None
    """The owner table's arrivals of this slice (shared by its links)."""
    entry: dict | None = None
    """What every trace record of this link's messages begins with (TracedRouter)."""


@dataclass(eq=False)
class Table:
    """One input (``state`` list and slots) or motor (``key``)."""

    index: int
    target: str
    combine: str
    links: tuple
    state: list | None = None
    value_slot: int = -1
    stamp_slot: int = -1
    key: str | None = None
    instance: str = ""
    """The receiving instance of an input."""
    span: Span | None = None
    """The input's declaration."""
    arrivals: list = field(default_factory=list)
    """Messages arrived in this slice, collected before arbitration."""


class Router:
    """Routes the messages of one slice to inputs (next slice) and motors (this slice)."""

    def __init__(self, compiled, states: list[list]):
        self.tables: list[Table] = []
        self.by_input: dict[tuple[str, str], Table] = {}
        self.faults: list[tuple[str, Span | None, Exception, str]] = []
        """(instance, span, exception, what the message begins with) of each fault found
        since the runtime last took them."""
        self._inputs = {(inst.name, p.name): p.span for inst in compiled.afsm.instances
                        for p in inst.inputs}
        n = len(compiled.outputs)
        out_index = {o: k for k, o in enumerate(compiled.outputs)}
        layouts = {lay.name: (lay, states[i]) for i, lay in enumerate(compiled.layouts)}
        self.fast = [[] for _ in range(n)]
        self.slow = [[] for _ in range(n)]
        self.motor = [[] for _ in range(n)]
        for t in compiled.afsm.tables:
            self._add_table(t, layouts, out_index)
        self.fast = [tuple(x) for x in self.fast]
        self.slow = [tuple(x) for x in self.slow]
        self.motor = [tuple(x) for x in self.motor]
        self.has_motors = any(self.motor)
        self.inhibited_by: list = [None] * n
        self.inhibitor = [False] * n
        for inh in compiled.afsm.inhibitions:
            x = out_index[(inh.instance, inh.output)]
            y = out_index[(inh.by_instance, inh.by_output)]
            self.inhibited_by[x] = (self.inhibited_by[x] or ()) + ((y, inh.duration),)
            self.inhibitor[y] = True
        self.any_inhibition = any(self.inhibitor)
        self.last_sent = [NEVER] * n

    def _add_table(self, t, layouts, out_index) -> None:
        table = Table(len(self.tables), t.target, t.combine, ())
        if isinstance(t.end, InputEnd):
            lay, state = layouts[t.end.instance]
            table.state = state
            table.value_slot, table.stamp_slot = lay.inputs[t.end.port]
            table.instance, table.span = t.end.instance, self._inputs.get((t.end.instance,
                                                                           t.end.port))
            self.by_input[(t.end.instance, t.end.port)] = table
        else:
            table.key = t.end.key
        links = [Link(c.number, table.index, c.priority, c.suppress, f"{c.source}.{c.output}")
                 for c in t.channels]
        for link in links:
            link.blockers = tuple(b for b in links if b.suppress and b.priority > link.priority)
        table.links = tuple(links)
        for link in links:
            link.owner, link.arrivals = table, table.arrivals
        self.tables.append(table)
        for c, link in zip(t.channels, links):
            k = out_index[(c.source, c.output)]
            if table.key is not None:
                self.motor[k].append(link)
            elif len(links) == 1:
                self.fast[k].append((table.state, table.value_slot, table.stamp_slot))
            else:
                self.slow[k].append(link)

    # -- end of slice t ------------------------------------------------------
    def collect(self, sent: list, values: list, t: int) -> list:
        """The messages of slice t: ``(output, value)`` once per output that sent (the
        last value sent wins), inhibited ones dropped.  Empties the send buffer."""
        msgs = _take_sends(sent, values)
        if self.any_inhibition:
            msgs = self._inhibit(msgs, t)
        return msgs

    def _inhibit(self, msgs: list, t: int) -> list:
        """Drops the messages of slice t whose output is inhibited: Y sent in some
        slice s with t - N < s <= t (Y's sends of t itself included).  The test is
        written out here, on the untraced path, and in :meth:`_inhibiting`."""
        last, inhibitor, by = self.last_sent, self.inhibitor, self.inhibited_by
        for k, _ in msgs:
            if inhibitor[k]:
                last[k] = t
        kept = []
        for m in msgs:
            rules = by[m[0]]
            if rules is not None:
                for y, duration in rules:
                    if t - last[y] < duration:
                        break
                else:
                    kept.append(m)
            else:
                kept.append(m)
        return kept

    def _inhibiting(self, rules: tuple, t: int):
        """The ``(y, duration)`` of the first rule that drops a send of slice t (as in
        :meth:`_inhibit`), or None."""
        last = self.last_sent
        for rule in rules:
            if t - last[rule[0]] < rule[1]:
                return rule
        return None

    def motors(self, msgs: list, t: int) -> dict:
        """The motor commands of slice t (docs/language.md section 7, step 4)."""
        motor, touched = self.motor, []
        for k, v in msgs:
            for link in motor[k]:
                arrived = link.arrivals
                if not arrived:
                    touched.append(link.owner)
                arrived.append((link, v))
        commands = {}
        for table in sorted(touched, key=_table_index):
            value = self._settle(table, t)
            if value is not NOTHING:
                commands[table.key] = value
        return commands

    # -- start of slice t ----------------------------------------------------
    def deliver(self, msgs: list, injects: list, t: int) -> None:
        """Deliver the messages of slice t-1 and the injections, in slice t."""
        fast, slow = self.fast, self.slow
        touched = None
        for k, v in msgs:
            for state, vs, rs in fast[k]:
                state[vs] = v
                state[rs] = t
            for link in slow[k]:
                arrived = link.arrivals
                if not arrived:
                    if touched is None:
                        touched = []
                    touched.append(link.owner)
                arrived.append((link, v))
        if touched:
            if injects:  # an injection outranks every wire: those arrivals lose
                for table, _ in injects:
                    table.arrivals.clear()
            for table in touched:
                if not table.arrivals:
                    continue
                value = self._settle(table, t)
                if value is not NOTHING:
                    table.state[table.value_slot] = value
                    table.state[table.stamp_slot] = t
        for table, value in injects:
            table.state[table.value_slot] = value
            table.state[table.stamp_slot] = t
        injects.clear()

    def _settle(self, table: "Table", t: int):
        """The value delivered to ``table`` in slice t from the arrivals collected in
        it (then cleared); a lone, unblockable arrival skips arbitration."""
        arrived = table.arrivals
        if len(arrived) == 1:
            link, value = arrived[0]
            for b in link.blockers:
                if b.delivered + b.suppress > t:
                    value = NOTHING
                    break
            else:
                if link.suppress:
                    link.delivered = t
        else:
            value = self.arbitrate(table, arrived, t)[0]
        arrived.clear()
        return value

    def arbitrate(self, table: Table, arrived: list, t: int):
        """(merged value or NOTHING, surviving links) of the messages arriving at one
        input or motor in slice t; updates the suppression clocks of surviving links.
        Survivors that cannot be merged are a fault of the receiver (NOTHING, ())."""
        open_ = [(link, v) for link, v in arrived
                 if not any(b.delivered + b.suppress > t for b in link.blockers)]
        if not open_:
            return NOTHING, ()
        top = max(link.priority for link, _ in open_)
        survivors = sorted(((link, v) for link, v in open_ if link.priority == top),
                           key=lambda lv: lv[0].number)
        for link, _ in survivors:
            if link.suppress:
                link.delivered = t
        if len(survivors) == 1:
            return survivors[0][1], (survivors[0][0],)
        value = self._combine(table, [v for _, v in survivors])
        if value is NOTHING:
            return NOTHING, ()
        return value, tuple(link for link, _ in survivors)

    def _combine(self, table: Table, values: list):
        """The survivors' ``values`` merged by the input's combine mode, or NOTHING when
        they cannot be: a fault of the receiver, listed in :attr:`faults`."""
        try:
            return sized(COMBINE[table.combine](values))
        except Exception as exc:  # the runtime tells a PCBL bug from the program's fault
            self.faults.append((table.instance, table.span, _combine_problem(values, exc),
                                f"combine {table.combine} at input {table.target}"))
            return NOTHING


def _table_index(table: "Table") -> int:
    return table.index


def _combine_problem(values: list, exc: Exception) -> Exception:
    """The exception to report for survivors that a combine mode could not merge: a
    TypeError (Python's words) becomes one naming the PCBL types."""
    if exc.__class__ is not TypeError:
        return exc
    kinds = list(dict.fromkeys(type_name(v) for v in values))
    what = " and ".join(kinds) if len(kinds) > 1 else f"{kinds[0]} values"
    return TypeError(f"cannot merge {what}")


def _take_sends(sent: list, values: list) -> list:
    """``(output, value)`` once per output that sent this slice; empties the buffers."""
    msgs = []
    for k in sent:
        v = values[k]
        if v is not NOTHING:
            values[k] = NOTHING
            msgs.append((k, v))
    sent.clear()
    return msgs


class TracedRouter(Router):
    """A :class:`Router` that also records every message for the trace (docs/trace.md):
    each arrival at an input and each message to a motor, with its wire, whether it
    won and, when it lost, why: ``priority`` (a higher-priority wire delivered),
    ``suppressed`` (a suppressing wire's window), ``inhibited`` (the sender's output was
    inhibited when it sent), ``combined`` (``combine last`` kept a later wire's value),
    ``injected`` (a host injection outranks every wire) or ``fault`` (the survivors
    could not be merged).  It delivers exactly what :class:`Router` delivers."""

    def __init__(self, compiled, states):
        super().__init__(compiled, states)
        spans = {c.number: c.span for t in compiled.afsm.tables for c in t.channels}
        index = {f"{inst}.{out}": k for k, (inst, out) in enumerate(compiled.outputs)}
        self.output_names = list(index)
        self.inputs = [[] for _ in index]
        """Every link to an input of each output, lone ones too: each is recorded."""
        self.lone = [[] for _ in index]
        """``(state, value slot, stamp slot, link)`` of the inputs each output is the
        only wire of: delivered at once unless something else happens in the slice."""
        for table in self.tables:
            for link in table.links:
                link.entry = {"at": _at(spans.get(link.number)), "from": link.source,
                              "priority": link.priority, "to": table.target,
                              "wire": link.number}
                if table.state is not None:
                    k = index[link.source]
                    self.inputs[k].append(link)
                    if len(table.links) == 1:
                        self.lone[k].append((table.state, table.value_slot,
                                             table.stamp_slot, link))
        self.inputs = [tuple(links) for links in self.inputs]
        self.shared_inputs = [tuple(x for x in links if len(x.owner.links) > 1)
                              for links in self.inputs]
        self.lone = [tuple(x) for x in self.lone]
        self.carried: list = []
        """Arrivals ``(link, value, json, reason)`` inhibited at the send in slice t:
        recorded as lost arrivals at their inputs in slice t+1."""
        self.dropped: list = []
        """The same for motors, recorded in slice t itself."""
        self.entries: list = []

    def collect(self, sent, values, t):
        msgs = _take_sends(sent, values)
        if not self.any_inhibition:
            return msgs
        last, by = self.last_sent, self.inhibited_by
        for k, _ in msgs:
            if self.inhibitor[k]:
                last[k] = t
        kept = []
        for k, v in msgs:
            rule = by[k] and self._inhibiting(by[k], t)
            if not rule:
                kept.append((k, v))
                continue
            y, duration = rule
            lost = (trace_value(v), {"reason": "inhibited", "by": self.output_names[y],
                                     "since": last[y], "until": last[y] + duration - 1})
            self.carried += [(link, v, *lost) for link in self.inputs[k]]
            self.dropped += [(link, v, *lost) for link in self.motor[k]]
        return kept

    def deliver(self, msgs, injects, t):
        if injects:
            self._deliver_all(msgs, injects, t)
            return
        entries = self.entries
        for k, v in msgs:        # a lone wire delivers at once (it has no rival)
            for state, value_slot, stamp_slot, link in self.lone[k]:
                state[value_slot] = v
                state[stamp_slot] = t
                entries.append(_won(link, trace_value(v)))
        lost = []
        for arrival in self.carried:
            if len(arrival[0].owner.links) == 1:
                entries.append(_entry(arrival[0], arrival[2], arrival[3]))
            else:
                lost.append(arrival)
        self.carried = []
        for table in sorted(self._arrive(msgs, self.shared_inputs, lost), key=_table_index):
            self._settle_input(table, self._settle_traced(table, t), t)

    def _deliver_all(self, msgs, injects, t) -> None:
        """:meth:`deliver` in a slice with injections: each outranks every wire."""
        touched = self._arrive(msgs, self.inputs, self.carried)
        self.carried = []
        injected = {}
        for table, value in injects:
            if not table.arrivals and table.index not in injected:
                touched.append(table)
            injected[table.index] = value
        for table in sorted(touched, key=_table_index):
            if table.index in injected:
                value = injected[table.index]
                self._record_injection(table, value)
            else:
                value = self._settle_traced(table, t)
            self._settle_input(table, value, t)
        injects.clear()

    @staticmethod
    def _settle_input(table: Table, value, t: int) -> None:
        table.arrivals.clear()
        if value is not NOTHING:
            table.state[table.value_slot] = value
            table.state[table.stamp_slot] = t

    def motors(self, msgs, t):
        touched = self._arrive(msgs, self.motor, self.dropped)
        self.dropped = []
        commands = {}
        for table in sorted(touched, key=_table_index):
            value = self._settle_traced(table, t)
            table.arrivals.clear()
            if value is not NOTHING:
                commands[table.key] = value
        return commands

    @staticmethod
    def _arrive(msgs: list, links_of: list, lost: list) -> list:
        """Files each message (and each ``lost`` arrival) at its tables; the tables
        that got one."""
        touched = []
        for k, v in msgs:
            links = links_of[k]
            if links:
                jv = trace_value(v)
                for link in links:
                    if not link.arrivals:
                        touched.append(link.owner)
                    link.arrivals.append((link, v, jv, None))
        for arrival in lost:
            if not arrival[0].arrivals:
                touched.append(arrival[0].owner)
            arrival[0].arrivals.append(arrival)
        return touched

    def _record_injection(self, table: Table, value) -> None:
        self.entries.append({"at": None, "from": "inject", "priority": None,
                             "to": table.target, "value": trace_value(value), "wire": None,
                             "won": True})
        for link, _, jv, reason in sorted(table.arrivals, key=_wire):
            self.entries.append(_entry(link, jv, reason or INJECTED))

    def _settle_traced(self, table: Table, t: int):
        """What :meth:`Router._settle` delivers to ``table``, each arrival recorded."""
        arrived = table.arrivals
        if len(arrived) == 1 and arrived[0][3] is None:     # the common case, quickly
            link, value, jv, _ = arrived[0]
            for b in link.blockers:
                if b.delivered + b.suppress > t:
                    break
            else:
                if link.suppress:
                    link.delivered = t
                self.entries.append(_won(link, jv))
                return value
        arrived.sort(key=_wire)
        outcome = [reason for *_, reason in arrived]
        open_ = []
        for i, (link, *_rest) in enumerate(arrived):
            if outcome[i] is not None:
                continue
            b = next((b for b in link.blockers if b.delivered + b.suppress > t), None)
            if b is None:
                open_.append(i)
            else:
                outcome[i] = {"reason": "suppressed", "by": b.number, "since": b.delivered,
                              "until": b.delivered + b.suppress - 1}
        value = NOTHING
        if open_:
            value = self._survive(table, arrived, open_, outcome, t)
        for (link, _, jv, _), o in zip(arrived, outcome):
            self.entries.append(_entry(link, jv, o))
        return value

    def _survive(self, table: Table, arrived: list, open_: list, outcome: list, t: int):
        """Arbitration among the unblocked arrivals ``open_`` (indices into ``arrived``,
        sorted by wire), as :meth:`Router.arbitrate`; fills in their ``outcome``."""
        top = max(arrived[i][0].priority for i in open_)
        survivors = [i for i in open_ if arrived[i][0].priority == top]
        head = arrived[survivors[-1]][0].number
        for i in open_:
            if arrived[i][0].priority < top:
                outcome[i] = {"reason": "priority", "by": head}
        for i in survivors:
            if arrived[i][0].suppress:
                arrived[i][0].delivered = t
        if len(survivors) == 1:
            return arrived[survivors[0]][1]
        value = self._combine(table, [arrived[i][1] for i in survivors])
        if value is NOTHING:
            for i in survivors:
                outcome[i] = {"reason": "fault", "combine": table.combine}
            return NOTHING
        for i in survivors:
            outcome[i] = {"combine": table.combine}
        if table.combine == "last":
            for i in survivors[:-1]:
                outcome[i] = {"reason": "combined", "combine": "last", "by": head}
        return value

    def take_entries(self) -> list:
        """The recorded messages of the slice: inputs, then motors, in an order fixed by
        the program (each table's arrivals by wire)."""
        out, self.entries = self.entries, []
        return out


INJECTED = {"reason": "injected"}


def _entry(link: Link, value, outcome: dict | None) -> dict:
    """The trace record of one message on ``link``: ``outcome`` is None (it won),
    ``{"combine": mode}`` (it won, merged with others) or the reason it lost."""
    if not outcome:
        return _won(link, value)
    return {**link.entry, **outcome, "value": value, "won": "reason" not in outcome}


def _won(link: Link, value) -> dict:
    """The record of a message that won alone (copying is the quickest way to build it)."""
    entry = link.entry.copy()
    entry["value"] = value
    entry["won"] = True
    return entry


def _wire(arrival) -> int:
    return arrival[0].number


def _at(span: Span | None) -> str | None:
    """``path:line`` of a connection's declaration."""
    return f"{span.path}:{span.line}" if span is not None else None
