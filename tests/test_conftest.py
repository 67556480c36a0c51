"""The shared helpers of conftest.py do what the tests rely on: a golden file is never
written by a test that compares with it unless asked, the robot registry is restored
after each test, and a compiled program is not changed by running it."""
from __future__ import annotations

import subprocess
import sys
from xml.etree import ElementTree

import pytest
from conftest import CONTROLLERS, ROOT, UPDATE_GOLDEN, check_golden

# -- check_golden -----------------------------------------------------------------------

@pytest.fixture
def golden(tmp_path, monkeypatch):
    """A golden file holding "expected\\n", and no PCBL_UPDATE_GOLDEN in the environment."""
    monkeypatch.delenv(UPDATE_GOLDEN, raising=False)
    path = tmp_path / "case.out"
    path.write_text("expected\n", encoding="utf-8")
    return path


def test_a_matching_output_passes(golden):
    check_golden("expected\n", golden)
    assert golden.read_text() == "expected\n"


def test_a_different_output_fails_and_leaves_the_golden_alone(golden):
    with pytest.raises(AssertionError, match="differs from"):
        check_golden("regressed\n", golden)
    assert golden.read_text() == "expected\n"


@pytest.mark.parametrize("new", [False, True])
def test_a_missing_golden_fails_and_is_not_written(golden, new):
    missing = golden.with_name("missing.out")
    with pytest.raises(pytest.fail.Exception, match="missing.out is missing"):
        check_golden("anything\n", missing, new=new)
    assert not missing.exists()


def test_update_rewrites_an_existing_golden(golden, monkeypatch):
    monkeypatch.setenv(UPDATE_GOLDEN, "1")
    with pytest.warns(UserWarning, match="wrote .*case.out"):
        check_golden("changed\n", golden)
    assert golden.read_text() == "changed\n"


def test_update_does_not_create_a_golden_not_named_as_new(golden, monkeypatch):
    monkeypatch.setenv(UPDATE_GOLDEN, "1")
    missing = golden.with_name("missing.out")
    with pytest.raises(pytest.fail.Exception, match="new=True"):
        check_golden("regressed\n", missing)
    assert not missing.exists()


def test_update_creates_a_golden_named_as_new(golden, monkeypatch):
    monkeypatch.setenv(UPDATE_GOLDEN, "1")
    new = golden.with_name("new.out")
    with pytest.warns(UserWarning, match="wrote .*new.out"):
        check_golden("first\n", new, new=True)
    assert new.read_text() == "first\n"


def test_only_the_value_1_updates(golden, monkeypatch):
    monkeypatch.setenv(UPDATE_GOLDEN, "yes")
    with pytest.raises(AssertionError):
        check_golden("changed\n", golden)
    assert golden.read_text() == "expected\n"


# -- the golden tests and the registry, in a session of their own ------------------------

REGISTRY_TESTS = """
import pcbl
from sim2d import registry
from sim2d.robot import RobotSpec, Signal

SPEC = RobotSpec("leaky", sensors=(Signal("s", "bool"),), motors=())


def test_1_registers():
    pcbl.register_robot(SPEC)
    assert registry.robot_spec("leaky") is SPEC


def test_2_does_not_see_it():
    assert registry.robot_spec("leaky") is None and "leaky" not in registry.names()
    assert {"cart", "genghis", "none"} <= set(registry.names())
"""


@pytest.fixture(scope="module")
def inner_session(tmp_path_factory) -> dict[str, str | None]:
    """One pytest session in a subprocess (so that its imports and registrations stay
    there), in a copy of this suite's conftest.py with: test_afsm.py and its golden
    fixtures, one golden (step.afsm) deleted; and two tests of the robot registry, run
    in the order written.  Returns the failure message of each test, None if it passed."""
    root = tmp_path_factory.mktemp("inner")
    golden = root / "tests" / "golden" / "afsm"
    golden.mkdir(parents=True)
    for name in ("conftest.py", "test_afsm.py"):
        (root / "tests" / name).write_text((ROOT / "tests" / name).read_text())
    (root / "tests" / "test_registry.py").write_text(REGISTRY_TESTS)
    for path in (ROOT / "tests" / "golden" / "afsm").iterdir():
        if path.name != "step.afsm":
            (golden / path.name).write_bytes(path.read_bytes())
    report = root / "report.xml"
    subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q",
                    f"--junitxml={report}", "-k", "golden_dump or test_registry",
                    "tests/test_afsm.py", "tests/test_registry.py"],
                   cwd=root, capture_output=True, text=True, timeout=300)
    outcomes = {}
    for case in ElementTree.parse(report).iter("testcase"):
        problem = case.find("failure")
        if problem is None:
            problem = case.find("error")
        outcomes[case.get("name")] = None if problem is None else problem.get("message")
    assert not (golden / "step.afsm").exists()          # nothing wrote it back
    return outcomes


@pytest.mark.slow
def test_the_golden_tests_fail_on_a_deleted_golden(inner_session):
    golden = {name: failure for name, failure in inner_session.items()
              if name.startswith("test_golden_dump")}
    assert sorted(golden) == [f"test_golden_dump[{stem}]"
                              for stem in ("branches", "include", "learner", "step")]
    assert "golden file tests/golden/afsm/step.afsm is missing" in golden.pop(
        "test_golden_dump[step]")
    assert set(golden.values()) == {None}                # the others still pass


@pytest.mark.slow
def test_a_registered_robot_is_gone_in_the_next_test(inner_session):
    assert inner_session["test_1_registers"] is None
    assert inner_session["test_2_does_not_see_it"] is None


# -- compiled programs are shared ------------------------------------------------------------

def _fingerprint(program) -> tuple:
    """What a run could change in a Program: its checked program, AFSMs, generated
    source, and the generated module's names and non-function values."""
    from pcbl.compile.afsm import dump

    namespace = program.compiled.namespace
    values = {k: repr(v) for k, v in namespace.items() if not callable(v) and k != "__builtins__"}
    return (repr(program.linked), dump(program.afsm), program.compiled.python_source,
            sorted(namespace), values)


def _run(program) -> tuple:
    session = program.bind("genghis", seed=4, log=None)
    session.run(60)
    learned = {name: arbiter.learner.rules() for name, arbiter in session.learners.items()}
    return session.summary(), session.sensors, repr(learned), session.logs, session.faults


@pytest.mark.parametrize("name", ["genghis.pcbl", "learned_gait.pcbl"])
def test_running_a_program_does_not_change_it(name):
    """Why conftest.compiled may share a Program between tests: binding and running
    it (learning, for learned_gait.pcbl) leaves it as loaded, and a second run of it
    is the first again."""
    import pcbl

    program = pcbl.load(CONTROLLERS / "genghis" / name)
    loaded = _fingerprint(program)
    first = _run(program)
    assert _fingerprint(program) == loaded
    assert _run(program) == first
    assert _fingerprint(program) == loaded


def test_compiled_programs_are_cached_per_path_and_layer(compiled):
    genghis = compiled("controllers/genghis/genghis.pcbl")
    assert compiled(CONTROLLERS / "genghis" / "genghis.pcbl") is genghis   # same file
    legs = compiled("controllers/genghis/genghis.pcbl", upto="legs")
    assert legs is compiled("controllers/genghis/genghis.pcbl", "legs") and legs is not genghis
    assert legs.layers == ["legs"] and genghis.layers[-1] == "path"
