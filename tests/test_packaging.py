"""The set-up files agree with each other: pins, the two README commands, CI, the notebooks' shape."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest
import yaml

from go1study import fastmode, paths

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

ROOT = paths.REPO_ROOT
PIN = re.compile(r"^([A-Za-z0-9_.\-]+)==([^\s;]+)$")


def _normalize(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _pins(requirements: list[str], where: str) -> dict[str, str]:
    pins = {}
    for req in requirements:
        m = PIN.match(req.strip())
        assert m, f"{where}: {req!r} is not pinned as name==version"
        pins[_normalize(m.group(1))] = m.group(2)
    return pins


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_environment_yml_lists_the_pyproject_pins():
    project = _pyproject()["project"]
    expected = _pins(project["dependencies"], "pyproject dependencies")
    for extra, reqs in project.get("optional-dependencies", {}).items():
        expected.update(_pins(reqs, f"pyproject extra {extra}"))
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    pip_sections = [d["pip"] for d in env["dependencies"] if isinstance(d, dict) and "pip" in d]
    assert len(pip_sections) == 1, "environment.yml needs exactly one pip: section"
    listed = [r for r in pip_sections[0] if not r.startswith("-e")]
    assert _pins(listed, "environment.yml") == expected
    assert "-e ." in pip_sections[0], "environment.yml must install the package itself"


def test_environment_yml_python_satisfies_requires_python():
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    python = next(d for d in env["dependencies"] if isinstance(d, str) and d.startswith("python="))
    major, minor = (int(p) for p in python.split("=")[1].split(".")[:2])
    low = re.match(r">=(\d+)\.(\d+)", _pyproject()["project"]["requires-python"])
    assert (major, minor) >= (int(low.group(1)), int(low.group(2)))


def test_makefile_installs_the_pinned_torch_before_the_rest():
    text = (ROOT / "Makefile").read_text()
    torch_pin = next(r for r in _pyproject()["project"]["dependencies"] if r.startswith("torch=="))
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    # What make itself reads as $(TORCH), the requirement the venv recipe installs first.
    out = subprocess.run(["make", "-s", "-f", "Makefile", "-f", "-", "print-torch"], cwd=ROOT, text=True,
                         input="print-torch:\n\t@echo $(TORCH)\n", capture_output=True, timeout=60, check=True)
    assert out.stdout.strip() == torch_pin
    recipe = text[text.index("$(STAMP):"):]
    assert '$(PY) -m pip install "$(TORCH)"' in recipe
    editable = re.search(r"-e '\.\[([a-z,]+)\]'", recipe)
    assert editable, "the venv recipe must install the package with its extras: pip install -e '.[...]'"
    assert recipe.index("$(TORCH)") < editable.start()
    extras = set(editable.group(1).split(","))
    assert {"tune", "book"} <= extras <= set(_pyproject()["project"]["optional-dependencies"])
    assert torch_pin.startswith("torch==2.13.0")


def test_readme_shows_exactly_the_two_commands():
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```(?:bash|sh|shell)?\n(.*?)```", readme, flags=re.S)
    assert blocks, "README has no code block"
    quick = [line.strip() for line in blocks[0].splitlines() if line.strip() and not line.strip().startswith("#")]
    assert quick == ["make study", "make test"]


def test_ci_runs_the_readme_test_command():
    script = (ROOT / ".ci" / "run").read_text()
    assert script.startswith("#!/usr/bin/env bash") and "set -euo pipefail" in script
    commands = [line.strip() for line in script.splitlines()
                if line.strip() and not line.strip().startswith(("#", "set ", "cd "))]
    # Before it, only the installs of system packages that tests need (Chromium for the browser test).
    assert commands[-1] == "make test"
    assert [c for c in commands if c.split()[0] == "make"] == ["make test"]


NOTEBOOKS = sorted(paths.NOTEBOOK_DIR.glob("[0-9][0-9]_*.py"))


def test_the_notebooks_exist():
    names = {p.stem for p in NOTEBOOKS}
    expected = {"00_model_loading", "01_environment", "02_ppo_training", "03_ppo_evaluation", "04_mpc_planner",
                "05_mpc_tuning", "07_standardized_task", "08_pushes", "09_max_push", "10_cost_of_transport",
                "11_terrain", "12_failure_recovery", "13_results"}
    assert expected <= names, f"missing notebooks: {sorted(expected - names)}"
    numbers = [name[:2] for name in names]
    assert len(numbers) == len(set(numbers)), f"two notebooks share a number: {sorted(names)}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_fast_mode_only_picks_parameters(path):
    import re

    text = path.read_text()
    assert not re.search(r"\bif\s+(not\s+)?FAST\b", text), "pick values with fastmode.pick; do not branch on FAST"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_has_a_parameters_cell_first_and_uses_fast_mode(path):
    import jupytext

    nb = jupytext.read(path)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert nb.cells[0].cell_type == "markdown", "open with what the reader will learn"
    assert "parameters" in code[0].metadata.get("tags", []), "the first code cell must be tagged parameters"
    assert "fastmode.pick(" in code[0].source or "fastmode.is_fast()" in code[0].source, \
        "the parameters cell picks its values with fastmode"
    # The exercises' worked answers (cells tagged solution) follow the Try it section.
    story = [c for c in nb.cells if "solution" not in c.metadata.get("tags", [])]
    assert any("Try it" in c.source for c in story[-3:]), "end with a 'Try it' section"


def test_fast_mode_switch(monkeypatch):
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    assert fastmode.is_fast() and fastmode.pick(10, 1) == 1
    monkeypatch.setenv("GO1STUDY_FAST", "0")
    assert not fastmode.is_fast() and fastmode.pick(10, 1) == 10
    monkeypatch.delenv("GO1STUDY_FAST")
    assert not fastmode.is_fast()


def test_paths_do_not_depend_on_the_working_directory(tmp_path, monkeypatch):
    before = (paths.REPO_ROOT, paths.output_dir(), paths.cache_dir())
    monkeypatch.chdir(tmp_path)
    assert (paths.REPO_ROOT, paths.output_dir(), paths.cache_dir()) == before
    assert (paths.REPO_ROOT / "go1study" / "__init__.py").is_file()


def test_cache_dir_separates_fast_from_full(monkeypatch, tmp_path):
    monkeypatch.setenv("GO1STUDY_CACHE", str(tmp_path))
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    fast = paths.cache_dir()
    monkeypatch.setenv("GO1STUDY_FAST", "")
    assert fast != paths.cache_dir() and fast.parent == tmp_path
