"""Leg phases of a Genghis run, for gait diagrams (dissertation Figures 3.24-3.26).

The simulator has no sensor that names a leg's phase, so it is read from the
sensors of consecutive slices (``leg[i].contact``, ``leg[i].z``, ``leg[i].x``,
``leg[i].collision``), as one would read the joint angles and force sensing of the
real robot:

* ``stance``: the foot reads ground contact (a missed contact reading shows as a
  short descent, as mark C of Figure 3.24);
* ``retract``: the foot hit an obstacle or step edge this slice, and every slice
  after it while the leg goes up again or swings (the retract behavior backs off and
  steps again higher, "skipping movements", Figure 3.25);
* ``step``: in the air and lifted (by more than :data:`LIFT` in the slice), or
  still swinging horizontally right after that without going down (lift and
  forward movement);
* ``descent``: in the air and going down, or holding still without contact (the
  leg descent searching for ground).

Nothing here depends on a particular controller: the same reading works for the
tripod, the token gait and a hand-written script.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from pcbl.genghis.gait import DIAGRAM_ORDER, LEGS, Phase

MOVED = 0.5
"""Smallest change of a foot coordinate in one slice (units) that counts as a move:
well below the slowest servo motion of a foot in the air (the controller's leg descent,
8 per slice)."""
LIFT = 10.0
"""Smallest rise of a foot in one slice (units) that starts a step or a retract: a
step lifts 40 and a retract 25 at once (lift speed 100 per slice), while the posture
balances move a grounded foot a few units (seen when its contact reading is missed)."""


def _key(leg: int, field: str) -> str:
    return f"leg[{leg}].{field}"


class PhaseReader:
    """Turns the sensors of successive slices into leg phases (module docstring).

    ``PhaseReader(initial_sensors)``; then :meth:`read` with the sensors after each
    slice returns that slice's ``{leg: Phase}``.  It remembers, per leg, whether a
    retract is under way (from a collision until the leg next goes down or lands).
    """

    def __init__(self, initial: Mapping[str, Any], legs: Sequence[int] = LEGS) -> None:
        self.legs = tuple(legs)
        self._last = dict(initial)
        self._retracting = {leg: False for leg in self.legs}
        self._swinging = {leg: False for leg in self.legs}

    def read(self, sensors: Mapping[str, Any]) -> dict[int, Phase]:
        phases = {leg: self._phase(leg, sensors) for leg in self.legs}
        self._last = dict(sensors)
        return phases

    def _phase(self, leg: int, now: Mapping[str, Any]) -> Phase:
        phase = self._classify(leg, now)
        self._swinging[leg] = phase in (Phase.STEP, Phase.RETRACT)
        return phase

    def _classify(self, leg: int, now: Mapping[str, Any]) -> Phase:
        before = self._last
        if now.get(_key(leg, "collision")):
            self._retracting[leg] = True
            return Phase.RETRACT
        if now.get(_key(leg, "contact")):
            self._retracting[leg] = False
            return Phase.STANCE
        dz = float(now.get(_key(leg, "z"), 0.0)) - float(before.get(_key(leg, "z"), 0.0))
        dx = float(now.get(_key(leg, "x"), 0.0)) - float(before.get(_key(leg, "x"), 0.0))
        lifted = dz > LIFT
        swinging = self._swinging[leg] and abs(dx) > MOVED and dz >= -MOVED
        if lifted or swinging:
            return Phase.RETRACT if self._retracting[leg] else Phase.STEP
        self._retracting[leg] = False
        return Phase.DESCENT


def leg_phases(history: Sequence[Mapping[str, Any]],
               legs: Sequence[int] = LEGS) -> list[dict[int, Phase]]:
    """Phases of each slice from ``history``: the initial sensors (after reset), then
    the sensors after each slice; one ``{leg: Phase}`` per slice, so one fewer than
    ``history`` (ready for :func:`pcbl.genghis.gaitplot.plot_gait_diagram`)."""
    if not history:
        return []
    reader = PhaseReader(history[0], legs)
    return [reader.read(sensors) for sensors in history[1:]]


def initial_advance(sensors: Mapping[str, Any], legs: Sequence[int] = LEGS) -> dict[int, float]:
    """Each leg's advance position (``leg[i].x``) in a sensor record, for
    :func:`pcbl.genghis.gait.tokens_from_positions`."""
    return {leg: float(sensors[_key(leg, "x")]) for leg in legs}


TEXT_MARKS = {Phase.STANCE: ".", Phase.STEP: "S", Phase.DESCENT: "d", Phase.RETRACT: "R"}
"""One character per phase in :func:`text_diagram`."""


def text_diagram(phases: Sequence[Mapping[int, Phase]],
                 order: Sequence[int] = DIAGRAM_ORDER) -> str:
    """A gait diagram as text, one line per leg, neighbours adjacent (for logs and
    docs): ``S`` step, ``d`` descent, ``R`` retract, ``.`` ground contact."""
    return "\n".join(f"leg {leg}  " + "".join(TEXT_MARKS[Phase.parse(record[leg])]
                                              for record in phases) for leg in order)


ASSIGNED_BY = 2
"""Slices after which a token-gait controller has made its initial token assignment
(controllers/genghis/gait.pcbl: ``TokenAssignment`` runs in slice 1)."""


def token_state(session) -> str | None:
    """The gait state a token-gait controller assigned (the ``state`` register of its
    ``TokenAssignment`` behavior, after any CCN adjustment), or None for a controller
    without one (the tripod)."""
    if "TokenAssignment" not in session.program.instances:
        return None
    try:
        state = session.register("TokenAssignment", "state")
    except (KeyError, ValueError):
        return None
    return state if isinstance(state, str) and len(state) == 6 else None


__all__ = [
    "ASSIGNED_BY",
    "LIFT",
    "MOVED",
    "TEXT_MARKS",
    "PhaseReader",
    "initial_advance",
    "leg_phases",
    "text_diagram",
    "token_state",
]
