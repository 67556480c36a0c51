"""Gait analysis: the token-passing free gait of the dissertation's section 3.6.1.

Pure Python; the leg numbering and circuit come from :mod:`sim2d.legs`.  A *gait state* is a string of
six symbols ``<`` or ``>``: symbol ``i`` is the relation between leg ``CIRCUIT[i]`` and
the next leg clockwise, ``CIRCUIT[i + 1]`` (Figure 3.4), so ``<><><>`` reads
``1 < 2 > 4 < 6 > 5 < 3 > 1``.  ``a < b`` means leg ``a`` stepped more recently than
``b``: ``b`` holds the token shared by the two and will step first (rule 3.2).

Contents, in the order of the section: states, CCN and types (Table 3.1), allowed
protractions and their graph (rules 3.1, 3.2, Figure 3.5), wave gaits (Figure 3.6),
initial token assignment and CCN adjustment ("Gait Generation Strategies"), and the
gait-diagram data of Figures 3.24-3.26 and the speed summaries of Figures 3.28-3.32.
"""
from __future__ import annotations

import statistics
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from fractions import Fraction
from itertools import combinations, product

from sim2d.legs import CIRCUIT, LEGS, TRIPODS, neighbours  # noqa: F401 (leg geometry lives there)

FAVOURED = frozenset({1, 4, 5})
"""Legs that win a tie in the initial token assignment (section 3.6.1, footnote 2)."""
DIAGRAM_ORDER = (2, 4, 6, 5, 3, 1)
"""Rows of a gait diagram, top to bottom, so that neighbours are adjacent (Figure 3.6)."""
GAIT_TYPES = ("A", "B", "C", "D")
SYMBOLS = ("<", ">")
_FLIP = {"<": ">", ">": "<"}


# --- Gait states, CCN and types (section 3.6.1, "Analysis of the Resulting Gaits") ---

def check_state(state: str) -> str:
    """Return ``state`` if it is six ``<``/``>`` symbols, else raise ValueError."""
    if not isinstance(state, str) or len(state) != 6 or set(state) - set(SYMBOLS):
        raise ValueError(f"a gait state is six '<' or '>' symbols, got {state!r}")
    return state


def ccn(state: str) -> int:
    """Clockwise circularity number: the number of ``<`` relations in the state."""
    return check_state(state).count("<")


def is_consistent(state: str) -> bool:
    """CCN 0 and 6 (``>>>>>>``, ``<<<<<<``) are inconsistent: no order has a cycle."""
    return 1 <= ccn(state) <= 5


def relation(state: str, a: int, b: int) -> str:
    """The symbol ``s`` such that ``a s b`` holds in ``state``, for neighbours a, b."""
    i, j = CIRCUIT.index(a), CIRCUIT.index(b)
    if (i + 1) % 6 == j:
        return check_state(state)[i]
    if (j + 1) % 6 == i:
        return _FLIP[check_state(state)[j]]
    raise ValueError(f"legs {a} and {b} are not neighbours")


def token_holder(state: str, a: int, b: int) -> int:
    """The leg holding the token shared by neighbours a and b (``a < b``: b holds it)."""
    return b if relation(state, a, b) == "<" else a


def protractable_legs(state: str) -> tuple[int, ...]:
    """Legs holding both tokens, those between a ``<>`` pair (rule 3.2), circuit order.

    The pair wraps around: leg 1 can protract when the state begins with ``>`` and
    ends with ``<``.
    """
    check_state(state)
    return tuple(leg for i, leg in enumerate(CIRCUIT) if state[i - 1] + state[i] == "<>")


def gait_type(state: str) -> str:
    """Type A-D of section 3.6.1 from the legs that may protract.

    A: one leg; B: two legs sharing a common neighbour; C: two legs not sharing one;
    D: three legs.
    """
    legs = protractable_legs(state)
    if not legs:
        raise ValueError(f"inconsistent gait state {state!r} (CCN {ccn(state)})")
    if len(legs) == 2:
        gap = (CIRCUIT.index(legs[1]) - CIRCUIT.index(legs[0])) % 6
        return "C" if gap == 3 else "B"
    return {1: "A", 3: "D"}[len(legs)]


def rotations(state: str) -> tuple[str, ...]:
    """The six cyclic permutations of a state."""
    check_state(state)
    return tuple(state[i:] + state[:i] for i in range(6))


def canonical(state: str) -> str:
    """Representative modulo cyclic permutation: the smallest rotation (``<`` first)."""
    return min(rotations(state))


def all_states() -> tuple[str, ...]:
    """All 64 strings of six symbols, consistent or not."""
    return tuple("".join(p) for p in product(SYMBOLS, repeat=6))


def consistent_states() -> tuple[str, ...]:
    """The 62 states with CCN between 1 and 5."""
    return tuple(s for s in all_states() if is_consistent(s))


def gait_table() -> dict[int, dict[str, tuple[str, ...]]]:
    """Table 3.1 computed: canonical states grouped by CCN, then by type."""
    table: dict[int, dict[str, set[str]]] = {}
    for state in consistent_states():
        row = table.setdefault(ccn(state), {})
        row.setdefault(gait_type(state), set()).add(canonical(state))
    return {c: {t: tuple(sorted(row[t])) for t in sorted(row)} for c, row in sorted(table.items())}


# --- Allowed protractions (rules 3.1, 3.2; Figure 3.5) ---

def rule_3_1_holds(raised: Iterable[int]) -> bool:
    """Rule 3.1: never have two neighbouring legs raised from the ground at once."""
    up = set(raised)
    return not any(neighbours(leg)[1] in up for leg in up)


def may_step(state: str, leg: int, raised: Iterable[int] = ()) -> bool:
    """Rule 3.2 with rule 3.1: ``leg`` holds both tokens and both neighbours are down."""
    up = set(raised)
    return leg in protractable_legs(state) and not up & set(neighbours(leg)) and leg not in up


def protract(state: str, legs: Iterable[int]) -> str:
    """State after ``legs`` start a step together: each ``<>`` around them becomes ``><``.

    The legs give their two tokens back to their neighbours (token protocol).  Raises
    ValueError if a leg does not hold both tokens (a protraction not allowed by rule 3.2).
    """
    legs = set(legs)
    illegal = sorted(legs - set(protractable_legs(state)))
    if illegal:
        raise ValueError(f"leg {illegal[0]} may not protract in state {state} (rule 3.2)")
    for leg in legs:
        state = forced_step(state, leg)
    return state


def forced_step(state: str, leg: int) -> str:
    """State after ``leg`` steps whether or not rule 3.2 allows it.

    The leg becomes more recent than both neighbours, so its two relations become
    ``><``.  Allowed steps keep the CCN; any other step changes it by one (a vertical
    transition through Table 3.1).
    """
    i = CIRCUIT.index(leg)
    symbols = list(check_state(state))
    symbols[i - 1], symbols[i] = ">", "<"
    return "".join(symbols)


def successors(state: str) -> dict[frozenset[int], str]:
    """Every allowed (nonempty, simultaneous) protraction and the state it leads to."""
    legs = protractable_legs(state)
    return {frozenset(group): protract(state, group)
            for n in range(1, len(legs) + 1) for group in combinations(legs, n)}


def transition_graph(ccn_value: int = 3) -> dict[tuple[str, str], frozenset[int]]:
    """Figure 3.5 for any CCN: (from, to) canonical states -> numbers of legs protracting."""
    arcs: dict[tuple[str, str], set[int]] = {}
    for source in {canonical(s) for s in consistent_states() if ccn(s) == ccn_value}:
        for group, target in successors(source).items():
            arcs.setdefault((source, canonical(target)), set()).add(len(group))
    return {arc: frozenset(labels) for arc, labels in sorted(arcs.items())}


def greedy_sequence(state: str, steps: int) -> list[str]:
    """States when every allowed leg protracts at once and all transfers last the same.

    Section 3.6.1: under this assumption any state with CCN 3 soon converges to the
    tripod gait (type sequence DD...).
    """
    states = [check_state(state)]
    for _ in range(steps):
        states.append(protract(states[-1], protractable_legs(states[-1])))
    return states


# --- Wave gaits (Figure 3.6 and the analysis after it) ---

def wave_gait_offsets(beta: Fraction | int | str) -> dict[int, Fraction]:
    """Start of each leg's protraction in a cycle of period 1 for duty factor ``beta``.

    A rear-to-front wave on each side (5, 3, 1 and 6, 4, 2), the two sides in
    opposition of phase; consecutive legs on a side start 1 - beta apart.
    """
    beta = Fraction(beta)
    if not Fraction(1, 2) <= beta < 1:
        raise ValueError(f"wave gaits have a duty factor in [1/2, 1), got {beta}")
    sides = ((Fraction(0), (5, 3, 1)), (Fraction(1, 2), (6, 4, 2)))
    return {leg: (start + rank * (1 - beta)) % 1
            for start, side in sides for rank, leg in enumerate(side)}


def state_from_steps(last_step: Mapping[int, float]) -> str:
    """Gait state deduced from the time each leg last started a step (section 3.6.1).

    ``a < b`` when ``a`` stepped more recently.  Neighbours never step together
    (rule 3.1), so equal times of neighbours raise ValueError.
    """
    symbols = []
    for a, b in zip(CIRCUIT, CIRCUIT[1:] + CIRCUIT[:1]):
        if last_step[a] == last_step[b]:
            raise ValueError(f"neighbouring legs {a} and {b} stepped at the same time")
        symbols.append("<" if last_step[a] > last_step[b] else ">")
    return "".join(symbols)


def wave_gait_types(beta: Fraction | int | str, cycles: int = 1) -> str:
    """Types of the successive gait states of a wave gait, one letter per state.

    Each letter is the type of the state in effect just before a group of legs starts
    to protract; all protractions must be allowed by rule 3.2.
    """
    offsets = wave_gait_offsets(beta)
    state = state_from_steps({leg: t - 1 for leg, t in offsets.items()})
    types = []
    for _ in range(cycles):
        for t in sorted(set(offsets.values())):
            types.append(gait_type(state))
            state = protract(state, [leg for leg, o in offsets.items() if o == t])
    return "".join(types)


# --- Initial tokens and CCN adjustment (section 3.6.1, "Gait Generation Strategies") ---

def tokens_from_positions(advance: Mapping[int, float], tolerance: float = 0.0) -> str:
    """Initial gait state: each shared token goes to the leg more behind.

    ``advance[leg]`` is the leg's position along the advance direction (smaller is
    closer to the backward limit of the workspace); positions within ``tolerance`` tie.
    Ties favour legs 1, 4 and 5 (footnote 2); every neighbouring pair has exactly one
    of them, so the result is always consistent.
    """
    symbols = []
    for a, b in zip(CIRCUIT, CIRCUIT[1:] + CIRCUIT[:1]):
        tie = abs(advance[b] - advance[a]) <= tolerance
        b_holds = b in FAVOURED if tie else advance[b] < advance[a]
        symbols.append("<" if b_holds else ">")
    return "".join(symbols)


@dataclass(frozen=True)
class TokenMove:
    """One virtual step of the CCN adjustment: a token passes between neighbours."""

    giver: int
    """The leg that gives the token away (as if it had stepped)."""
    taker: int
    """The neighbour that receives it."""


def adjustment_sites(state: str, target: int = 3) -> tuple[int, ...]:
    """Indices of the relations the CCN adjustment rules may flip toward ``target``.

    Below target: ``>><`` => ``><<``; above: ``><<`` => ``>><``; the middle symbol
    changes.  Neither rule touches a ``<>`` pair, so the type is kept.
    """
    current = ccn(state)
    if current == target:
        return ()
    pattern = ">><" if current < target else "><<"
    return tuple((i + 1) % 6 for i in range(6) if (state * 2)[i:i + 3] == pattern)


def apply_adjustment(state: str, site: int) -> tuple[str, TokenMove]:
    """Flip relation ``site`` (one CCN adjustment rule) and say which token moved."""
    a, b = CIRCUIT[site], CIRCUIT[(site + 1) % 6]
    move = TokenMove(a, b) if state[site] == ">" else TokenMove(b, a)
    return state[:site] + _FLIP[state[site]] + state[site + 1:], move


def adjust_ccn(state: str, target: int = 3) -> tuple[str, list[TokenMove]]:
    """Apply the CCN adjustment rules (first site clockwise from leg 1) until CCN = target.

    Returns the adjusted state and the token re-assignments made.  For target 3 this
    always succeeds and keeps the type A-D (section 3.6.1).
    """
    moves: list[TokenMove] = []
    while ccn(state) != target:
        sites = adjustment_sites(state, target)
        if not sites:
            raise ValueError(f"no CCN adjustment rule applies to {state} (target {target})")
        state, move = apply_adjustment(state, sites[0])
        moves.append(move)
    return state, moves


def adjusted_states(state: str, target: int = 3) -> frozenset[str]:
    """Every state with CCN = target reachable by some order of adjustment rules."""
    frontier, done = {check_state(state)}, set()
    while frontier:
        current = frontier.pop()
        sites = adjustment_sites(current, target)
        if not sites and ccn(current) == target:
            done.add(current)
        frontier |= {apply_adjustment(current, site)[0] for site in sites}
    return frozenset(done)


def initial_state(advance: Mapping[int, float], adjust: bool = True) -> str:
    """The two-phase initialization of the CCN conservation strategy.

    Tokens by leg position, then (unless ``adjust`` is false, as for Figure 3.30) the
    CCN adjustment to 3.  The CCN recovery strategy calls this at every time slice.
    """
    state = tokens_from_positions(advance)
    return adjust_ccn(state)[0] if adjust else state


# --- Gait diagrams (Figures 3.24-3.26) ---

class Phase(str, Enum):
    """What a leg does during a time slice, as drawn in Figures 3.24-3.26."""

    STANCE = "stance"
    """Ground contact detected (thin dashed line)."""
    STEP = "step"
    """Protraction: lift and forward movement (black)."""
    DESCENT = "descent"
    """Moved down by leg descent, no ground contact yet (gray)."""
    RETRACT = "retract"
    """Retract behaviour, e.g. after hitting an obstacle (dark gray)."""

    @classmethod
    def parse(cls, value: Phase | str) -> Phase:
        """Accept a Phase, its value, or a synonym used in the text."""
        if isinstance(value, Phase):
            return value
        name = str(value).lower()
        return cls(_PHASE_SYNONYMS.get(name, name))


_PHASE_SYNONYMS = {"contact": "stance", "support": "stance", "protraction": "step",
                   "swing": "step", "searching": "descent"}
UP_PHASES = frozenset({Phase.STEP, Phase.DESCENT, Phase.RETRACT})
"""Phases in which the leg does not support the body (rule 3.1)."""

PhaseRecord = Sequence[Mapping[int, "Phase | str"]]
"""One mapping leg -> phase per time slice."""


@dataclass(frozen=True)
class Segment:
    """A run of slices ``start <= t < stop`` in which a leg keeps one phase."""

    phase: Phase
    start: int
    stop: int


@dataclass(frozen=True)
class DiagramRow:
    """One line of a gait diagram."""

    leg: int
    segments: tuple[Segment, ...]


def _runs(values: Sequence[Phase]) -> tuple[Segment, ...]:
    segments, start = [], 0
    for t in range(1, len(values) + 1):
        if t == len(values) or values[t] != values[start]:
            segments.append(Segment(values[start], start, t))
            start = t
    return tuple(segments)


def gait_diagram(phases: PhaseRecord, order: Sequence[int] = DIAGRAM_ORDER) -> tuple[DiagramRow, ...]:
    """Rows of a gait diagram, neighbours adjacent (Figures 3.6, 3.24-3.26)."""
    return tuple(DiagramRow(leg, _runs([Phase.parse(record[leg]) for record in phases]))
                 for leg in order)


def duty_factors(phases: PhaseRecord, block: int, order: Sequence[int] = DIAGRAM_ORDER,
                 phase: Phase = Phase.STANCE) -> dict[int, list[float]]:
    """Each leg's duty factor in each block of ``block`` slices: the share of the
    block's slices in which the foot is on the ground (the overview of a long gait
    diagram; the dissertation's beta of section 3.6.1 over a whole cycle), or in
    ``phase``.  The last block may be shorter: its share is of the slices it has."""
    return phase_shares(phases, block, (phase,), order)[phase]


def phase_shares(phases: PhaseRecord, block: int, wanted: Sequence[Phase],
                 order: Sequence[int] = DIAGRAM_ORDER) -> dict[Phase, dict[int, list[float]]]:
    """:func:`duty_factors` for each phase of ``wanted``, the record read once."""
    if block < 1:
        raise ValueError(f"a block is at least one slice, got {block}")
    shares = {p: {leg: [] for leg in order} for p in wanted}
    for start in range(0, len(phases), block):
        chunk = phases[start:start + block]
        for leg in order:
            seen = [Phase.parse(record[leg]) for record in chunk]
            for p in wanted:
                shares[p][leg].append(sum(x is p for x in seen) / len(chunk))
    return shares


def step_period(phases: PhaseRecord) -> int | None:
    """The gait's cycle in slices: the median, over all legs, of the slices from one
    step start of a leg to its next; None when no leg starts two steps."""
    last: dict[int, int] = {}
    gaps = []
    for t, legs in step_starts(phases):
        for leg in legs:
            if leg in last:
                gaps.append(t - last[leg])
            last[leg] = t
    return round(statistics.median(gaps)) if gaps else None


def overview_block(slices: int, max_blocks: int = 200, min_block: int = 50,
                   period: int | None = None) -> int:
    """The slices per block of an overview of ``slices`` slices: the smallest of 1, 2,
    5, 10, 20, 25, 50, 100, 200, 250, 500, ... that is at least ``min_block`` and
    makes at most ``max_blocks`` blocks, then, given the gait's ``period``
    (:func:`step_period`), rounded up to whole cycles.  Each block then holds as many
    steps as the next: a block that cut cycles would show where its edges fall
    between steps (the moire of a long diagram), not the gait; the floor keeps several
    cycles in a block (a leg of the Genghis controller steps every 14 slices)."""
    scale = 1
    while True:
        for step in (1, 2, 5, 10, 20, 25, 50):
            size = step * scale
            if size >= min_block and -(-slices // size) <= max_blocks:
                return size if not period else period * -(-size // period)
        scale *= 100


def diagram_relations(state: str) -> str:
    """Symbols between the rows of DIAGRAM_ORDER; the first is leg 1 vs leg 2 (Figure 3.6)."""
    check_state(state)
    return state[1:] + state[0]


def step_starts(phases: PhaseRecord) -> list[tuple[int, frozenset[int]]]:
    """(slice, legs) for each slice in which some legs begin a step."""
    starts, before = [], {leg: Phase.STANCE for leg in LEGS}
    for t, record in enumerate(phases):
        now = {leg: Phase.parse(record[leg]) for leg in LEGS}
        legs = frozenset(l for l in LEGS if now[l] is Phase.STEP and before[l] is not Phase.STEP)
        if legs:
            starts.append((t, legs))
        before = now
    return starts


def states_along(phases: PhaseRecord, state: str) -> list[str]:
    """The gait state in effect at the end of each slice, from an initial state.

    Raises ValueError at a step not allowed by rule 3.2 (e.g. under the CCN recovery
    strategy, whose tokens are re-assigned rather than passed).
    """
    starts, states = dict(step_starts(phases)), []
    for t in range(len(phases)):
        state = protract(state, starts.get(t, ()))
        states.append(state)
    return states


def token_gait_phases(state: str, slices: int, step_slices: int = 1,
                      descent_slices: int | Callable[[int, int], int] = 5) -> list[dict[int, Phase]]:
    """Phases of an idealized token-based gait (rules 3.1, 3.2; section 3.7's 2D test).

    A leg on the ground holding both tokens with both neighbours on the ground starts a
    step of ``step_slices`` slices, then descends for ``descent_slices`` slices (or
    ``descent_slices(leg, slice)``: terrain-dependent search for ground).
    """
    timers = {leg: [] for leg in LEGS}
    record = []
    for t in range(slices):
        up = {leg for leg in LEGS if timers[leg]}
        starting = [leg for leg in protractable_legs(state) if may_step(state, leg, up)]
        state = protract(state, starting)
        for leg in starting:
            descent = descent_slices(leg, t) if callable(descent_slices) else descent_slices
            timers[leg] = [Phase.STEP] * step_slices + [Phase.DESCENT] * descent
        record.append({leg: timers[leg].pop(0) if timers[leg] else Phase.STANCE for leg in LEGS})
    return record


# --- Speed (Figures 3.28-3.32) ---

def average_speed(positions: Sequence[float]) -> float:
    """Mean advance per time slice from first to last position (dashed line, Fig. 3.28)."""
    if len(positions) < 2:
        raise ValueError("average speed needs at least two positions")
    return (positions[-1] - positions[0]) / (len(positions) - 1)


@dataclass(frozen=True)
class SpeedSummary:
    """Average speeds of one gait strategy over many runs (Figures 3.31, 3.32)."""

    mean: float
    stdev: float
    """Sample standard deviation; 0 for a single run."""
    low: float
    high: float
    runs: int


def speed_summary(results: Mapping[str, Sequence[float]]) -> dict[str, SpeedSummary]:
    """Mean and spread of the per-run average speeds of each strategy."""
    summary = {}
    for name, speeds in results.items():
        if not speeds:
            raise ValueError(f"strategy {name!r} has no runs")
        spread = statistics.stdev(speeds) if len(speeds) > 1 else 0.0
        summary[name] = SpeedSummary(statistics.fmean(speeds), spread, min(speeds),
                                     max(speeds), len(speeds))
    return summary
