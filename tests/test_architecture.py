"""The architecture as tests: import-linter's layer contracts (pyproject.toml), no
import circles, no module reaching for another's private names, and AST visitors that
handle every node kind (docs/architecture.md)."""
from __future__ import annotations

import ast as python_ast
import subprocess
import sys
from pathlib import Path
from typing import get_args

import grimp
import pytest

from pcbl.compile import afsm, codegen
from pcbl.lang import ast, behaviors, consteval, typecheck
from pcbl.lang.visitor import MissingHandler, Visitor

ROOT = Path(__file__).resolve().parents[1]
EXPRESSIONS = get_args(ast.Expr)
STATEMENTS = get_args(ast.Stmt)


def test_import_linter_contracts_hold():
    lint = Path(sys.executable).with_name("lint-imports")
    result = subprocess.run([str(lint), "--config", str(ROOT / "pyproject.toml")],
                            cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph("pcbl", "sim2d", exclude_type_checking_imports=True,
                             cache_dir=None)        # no .grimp_cache in the working directory


def test_no_import_circles(graph):
    circles = sorted({tuple(sorted((m, d)))
                      for m in graph.modules
                      for d in graph.find_modules_directly_imported_by(m)
                      if graph.chain_exists(importer=d, imported=m)})
    assert circles == []


def test_sim2d_needs_nothing_from_pcbl(graph):
    assert not any(graph.chain_exists(importer=m, imported="pcbl")
                   for m in graph.modules if m.startswith("sim2d"))


def _private_imports() -> list[str]:
    found = []
    for path in sorted([*ROOT.joinpath("pcbl").rglob("*.py"), *ROOT.joinpath("sim2d").rglob("*.py")]):
        tree = python_ast.parse(path.read_text(encoding="utf-8"))
        modules = set()
        for node in python_ast.walk(tree):
            if isinstance(node, python_ast.ImportFrom) and (node.module or "").split(".")[0] in ("pcbl", "sim2d"):
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__"):
                        found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {alias.name}")
                    modules.add(alias.asname or alias.name)
            elif isinstance(node, python_ast.Import):
                modules.update((a.asname or a.name).split(".")[0] for a in node.names
                               if a.name.split(".")[0] in ("pcbl", "sim2d"))
        for node in python_ast.walk(tree):
            if (isinstance(node, python_ast.Attribute) and isinstance(node.value, python_ast.Name)
                    and node.value.id in modules and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value.id}.{node.attr}")
    return found


def test_no_module_imports_a_private_name_of_another():
    assert _private_imports() == []


# Every visitor, and the node kinds it must handle.  Code generation and the
# ``--emit afsm`` text see machines: waits are states by then (afsm.Goto), ifs that
# hold waits are afsm.Branch, names are afsm.Local or afsm.Const.
VISITORS = [
    (typecheck.ExprTyper, EXPRESSIONS),
    (consteval._Evaluator, EXPRESSIONS),
    (behaviors._Body, STATEMENTS),
    (afsm._ExprText, EXPRESSIONS + (afsm.Const, afsm.Local)),
    (afsm._StmtText, tuple(k for k in STATEMENTS
                           if k not in (ast.If, ast.For, ast.Wait, ast.WaitUntil))),
    (codegen._InstanceGen, EXPRESSIONS + (afsm.Const, afsm.Local) + tuple(
        k for k in STATEMENTS if k not in (ast.Wait, ast.WaitUntil)) + (afsm.Goto, afsm.Branch)),
]


@pytest.mark.parametrize("visitor, kinds", VISITORS, ids=lambda v: getattr(v, "__qualname__", ""))
def test_every_visitor_handles_every_node_kind(visitor, kinds):
    assert issubclass(visitor, Visitor)
    assert visitor.missing(kinds) == []


def test_a_node_kind_without_a_handler_fails_loudly():
    class Partial(Visitor):
        def _Literal(self, node):
            return node.value

    assert Partial().visit(ast.Literal(3)) == 3
    with pytest.raises(MissingHandler, match="Partial has no handler for Name nodes"):
        Partial().visit(ast.Name("x"))
    assert Partial.missing((ast.Literal, ast.Name)) == ["Name"]
