"""Initial token assignment and CCN adjustment (section 3.6.1, "Gait Generation Strategies").

Line numbers refer to /work/shared/seeds/000_f6dc65a72fcd38a3.txt (the dissertation).
"""
from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pcbl.genghis import gait
from pcbl.genghis.gait import LEGS, TokenMove

positions = st.fixed_dictionaries({leg: st.integers(0, 3) for leg in LEGS})


def test_token_goes_to_the_leg_more_behind():
    # Section 3.6.1: "the token shared between each couple of neighboring legs is
    # assigned to the leg that is more behind".
    advance = {1: 5.0, 2: 1.0, 3: 0.0, 4: 2.0, 5: 3.0, 6: 4.0}
    state = gait.tokens_from_positions(advance)
    for a, b in zip(gait.CIRCUIT, gait.CIRCUIT[1:] + gait.CIRCUIT[:1]):
        behind = a if advance[a] < advance[b] else b
        assert gait.token_holder(state, a, b) == behind


def test_ties_favour_legs_1_4_5():
    # Section 3.6.1 (footnote 2): "In the case of ties, we favor legs 1, 4, and 5."
    state = gait.tokens_from_positions({leg: 0.0 for leg in LEGS})
    assert state == "><><><"
    assert set(gait.protractable_legs(state)) == {1, 4, 5}
    nearly = {1: 0.0, 2: 0.01, 3: -0.01, 4: 0.0, 5: 0.02, 6: 0.0}
    assert gait.tokens_from_positions(nearly, tolerance=0.05) == "><><><"
    assert gait.tokens_from_positions(nearly) != "><><><"


@given(positions, st.sampled_from([0.0, 0.5, 1.0, 2.0]))
def test_position_assignment_is_always_consistent(advance, tolerance):
    state = gait.tokens_from_positions(advance, tolerance)
    assert gait.is_consistent(state)
    for leg in gait.protractable_legs(state):
        assert all(advance[leg] <= advance[n] + tolerance for n in gait.neighbours(leg))


def test_increase_rule_example():
    # Section 3.6.1: ". . . >>< . . . => . . . ><< . . ." applied to <<>>>> (CCN 2, type A).
    assert gait.adjustment_sites("<<>>>>") == (5,)
    state, moves = gait.adjust_ccn("<<>>>>")
    assert state == "<<>>><" and gait.canonical(state) == "<<<>>>"
    assert moves == [TokenMove(giver=3, taker=1)]


def test_decrease_rule_example():
    # Section 3.6.1: ". . . ><< . . . => . . . >>< . . ." applied to <<<<>> (CCN 4, type A).
    state, moves = gait.adjust_ccn("<<<<>>")
    assert state == "><<<>>" and moves == [TokenMove(giver=2, taker=1)]


def test_ccn_5_and_ccn_1_need_two_virtual_steps():
    assert gait.adjust_ccn("<<<<<>") == (">><<<>", [TokenMove(2, 1), TokenMove(4, 2)])
    assert gait.adjust_ccn("<>>>>>") == ("<>>><<", [TokenMove(3, 1), TokenMove(5, 3)])


def test_several_adjustments_may_be_possible():
    assert gait.adjusted_states("<<><<>") == {"<<>><>", "><><<>"}


@pytest.mark.parametrize("state", gait.consistent_states())
def test_adjustment_reaches_ccn_3_and_keeps_type(state):
    # Section 3.6.1: it "never modifies subsequences <>".
    for adjusted in {gait.adjust_ccn(state)[0]} | gait.adjusted_states(state):
        assert gait.ccn(adjusted) == 3
        assert gait.gait_type(adjusted) == gait.gait_type(state)
        assert gait.protractable_legs(adjusted) == gait.protractable_legs(state)


@pytest.mark.parametrize("state", gait.consistent_states())
def test_each_adjustment_is_a_virtual_step(state):
    # Section 3.6.1: each rule application is the virtual execution of a step that
    # does not satisfy rule 3.2; the giver is the leg that "steps".
    current = state
    for move in gait.adjust_ccn(state)[1]:
        after = gait.forced_step(current, move.giver)
        assert gait.token_holder(after, move.giver, move.taker) == move.taker
        assert move.giver not in gait.protractable_legs(current)
        current = after
    assert current == gait.adjust_ccn(state)[0]


def test_adjust_to_an_unreachable_target_is_an_error():
    with pytest.raises(ValueError, match="no CCN adjustment"):
        gait.adjust_ccn("<><><>", target=1)


@given(positions)
def test_initial_state_has_ccn_3_unless_adjustment_is_off(advance):
    assert gait.ccn(gait.initial_state(advance)) == 3
    raw = gait.initial_state(advance, adjust=False)
    assert raw == gait.tokens_from_positions(advance)
    assert gait.gait_type(gait.initial_state(advance)) == gait.gait_type(raw)
