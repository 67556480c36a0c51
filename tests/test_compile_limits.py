"""What the checker accepts, the compiler compiles (issue 10, classes 2, 4, 7, 9): a
program beyond what Python can compile, or beyond what compiles in seconds, is a
located error of ``check``, and the largest program allowed compiles and runs.  Also
the diagnostics themselves: linear in their number, capped, and never raw control
characters on the terminal."""
from __future__ import annotations

import time

import pytest

import pcbl
from pcbl.core import limits
from pcbl.core.source import (HINT_CANDIDATES, SHOWN_DIAGNOSTICS, Diagnostic, PCBLError, Source,
                              Span, error, nearest_name, render_diagnostics, warning)
from pcbl.core.values import INT_MAX
from pcbl.lang import checker, compiled_size, loader, parser


def errors_of(text: str) -> list[Diagnostic]:
    with pytest.raises(PCBLError) as info:
        checker.check_text(text, "t.pcbl")
    return [d for d in info.value.diagnostics if d.is_error]


def the_error(text: str) -> Diagnostic:
    (found,) = errors_of(text)
    return found


def runs(text: str, slices: int = 3) -> pcbl.Session:
    session = pcbl.loads(text, path="t.pcbl").bind(None, log=None)
    session.run(slices)
    assert session.faults == [], session.faults
    return session


def start_rule(body: str) -> str:
    return f"behavior B {{\n register r: int = 0\n on start {{\n{body}\n }}\n}}\n"


def whenever_rule(body: str) -> str:
    return f"behavior B {{\n register r: int = 0\n whenever true {{\n{body}\n }}\n}}\n"


# -- literals (class 4) --------------------------------------------------------------

@pytest.mark.parametrize("digits", ["9" * 5000, "9" * 4000, "9223372036854775808",
                                    "0" * 5000 + "9223372036854775808"])
def test_an_int_literal_beyond_64_bits_is_an_error_at_it(digits):
    # 5000 digits made Python's int() raise (exit 3); 20 digits compiled to a big int.
    found = the_error(start_rule(f" r = {digits}"))
    assert found.span.line == 4 and found.span.column == 6
    assert f"larger than {INT_MAX}" in found.message


def test_the_largest_int_literal_is_allowed():
    assert runs(start_rule(f" r = {INT_MAX}\n r = -{INT_MAX} - 1")).register("B", "r") == -INT_MAX - 1


def test_a_float_literal_that_overflows_is_an_error():
    found = the_error(start_rule(" log 1e999"))
    assert "float is too large" in found.message and found.span.column == 6


# -- constant arithmetic (class 2) -----------------------------------------------------

def test_repeated_squaring_of_a_constant_is_an_error_not_a_hang():
    consts = "const a = 10 ** 18\n" + "".join(
        f"const a{i + 1} = a{i or ''} * a{i or ''}\n".replace("a0", "a") for i in range(40))
    start = time.perf_counter()
    found = errors_of(consts + start_rule(" log a40"))
    assert time.perf_counter() - start < 2
    assert found[0].message.startswith("integer overflow") and found[0].span.line == 2


@pytest.mark.parametrize("expr", ["2 ** 62 + 2 ** 62", "-(2 ** 62) * 4", "abs(-9223372036854775807 - 1)",
                                  "10 ** 30", "2 ** 63"])
def test_a_constant_int_outside_64_bits_is_an_error(expr):
    assert the_error(f"const X = {expr}\n" + start_rule(" log X")).message.startswith(
        "integer overflow")


def test_a_constant_at_the_ends_of_the_int_range_is_allowed():
    linked = checker.check_text("const A = 2 ** 62 - 1 + 2 ** 62\nconst B = -A - 1\n"
                                + start_rule(" log A, B"))
    assert linked.constants == {"A": INT_MAX, "B": -INT_MAX - 1}


@pytest.mark.parametrize("head", ["every 10**30 { r = 1 }", "on start { start t 10**30 }",
                                  "whenever true { wait 10**30 }"])
def test_a_duration_beyond_the_int_range_is_an_error(head):
    # `every 10**30` passed the checker and faulted at run time (class 9).
    found = the_error(f"behavior B {{\n register r: int = 0\n timer t\n {head}\n}}\n")
    assert found.message.startswith("integer overflow") and found.span.line == 4


# -- nesting that Python cannot compile (class 4) ---------------------------------------

def nested_fors(n: int) -> str:
    return start_rule("".join(f"for i{k} in 0..0 {{\n" for k in range(n)) + "r = r + 1\n"
                      + "}\n" * n)


def test_for_loops_nested_beyond_the_limit_are_an_error_at_the_first_too_deep():
    # 21 made Python's compile() fail: "too many statically nested blocks".
    found = the_error(nested_fors(limits.MAX_FOR_NESTING + 5))
    assert f"nest more than {limits.MAX_FOR_NESTING} deep" in found.message
    assert found.span.line == 4 + limits.MAX_FOR_NESTING


def test_the_deepest_for_nesting_allowed_compiles_and_runs():
    assert runs(nested_fors(limits.MAX_FOR_NESTING)).register("B", "r") == 1


def elif_chain(branches: int) -> str:
    return start_rule(" if r == 0 { r = 1 }\n" + "".join(
        f" elif r == {i} {{ r = {i + 1} }}\n" for i in range(1, branches)))


def test_an_elif_chain_too_long_to_compile_is_an_error_at_its_rule():
    # 3,000 branches: RecursionError in Python's compiler (exit 3).
    found = the_error(elif_chain(3000))
    assert found.span.line == 3
    assert f"would nest 3002 levels deep (the limit is {limits.MAX_RULE_DEPTH})" in found.message


@pytest.mark.slow
def test_the_longest_elif_chain_allowed_compiles_and_runs():
    assert runs(elif_chain(limits.MAX_RULE_DEPTH - 3)).register("B", "r") == 1
    assert errors_of(elif_chain(limits.MAX_RULE_DEPTH - 1))


def waits(n: int) -> str:
    return whenever_rule(" wait 1\n r = r + 1\n" * n)


def test_too_many_waits_in_a_rule_is_an_error():
    # 1,000 waits: RecursionError in the lowering (exit 3).
    assert "levels deep" in the_error(waits(limits.MAX_RULE_DEPTH)).message


@pytest.mark.slow
def test_the_most_waits_allowed_compile_and_run():
    assert runs(waits(limits.MAX_RULE_DEPTH - 3), slices=5).register("B", "r") == 4


def test_the_lowering_of_a_long_chain_of_waits_does_not_recurse():
    from pcbl.compile import afsm

    text = waits(limits.MAX_RULE_DEPTH - 3)
    linked = checker.check_text(text)
    (instance,) = afsm.lower(linked).instances
    (machine,) = instance.machines
    assert len(machine.states) == limits.MAX_RULE_DEPTH - 1


def ifs_that_wait(n: int, *, elif_: bool = False) -> str:
    arm = " if r == 1 { wait 1 } elif r == 2 { r = 3 } else { r = 4 }\n" if elif_ else \
        " if r > 0 { wait 1 }\n r = r + 1\n"
    return whenever_rule(arm * n)


def test_code_copied_after_ifs_that_wait_nests_too_deep_for_python():
    # 100 such ifs: IndentationError ("too many levels of indentation") at compile().
    found = the_error(ifs_that_wait(100))
    assert f"would nest 101 blocks deep (the limit is {limits.MAX_NESTING})" in found.message


def test_the_deepest_copies_allowed_compile_and_run():
    assert compiled_size.rule_shape(parser.parse(ifs_that_wait(63)).decls[0].members[1].body) \
        .blocks == limits.MAX_NESTING
    runs(ifs_that_wait(63))


def test_code_copied_into_branches_exponentially_is_refused_before_it_is_made():
    # 25 ifs with two branches that do not wait: 2**25 copies; `run` hung.
    start = time.perf_counter()
    found = the_error(ifs_that_wait(25, elif_=True))
    assert time.perf_counter() - start < 2
    assert f"more than {limits.MAX_PROGRAM_NODES} nodes of code" in found.message


# -- program size (class 2) ----------------------------------------------------------------

def replicated(instances: int, statements: int = 45) -> str:
    body = "\n".join(f"  r = r + {i}" for i in range(statements))
    return (f"behavior B[i in 1..{instances}] {{\n register r: int = 0\n every 1 {{\n{body}\n"
            " }\n}\n")


def test_replication_times_statements_beyond_the_limit_is_an_error_at_the_behavior():
    # 10,000 instances of a 200-line behavior: `check` passed, `run` hung.
    found = the_error(replicated(10_000, 200))
    assert found.span.line == 1
    assert "`B` has 807 times 10000 instances" in found.message


def test_just_beyond_the_size_limit_is_an_error():
    per_instance = 187              # 45 statements of 4 nodes, the rule and its states, the register
    most = limits.MAX_PROGRAM_NODES // per_instance
    checker.check_text(replicated(most))
    assert "nodes of code" in the_error(replicated(most + 1)).message


@pytest.mark.slow
def test_the_largest_program_allowed_compiles_in_seconds():
    start = time.perf_counter()
    runs(replicated(limits.MAX_PROGRAM_NODES // 187), slices=1)
    assert time.perf_counter() - start < 15


# -- replication values (classes 4 and 7) ------------------------------------------------------

def test_a_behavior_replicated_over_maps_is_an_error():
    # Exit 1 with "internal error in the checker: TypeError: unhashable type".
    found = the_error("behavior B[m in [{1: 2}, {3: 4}]] {\n register r: int = 0\n}\n")
    assert found.message == "a map cannot be a replication value of `B`"
    assert found.span.column == 17


def test_instance_names_escape_what_would_forge_a_line():
    text = ('behavior B[m in ["a\\nt=0 B: forged", "b\u202ec", "x\x1b[31m"]] {\n'
            ' every 1 { log "hi" }\n}\n')
    session = pcbl.loads(text).bind(None, log=None)
    session.run(1)
    assert session.logs == ["t=0 B[a\\nt=0 B: forged]: hi", "t=0 B[b\\u202ec]: hi",
                            "t=0 B[x\\x1b[31m]: hi"]


def test_replication_values_that_would_name_one_instance_twice_are_an_error():
    found = the_error('behavior B[m in [1, "1"]] {\n register r: int = 0\n}\n')
    assert found.message == 'the replication values 1 and "1" would both name the instance `B[1]`'


# -- diagnostics (classes 2 and 7) ---------------------------------------------------------------

def test_source_lines_are_split_once():
    source = Source("big.pcbl", "const A = 1\n" * 20_000)
    found = [warning(Span("big.pcbl", n, 7), "w") for n in range(1, 20_001)]
    start = time.perf_counter()
    text = "\n".join(d.render({"big.pcbl": source}) for d in found)
    assert time.perf_counter() - start < 1          # re-splitting took 5 s
    assert text.count("const A = 1") == 20_000


def test_diagnostics_shown_are_capped_errors_first():
    found = sorted([warning(Span("a.pcbl", n, 1), f"w{n}") for n in range(1, 150)]
                   + [error(Span("a.pcbl", 200, 1), "the error")])
    text = render_diagnostics(found)
    assert "the error" in text
    assert text.count(": warning: ") == SHOWN_DIAGNOSTICS - 1
    assert text.endswith("... and 50 more diagnostics not shown")
    assert str(PCBLError(found)).endswith("... and 50 more diagnostics not shown")


def test_a_hint_among_thousands_of_names_is_not_searched():
    assert nearest_name("cuont", ["count"]) == "count"
    assert nearest_name("cuont", ["count"] + [f"n{i}" for i in range(HINT_CANDIDATES)]) is None
    assert nearest_name("cuont", iter(["count"] + [f"n{i}" for i in range(HINT_CANDIDATES)])) is None


def test_unknown_names_among_many_constants_check_in_linear_time():
    text = "".join(f"const C{i} = nope{i}\n" for i in range(3000)) + start_rule(" log 1")
    start = time.perf_counter()
    assert len(errors_of(text)) == 3000
    assert time.perf_counter() - start < 3


@pytest.mark.parametrize("raw, shown", [
    ('log "\x1b[2J\u202eab", nope', 'log "\\x1b[2J\\u202eab", nope'),
    ("log nope # \x07\x1b]0;title", "log nope # \\x07\\x1b]0;title"),
])
def test_echoed_source_lines_escape_control_and_bidi_characters(raw, shown):
    found = the_error(start_rule(f" {raw}"))
    line, caret = found.render({"t.pcbl": Source("t.pcbl", start_rule(f" {raw}"))}).split("\n")[1:3]
    assert line == f"     {shown}"
    assert line.isprintable()
    assert caret.index("^") == line.index("nope")


def test_a_long_source_line_is_shown_around_the_caret():
    text = start_rule(" log [" + "1, " * 5000 + "nope" + ", 1" * 5000 + "]")
    found = the_error(text)
    line, caret = found.render({"t.pcbl": Source("t.pcbl", text)}).split("\n")[1:3]
    assert len(line) < 200 and line.startswith("    ...") and line.endswith("...")
    assert line[caret.index("^"):].startswith("nope")


def test_included_files_together_are_bounded(tmp_path, monkeypatch):
    monkeypatch.setattr(loader, "MAX_PROGRAM_BYTES", 120)
    for name in "abc":
        (tmp_path / f"{name}.pcbl").write_text(f'const {name.upper()} = "{"x" * 18}"\n')
    (tmp_path / "main.pcbl").write_text('include "a.pcbl"\ninclude "b.pcbl"\ninclude "c.pcbl"\n')
    with pytest.raises(PCBLError) as info:
        checker.check_file(str(tmp_path / "main.pcbl"))
    (found,) = info.value.diagnostics
    assert found.span.line == 3
    assert "more than 120 bytes together (144 with this one)" in found.message


def test_many_loops_over_long_ranges_check_in_a_second():
    # Each `for` typed its 100,000 elements one by one: 200 loops took 6 s to check.
    loops = "\n".join(f" for i{k} in 1..100000 {{ r = r + 1 }}" for k in range(200))
    start = time.perf_counter()
    checker.check_text(whenever_rule(loops))
    assert time.perf_counter() - start < 4


def test_pcbl_check_and_the_api_show_at_most_the_capped_number_of_warnings(tmp_path, capsys):
    from pcbl.cli import main

    consts = "".join(f"const unused_{i} = {i}\n" for i in range(SHOWN_DIAGNOSTICS + 50))
    text = consts + "behavior B {\n  whenever true { log 1 }\n}\n"
    path = tmp_path / "many.pcbl"
    path.write_text(text)
    assert main(["check", str(path)]) == 0
    err = capsys.readouterr().err
    assert err.count(": warning: ") == SHOWN_DIAGNOSTICS
    assert "... and 50 more diagnostics not shown" in err
    warnings = pcbl.loads(text).render_warnings()
    assert warnings.count(": warning: ") == SHOWN_DIAGNOSTICS
    assert warnings.endswith("... and 50 more diagnostics not shown")


def test_the_constant_comprehensions_of_a_program_share_one_budget():
    """Each of these is within MAX_COLLECTION; together (each `for` site evaluates its
    own collection, in two passes) they pass MAX_CONST_WORK: 200 of them took 40 s."""
    sites = limits.MAX_CONST_WORK // (2 * limits.MAX_COLLECTION) + 1
    loops = "".join(f"    for k{i} in [x for x in 1..{limits.MAX_COLLECTION}] {{ r = r + 1 }}\n"
                    for i in range(sites))
    text = "behavior B {\n  register r: int = 0\n  whenever true {\n" + loops + "  }\n}\n"
    with pytest.raises(PCBLError) as caught:
        pcbl.loads(text)
    assert "constant comprehensions compute more than 1000000 elements in all" in str(caught.value)
    one = loops.splitlines()[0]
    pcbl.loads("behavior B {\n  register r: int = 0\n  whenever true {\n" + one + "\n  }\n}\n")
