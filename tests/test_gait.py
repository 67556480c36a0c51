"""Gait analysis of section 3.6.1: states, CCN, Table 3.1, allowed protractions.

Line numbers refer to /work/shared/seeds/000_f6dc65a72fcd38a3.txt (the dissertation).
"""
from __future__ import annotations

from math import comb

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pcbl.genghis import gait
from pcbl.genghis.gait import CIRCUIT, LEGS

CCN3 = {"A": "<<<>>>", "B": "<<><>>", "C": "<<>><>", "D": "<><><>"}

# Table 3.1, transcribed from section 3.6.1: "Gait states (modulo cyclic permutations)
# classified by type and CCN".  Rows are CCN 1..5, columns types A..D.
TABLE_3_1 = {
    1: {"A": ("<>>>>>",)},
    2: {"A": ("<<>>>>",), "B": ("<><>>>",), "C": ("<>><>>",)},
    3: {"A": ("<<<>>>",), "B": ("<<><>>",), "C": ("<<>><>",), "D": ("<><><>",)},
    4: {"A": ("<<<<>>",), "B": ("<<<><>",), "C": ("<<><<>",)},
    5: {"A": ("<<<<<>",)},
}

consistent = st.sampled_from(gait.consistent_states())


def test_state_reads_around_the_clockwise_circuit():
    # Section 3.6.1: "<><><>" represents "1 < 2 > 4 < 6 > 5 < 3 > 1".
    pairs = list(zip(CIRCUIT, CIRCUIT[1:] + CIRCUIT[:1]))
    assert pairs == [(1, 2), (2, 4), (4, 6), (6, 5), (5, 3), (3, 1)]
    assert [gait.relation("<><><>", a, b) for a, b in pairs] == list("<><><>")
    assert gait.relation("<><><>", 2, 1) == ">"
    with pytest.raises(ValueError, match="not neighbours"):
        gait.relation("<><><>", 1, 4)


def test_token_of_a_less_than_b_is_held_by_b():
    # Section 3.6.1: "a < b ... means that leg b owns the token shared between a and b".
    assert gait.token_holder("<><><>", 1, 2) == 2
    assert gait.token_holder("<><><>", 2, 4) == 2
    assert gait.token_holder("<><><>", 3, 1) == 3


def test_only_legs_between_a_less_greater_pair_protract():
    # Section 3.6.1, including the wrap-around for leg 1.
    assert gait.protractable_legs("<><><>") == (2, 6, 3)
    assert gait.protractable_legs(">>>>><") == (1,)
    assert gait.protractable_legs("<>>>>>") == (2,)


def test_ccn_counts_less_than_and_extremes_are_inconsistent():
    # Section 3.6.1.
    assert gait.ccn("<><><>") == 3 and gait.ccn("<<<<<>") == 5
    assert not gait.is_consistent(">>>>>>") and not gait.is_consistent("<<<<<<")
    with pytest.raises(ValueError, match="inconsistent"):
        gait.gait_type("<<<<<<")
    with pytest.raises(ValueError, match="six"):
        gait.ccn("<><>")


@pytest.mark.parametrize("state, expected", [
    ("<<<>>>", "A"), ("<<><>>", "B"), ("<<>><>", "C"), ("<><><>", "D"),
    ("><><><", "D"), ("<>>>>>", "A"), ("<>><>>", "C"),
])
def test_gait_type(state, expected):
    assert gait.gait_type(state) == expected


def test_computed_table_is_table_3_1():
    assert gait.gait_table() == TABLE_3_1


def test_table_covers_every_consistent_state_once():
    for value, row in gait.gait_table().items():
        classes = [rep for reps in row.values() for rep in reps]
        covered = {r for rep in classes for r in gait.rotations(rep)}
        assert len(covered) == comb(6, value)


def test_type_b_legs_share_a_neighbour_and_type_c_legs_do_not():
    for state in gait.consistent_states():
        legs = gait.protractable_legs(state)
        if len(legs) == 2:
            shared = set(gait.neighbours(legs[0])) & set(gait.neighbours(legs[1]))
            assert (gait.gait_type(state) == "B") == bool(shared)


@pytest.mark.parametrize("state", gait.consistent_states())
def test_allowed_protractions_keep_ccn_and_rule_3_1(state):
    # Section 3.6.1: an allowed protraction replaces <> by ><, so the CCN is invariant.
    for group, after in gait.successors(state).items():
        assert gait.ccn(after) == gait.ccn(state)
        assert gait.rule_3_1_holds(group)


@pytest.mark.parametrize("state", gait.consistent_states())
def test_steps_not_allowed_are_vertical_transitions(state):
    # Section 3.6.1: non allowed protractions give rise to vertical transitions.
    for leg in set(LEGS) - set(gait.protractable_legs(state)):
        assert abs(gait.ccn(gait.forced_step(state, leg)) - gait.ccn(state)) <= 1
        with pytest.raises(ValueError, match="rule 3.2"):
            gait.protract(state, [leg])


@given(consistent, st.data())
def test_protraction_replaces_each_pair_by_its_swap(state, data):
    legs = gait.protractable_legs(state)
    group = data.draw(st.sets(st.sampled_from(legs), min_size=1))
    after = gait.protract(state, group)
    for leg in group:
        i = CIRCUIT.index(leg)
        assert state[i - 1] + state[i] == "<>" and after[i - 1] + after[i] == "><"
    assert gait.ccn(after) == gait.ccn(state)


def test_may_step_needs_tokens_and_neighbours_on_ground():
    assert gait.may_step("<><><>", 2)
    assert not gait.may_step("<><><>", 2, raised={4})
    assert not gait.may_step("<><><>", 1)
    assert not gait.rule_3_1_holds({1, 2}) and gait.rule_3_1_holds({1, 4, 5})


def test_transition_graph_for_ccn_3():
    # Figure 3.5 is not in the extracted text; these arcs are computed, and the claims
    # the text makes about them are checked below.
    graph = {(gait.gait_type(a), gait.gait_type(b)): set(n)
             for (a, b), n in gait.transition_graph(3).items()}
    assert graph == {
        ("A", "B"): {1},
        ("B", "C"): {1}, ("B", "D"): {2},
        ("C", "A"): {1}, ("C", "B"): {2}, ("C", "D"): {1},
        ("D", "B"): {1}, ("D", "C"): {2}, ("D", "D"): {3},
    }
    # Section 3.6.1: from type A with CCN 3 one leg protracts and the result is type B.
    assert [b for a, b in graph if a == "A"] == ["B"]


def test_transition_graphs_stay_within_their_ccn_row():
    for value in range(1, 6):
        for a, b in gait.transition_graph(value):
            assert gait.ccn(a) == gait.ccn(b) == value


def test_wave_gait_offsets_give_the_named_simultaneous_legs():
    # Section 3.6.1.
    three_quarters = gait.wave_gait_offsets("3/4")
    assert three_quarters[1] == three_quarters[6] and three_quarters[2] == three_quarters[5]
    tripod = gait.wave_gait_offsets("1/2")
    assert len({tripod[leg] for leg in (1, 4, 5)}) == 1 != len({tripod[leg] for leg in LEGS})


def _one_cycle_is_a_rotation_of(beta, expected):
    cycle = gait.wave_gait_types(beta)
    return cycle in {expected[i:] + expected[:i] for i in range(len(expected))}


@pytest.mark.parametrize("beta, expected", [
    ("5/6", "ABCABC"), ("9/10", "ABCABC"), ("4/5", "ABCABC"),   # section 3.6.1
    ("3/4", "BCBC"),                                            # section 3.6.1
    ("2/3", "BCDBCD"), ("7/10", "BCDBCD"), ("3/5", "BCDBCD"),   # section 3.6.1
    ("1/2", "DD"),                                              # section 3.6.1
])
def test_wave_gait_type_sequences(beta, expected):
    assert _one_cycle_is_a_rotation_of(beta, expected)


@pytest.mark.parametrize("beta", ["1/2", "3/5", "2/3", "3/4", "5/6", "11/12"])
def test_all_wave_gaits_have_ccn_3(beta):
    # Section 3.6.1: "all wave gaits have a CCN = 3".
    offsets = gait.wave_gait_offsets(beta)
    assert gait.ccn(gait.state_from_steps({leg: t - 1 for leg, t in offsets.items()})) == 3


@pytest.mark.parametrize("state", CCN3.values())
def test_equal_transfer_times_converge_to_tripod(state):
    # Section 3.6.1.
    types = [gait.gait_type(s) for s in gait.greedy_sequence(state, 4)]
    assert types[2:] == ["D", "D", "D"]


def test_state_from_last_steps():
    # Slow wave, just before leg 5 steps: 2 is most recent, then 4, 6, 1, 3, 5.
    last = {2: 5, 4: 4, 6: 3, 1: 2, 3: 1, 5: 0}
    assert gait.state_from_steps(last) == "><<<>>"
    with pytest.raises(ValueError, match="same time"):
        gait.state_from_steps({leg: 0 for leg in LEGS})


@given(st.permutations(LEGS))
def test_state_from_steps_is_always_consistent(order):
    state = gait.state_from_steps({leg: t for t, leg in enumerate(order)})
    assert gait.is_consistent(state)
