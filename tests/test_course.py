"""Course material: every Try-it exercise has a worked answer in cells tagged solution, and COURSE.md plans them."""

from __future__ import annotations

import re

import pytest

from go1study import paths

jupytext = pytest.importorskip("jupytext")

NOTEBOOKS = sorted(paths.NOTEBOOK_DIR.glob("[0-9][0-9]_*.py"))
TAG = "solution"
EXERCISE = re.compile(r"^(\d+)\. ", flags=re.M)


def _is_solution(cell) -> bool:
    return TAG in cell.metadata.get("tags", [])


def _try_it(nb):
    found = [i for i, c in enumerate(nb.cells) if c.cell_type == "markdown" and "## Try it" in c.source]
    return found[-1] if found else None


WITH_EXERCISES = [p for p in NOTEBOOKS if _try_it(jupytext.read(p)) is not None]


def test_the_notebooks_have_exercises():
    assert len(WITH_EXERCISES) >= len(NOTEBOOKS) - 1


@pytest.mark.parametrize("path", WITH_EXERCISES, ids=[p.stem for p in WITH_EXERCISES])
def test_every_exercise_has_a_worked_answer_right_after_it(path):
    nb = jupytext.read(path)
    at = _try_it(nb)
    after = nb.cells[at + 1:]
    assert after and all(_is_solution(c) for c in after), \
        "the cells after the Try it section are its solutions, tagged solution"
    code = [c for c in after if c.cell_type == "code"]
    assert code, "at least one solution cell runs the changed config"
    exercises = set(EXERCISE.findall(nb.cells[at].source))
    answered = set(EXERCISE.findall("\n".join(c.source for c in after if c.cell_type == "markdown")))
    assert exercises and exercises <= answered, f"exercises {sorted(exercises)}, answers {sorted(answered)}"
    # A solution explores; it never overwrites the study's shipped results.
    assert not any("write_results" in c.source for c in code)
    assert not any(_is_solution(c) for c in nb.cells[:at]), "solutions come after the exercises"


def test_course_plan_covers_every_notebook():
    course = (paths.REPO_ROOT / "COURSE.md").read_text()
    for path in NOTEBOOKS:
        assert path.stem in course, f"COURSE.md does not place {path.stem} in a session"
    sessions = re.findall(r"^### Session (\d+)", course, flags=re.M)
    assert sessions and sessions == [str(i) for i in range(1, len(sessions) + 1)]
    for word in ("fast mode", "full mode", "shipped"):
        assert word in course
