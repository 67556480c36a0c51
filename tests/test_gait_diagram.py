"""Gait-diagram data (Figures 3.24-3.26), the idealized token gait, speed summaries.

Line numbers refer to /work/shared/seeds/000_f6dc65a72fcd38a3.txt (the dissertation).
"""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pcbl.genghis import gait
from pcbl.genghis.gait import LEGS, Phase


def tripod_record():
    """Two tripods: 1, 4, 5 step then descend, then 2, 3, 6."""
    first = {1, 4, 5}
    record = []
    for t in range(8):
        up = first if t < 4 else set(LEGS) - first
        phase = "step" if t % 4 == 0 else "descent" if t % 4 < 3 else "stance"
        record.append({leg: phase if leg in up else "contact" for leg in LEGS})
    return record


def test_rows_put_neighbours_next_to_each_other():
    # Sections 3.6.1 and 3.7.2: adjacent lines correspond to neighbouring legs.
    rows = gait.gait_diagram(tripod_record())
    order = [row.leg for row in rows]
    assert order == [2, 4, 6, 5, 3, 1]
    for upper, lower in zip(order, order[1:] + order[:1]):
        assert lower in gait.neighbours(upper)


def test_rows_are_runs_of_phases():
    rows = {row.leg: row.segments for row in gait.gait_diagram(tripod_record())}
    assert rows[1] == (gait.Segment(Phase.STEP, 0, 1), gait.Segment(Phase.DESCENT, 1, 3),
                       gait.Segment(Phase.STANCE, 3, 8))
    assert rows[2][0] == gait.Segment(Phase.STANCE, 0, 4)
    assert sum(s.stop - s.start for s in rows[6]) == 8


def test_phase_synonyms_and_bad_phases():
    assert Phase.parse("protraction") is Phase.STEP and Phase.parse("contact") is Phase.STANCE
    with pytest.raises(ValueError):
        Phase.parse("flying")


def test_relations_between_rows_start_with_leg_1_against_leg_2():
    # Section 3.6.1: "The symbols on top of leg 2 correspond to its relationship with leg 1."
    assert gait.diagram_relations("<<>>><") == "<>>><<"


def test_step_starts_and_states_along():
    record = tripod_record()
    assert gait.step_starts(record) == [(0, frozenset({1, 4, 5})), (4, frozenset({2, 3, 6}))]
    states = gait.states_along(record, "><><><")
    assert states[0] == "<><><>" and states[-1] == "><><><"
    with pytest.raises(ValueError, match="rule 3.2"):
        gait.states_along(record, "<><><>")


def _invariants(record, state):
    for slice_phases in record:
        up = {leg for leg, phase in slice_phases.items() if phase in gait.UP_PHASES}
        assert gait.rule_3_1_holds(up)
    assert {gait.ccn(s) for s in gait.states_along(record, state)} == {gait.ccn(state)}


@pytest.mark.parametrize("state", gait.consistent_states())
def test_token_gait_keeps_rule_3_1_and_ccn(state):
    _invariants(gait.token_gait_phases(state, 40), state)


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(gait.consistent_states()), st.lists(st.integers(1, 9), min_size=60))
def test_token_gait_on_irregular_terrain_keeps_rule_3_1_and_ccn(state, delays):
    record = gait.token_gait_phases(state, 60, descent_slices=lambda leg, t: delays[t])
    _invariants(record, state)


@pytest.mark.parametrize("state", [s for s in gait.consistent_states() if gait.ccn(s) == 3])
def test_token_gait_with_ccn_3_becomes_the_tripod(state):
    # Sections 3.6.1 and 3.7.2 (Figure 3.29): on flat terrain the tripod emerges.
    groups = [legs for _t, legs in gait.step_starts(gait.token_gait_phases(state, 60))]
    assert set(groups[-4:]) == set(gait.TRIPODS)


@pytest.mark.parametrize("state", [s for s in gait.consistent_states() if gait.ccn(s) != 3])
def test_without_adjustment_never_more_than_two_steps_at_once(state):
    # Section 3.7.2 (Figure 3.30): with CCN 2 no more than 2 steps simultaneously.
    steps = gait.step_starts(gait.token_gait_phases(state, 60))
    assert max(len(legs) for _t, legs in steps) <= 2
    tripod = gait.step_starts(gait.token_gait_phases(gait.adjust_ccn(state)[0], 60))
    assert sum(map(len, (l for _t, l in steps))) < sum(map(len, (l for _t, l in tripod)))


def test_average_speed_and_summary():
    # Section 3.7.2: every tripod advances 50 units, about 8 units per slice on average.
    positions = [50 * (t // 6) for t in range(61)]
    assert gait.average_speed(positions) == pytest.approx(500 / 60)
    summary = gait.speed_summary({"tripod": [8.0, 8.5, 7.5], "single": [3.0]})
    assert summary["tripod"].mean == pytest.approx(8.0)
    assert summary["tripod"].stdev == pytest.approx(0.5)
    assert (summary["single"].stdev, summary["single"].runs) == (0.0, 1)
    with pytest.raises(ValueError):
        gait.average_speed([1.0])
    with pytest.raises(ValueError, match="no runs"):
        gait.speed_summary({"empty": []})
