"""Docstrings document: none over 30 lines, none about how the work was organized, tables they cite exist."""

from __future__ import annotations

import ast
import re

import pytest

from go1study.paths import REPO_ROOT

PACKAGE = REPO_ROOT / "go1study"
MODULES = sorted(p.relative_to(REPO_ROOT).as_posix() for p in PACKAGE.rglob("*.py"))
MAX_LINES = 30
#: Words about how the work was organized, not about the study.
OFF_TOPIC = re.compile(r"\b(sessions?|issues?)\b", re.IGNORECASE)
#: Modules known to break a rule, each with what is left to do; a fixed module must leave this list.
PENDING: dict[str, str] = {}


def _docstrings(source: str):
    """(name, line, text) of every docstring: module, class, function, and the string under a field."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=False)
            if doc is not None:
                yield getattr(node, "name", "<module>"), getattr(node, "lineno", 1), doc
            body = node.body
            for prev, nxt in zip(body, body[1:]):
                if isinstance(prev, (ast.Assign, ast.AnnAssign)) and isinstance(nxt, ast.Expr) \
                        and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str):
                    target = prev.target if isinstance(prev, ast.AnnAssign) else prev.targets[0]
                    yield ast.unparse(target), prev.lineno, nxt.value.value


def _params():
    for m in MODULES:
        marks = [pytest.mark.xfail(strict=True, reason=PENDING[m])] if m in PENDING else []
        yield pytest.param(m, marks=marks, id=m)


def test_the_scan_sees_every_kind_of_docstring():
    src = '"""m"""\nclass A:\n    """a"""\n    x: int = 1\n    """x"""\n    def f(self):\n        """f"""\n'
    assert [(n, d) for n, _, d in _docstrings(src)] == [("<module>", "m"), ("A", "a"), ("x", "x"), ("f", "f")]
    assert len(MODULES) > 20


@pytest.mark.parametrize("module", list(_params()))
def test_docstrings_are_short_and_on_topic(module):
    source = (REPO_ROOT / module).read_text()
    long = [(n, line, len(d.splitlines())) for n, line, d in _docstrings(source) if len(d.splitlines()) > MAX_LINES]
    assert long == [], f"{module}: docstrings over {MAX_LINES} lines (name, line, lines); move measurements " \
                       f"to a table under data/ablations/ (python -m go1study.ablations write)"
    off = [f"line {i}: {text.strip()}" for i, text in enumerate(source.splitlines(), 1) if OFF_TOPIC.search(text)]
    assert off == [], f"{module} speaks of how the work was organized, not of the study"


def test_cited_ablation_tables_exist():
    cited = {m: set(re.findall(r"data/ablations/([\w-]+\.csv)", (REPO_ROOT / m).read_text())) for m in MODULES}
    assert set().union(*cited.values()), "no docstring points to an ablation table"
    missing = {m: sorted(c for c in cs if not (REPO_ROOT / "data" / "ablations" / c).is_file())
               for m, cs in cited.items()}
    assert {m: c for m, c in missing.items() if c} == {}
