"""Learner blocks (docs/language.md section 11): parsing, checking, lowering to a behavior with
an arbiter, learning runs, the export of learned rules as PCBL and frozen runs."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from pcbl import api
from pcbl.compile.afsm import dump, lower
from pcbl.core.source import PCBLError
from pcbl.core.values import string_literal
from pcbl.lang import ast
from pcbl.lang.checker import check_text
from pcbl.lang.parser import parse
from pcbl.learning import blocks
from pcbl.learning.export import rule_lines
from pcbl.runtime.arbiter import greedy

CART = """robot cart
const WHEELS = 1..2
learner Drive {
  register last: float = 0.0
  feature near = sensor.position > 6.0
  feature fast[w in WHEELS] = sensor.wheel[w].speed > 0.5
  motor wheel[w in WHEELS] {
    action slow: motor.wheel[w].target <- 0.0
    action go: motor.wheel[w].target <- 1.0
  }
  reward = sensor.position - last            # summed between decisions
  decide when slice % 2 == 0
  parameters { gamma = 0.5; eta = 4; tau = 5; mu = 300 }
  rule when near and not fast[1] do wheel[1] = slow q -1.5 e 0.25 i 3
  whenever true { last = sensor.position }
}
"""


def learn(tmp_path, slices=300, seed=3):
    src = tmp_path / "drive.pcbl"
    src.write_text(CART)
    session = api.load(str(src)).bind("cart", seed=seed, log=None)
    session.run(slices)
    out = tmp_path / "out" / "learned.pcbl"
    out.parent.mkdir()
    out.write_text(session.learned_program(str(out)))
    return session, out


def test_parse_builds_learner_items():
    program = parse("learner L {\n feature f = true\n motor m { action a; action b: X.i <- 1 }\n"
                    " reward = 1.0\n rule when f do m = b q 2.0 e 0.5 i 1\n frozen\n}\n")
    (learner,) = program.decls
    assert isinstance(learner, ast.Learner) and learner.name == "L"
    feature, motor, reward, rule, frozen = learner.items
    assert feature == ast.Feature("f", None, ast.Literal(True))
    assert motor.actions[0] == ast.Action("a", ())
    assert motor.actions[1].sends[0].target == ast.PortRef("X", None, "i")
    assert reward == ast.Reward(ast.Literal(1.0))
    assert rule.command == (ast.CommandItem("m", None, "b"),)
    assert rule.stats == (ast.Literal(2.0), ast.Literal(0.5), ast.Literal(1))
    assert isinstance(frozen, ast.Frozen)


def test_learner_words_stay_ordinary_names_elsewhere():
    linked = check_text("robot cart\nbehavior B {\n  output o: float\n  register rule: float = 1.0\n"
                        "  register reward: float = 2.0\n  whenever true { o <- rule + reward }\n}\n"
                        "connect B.o -> motor.force\n")
    assert linked.learners == ()


def test_statistics_must_be_q_e_i():
    with pytest.raises(PCBLError) as exc:
        parse("learner L { rule when true do true q 1 i 2 e 3 }")
    assert "statistics are written `q Q e E i I`" in exc.value.render()


def test_lowering_gives_a_behavior_with_an_arbiter_rule_and_wires():
    linked = check_text(CART)
    (spec,) = linked.learners
    assert spec.features == ("near", "fast[1]", "fast[2]")
    assert spec.motors == (("wheel[1]", ("slow", "go")), ("wheel[2]", ("slow", "go")))
    assert spec.parameters == {"gamma": 0.5, "eta": 4, "tau": 5, "mu": 300}
    assert spec.rules[0].literals == ((0, True), (1, False)) and spec.rules[0].actions == ((0, 0),)
    assert (spec.rules[0].q, spec.rules[0].e, spec.rules[0].i) == (-1.5, 0.25, 3)
    text = dump(lower(linked))
    assert "let choice = __arbiter(slice % 2 == 0, sensor.position - last, sensor.position > 6.0" in text
    assert "#0 Drive.motor_wheel_1_target priority 0" in text
    assert "whenever near and not fast[1] propose wheel[1] = slow q -1.5 e 0.25 i 3" in text


def test_learning_is_deterministic_and_exports_every_rule(tmp_path):
    session, out = learn(tmp_path)
    (tmp_path / "again").mkdir()
    again, _ = learn(tmp_path / "again")
    arb = session.learners["Drive"]
    assert arb.decided == 150 and arb.learner.steps == 149
    lines = rule_lines(arb.spec.features, arb.spec.motors, arb.learner)
    assert lines == rule_lines(arb.spec.features, arb.spec.motors, again.learners["Drive"].learner)
    text = out.read_text()
    assert "  frozen" in text and all(line in text for line in lines)
    assert "rule when near and not fast[1] do wheel[1] = slow q -1.5" not in text   # replaced


def test_export_import_round_trip_is_exact(tmp_path):
    session, out = learn(tmp_path)
    learner = session.learners["Drive"].learner
    (spec,) = api.load(str(out)).linked.learners
    assert spec.frozen
    assert blocks.partial_rules(spec) == learner.rules()     # q, e, i bit for bit


def test_frozen_run_makes_the_learners_action_evaluation(tmp_path):
    """A frozen learner is the learner with Statistics Update and Partial Rule
    Management off: with the same rules, statistics, e-bar and random stream it makes
    the same decisions, guesses included (section 6.2.1, Algorithm 6.2)."""
    session, out = learn(tmp_path)
    final = session.learners["Drive"].learner
    program = api.load(str(out))
    assert program.linked.learners[0].e_bar() == final.e_bar > 0     # written exactly
    frozen = program.bind("cart", seed=11, log=None)
    arb = frozen.learners["Drive"]
    reference = copy.deepcopy(final)
    reference.rng = copy.deepcopy(arb.learner.rng)
    arb.decisions = []
    frozen.run(120)
    assert len(arb.decisions) == 60 and arb.learner.rules() == final.rules()   # nothing learned
    expected = []
    for obs, _ in arb.decisions:
        reference.act(obs)
        expected.append(reference.last_action)
    assert [k for _, k in arb.decisions] == expected
    assert expected != [greedy(final, obs) for obs, _ in arb.decisions]   # the guesses count


def test_greedy_frozen_learner_chooses_by_the_winners_q(tmp_path):
    session, out = learn(tmp_path)
    final = session.learners["Drive"].learner
    out.write_text(out.read_text().replace("; e_bar =", "; greedy = true; e_bar ="))
    program = api.load(str(out))
    assert program.linked.learners[0].greedy()
    frozen = program.bind("cart", seed=11, log=None)
    arb = frozen.learners["Drive"]
    arb.decisions = []
    frozen.run(120)
    assert [k for _, k in arb.decisions] == [greedy(final, obs) for obs, _ in arb.decisions]
    every = [np.array([(k >> b) & 1 for b in range(3)], dtype=bool) for k in range(8)]
    assert [greedy(arb.learner, obs) for obs in every] == [greedy(final, obs) for obs in every]


def test_greedy_needs_a_frozen_learner():
    with pytest.raises(PCBLError) as exc:
        check_text(CART.replace("mu = 300", "mu = 300; greedy = true"))
    assert "`greedy = true` is for a frozen learner" in exc.value.render()


@pytest.mark.parametrize("params", ["", "  parameters { }\n",
                                    "  parameters {\n    gamma = 0.5\n    e_bar = 3.0\n  }\n"])
def test_export_writes_e_bar_into_any_parameters_block(tmp_path, params):
    text = CART.replace("  parameters { gamma = 0.5; eta = 4; tau = 5; mu = 300 }\n", params)
    src = tmp_path / "drive.pcbl"
    src.write_text(text)
    session = api.load(str(src)).bind("cart", seed=2, log=None)
    session.run(40)
    learned = session.learned_program(str(tmp_path / "out.pcbl"))
    (tmp_path / "out.pcbl").write_text(learned)
    (spec,) = api.load(str(tmp_path / "out.pcbl")).linked.learners
    assert spec.e_bar() == session.learners["Drive"].learner.e_bar and learned.count("e_bar") == 1


def test_frozen_learner_cannot_learn_again(tmp_path):
    from pcbl.cli.learn import learn as learn_command
    from pcbl.cli.usage import UsageError

    _, out = learn(tmp_path)
    with pytest.raises(UsageError, match="frozen"):
        learn_command(api.load(str(out)), "cart", {}, 10, 0, str(tmp_path / "x.pcbl"), None)


def test_cli_learn_writes_a_program_that_runs(tmp_path, capsys):
    import json

    from pcbl.cli.commands import main

    src = tmp_path / "drive.pcbl"
    src.write_text(CART)
    out = tmp_path / "learned.pcbl"
    assert main(["learn", str(src), "--slices", "100", "--seed", "1", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["learners"]["Drive"]["decisions"] == 50 and summary["out"] == str(out)
    assert summary["final"]["slices"] == 100 and summary["final"]["distance"] == summary["distance"]
    assert main(["run", str(out), "--slices", "20", "--json"]) == 0
    assert main(["learn", str(out), "--out", str(tmp_path / "y.pcbl")]) == 2


def test_learned_genghis_gait_runs_deterministically(tmp_path, compiled):
    program = compiled("controllers/genghis/learned_gait.pcbl")
    (spec,) = program.linked.learners
    assert spec.features[:1] + spec.features[6:7] == ("in_air[1]", "advanced[1]")
    assert len(spec.features) == 12 and blocks.action_space(spec).n_combinations == 18   # section 6.4.4
    assert len(spec.rules) == 48 and {r.q for r in spec.rules} == {-50.0}   # the safety rules
    runs = []
    for _ in range(2):
        session = program.bind("genghis", seed=4, log=None)
        session.run(60)
        runs.append((session.summary(), rule_lines(spec.features, spec.motors,
                                                   session.learners["Gait"].learner)))
        assert session.faults == [] and session.learners["Gait"].decided > 5
    assert runs[0] == runs[1]
    (tmp_path / "learned.pcbl").write_text(session.learned_program(str(tmp_path / "learned.pcbl")))
    learned = api.load(str(tmp_path / "learned.pcbl"))      # the include path was rewritten
    assert learned.linked.learners[0].frozen and "Step[6]" in learned.instances


@pytest.mark.slow
def test_learned_genghis_gait_walks_when_exported(tmp_path, compiled):
    """`pcbl learn` for 1500 slices, then a frozen run of the export as long as the
    learner's `final` window: it walks about as far as the learner did at the end
    (here it has found the tripod gait), more than half as far as tripod.pcbl, and
    falls no more than while learning (never: the safe actions of section 6.4.4)."""
    from pcbl.cli.learn import FINAL_SLICES
    from pcbl.cli.learn import learn as learn_command

    program = compiled("controllers/genghis/learned_gait.pcbl")
    out = str(tmp_path / "learned.pcbl")
    _, summary = learn_command(program, "genghis", {}, 1500, 1, out, None)
    assert summary["falls"] == 0 and summary["final"]["slices"] == FINAL_SLICES
    frozen = api.load(out).bind("genghis", seed=1, log=None)
    frozen.run(FINAL_SLICES)
    tripod = compiled("controllers/genghis/tripod.pcbl").bind("genghis", seed=1, log=None)
    tripod.run(FINAL_SLICES)
    walked = frozen.summary()["distance"]
    assert walked >= 0.75 * summary["final"]["distance"] > 0
    assert walked > 0.5 * tripod.summary()["distance"] > 0
    assert frozen.summary()["falls"] <= summary["falls"]


def test_learner_in_an_included_file_cannot_be_exported(tmp_path):
    (tmp_path / "inner.pcbl").write_text(CART)
    (tmp_path / "top.pcbl").write_text('robot cart\ninclude "inner.pcbl"\n')
    session = api.load(str(tmp_path / "top.pcbl")).bind("cart", log=None)
    session.run(4)
    with pytest.raises(ValueError, match="must be in"):
        session.learned_program(str(tmp_path / "out.pcbl"))


def test_an_include_path_with_a_quote_and_a_newline_stays_a_path(tmp_path):
    """Issue 10, class 7: the exporter writes include paths as PCBL string literals, so
    a folder name with `"` and a newline cannot become PCBL code in the learned file."""
    odd = tmp_path / 'lib"\nbehavior Evil { on start { log "pwned" } }\n#'
    odd.mkdir()
    (odd / "consts.pcbl").write_text("const LIMIT = 6.0\n")
    src = tmp_path / "drive.pcbl"
    src.write_text(f'include {string_literal(odd.name + "/consts.pcbl")}\n' + CART)
    session = api.load(str(src)).bind("cart", seed=3, log=None)
    session.run(20)
    out = tmp_path / "out" / "learned.pcbl"
    out.parent.mkdir()
    out.write_text(session.learned_program(str(out)))
    learned = api.load(str(out))
    assert "Evil" not in learned.instances and learned.instances == session.program.instances
