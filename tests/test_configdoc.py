"""Config dataclasses document every field; the notebooks show those docs with config_table."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import go1study
from go1study import configdoc, runner
from go1study import env as go1env
from go1study import model as go1

MODULES = sorted(m.name for m in pkgutil.walk_packages(go1study.__path__, "go1study.", onerror=lambda name: None))


def config_classes() -> list[type]:
    """Every frozen dataclass defined in go1study: the package's configs (and its frozen records)."""
    found = []
    for name in MODULES:
        module = importlib.import_module(name)
        found += [c for _, c in inspect.getmembers(module, inspect.isclass)
                  if c.__module__ == name and dataclasses.is_dataclass(c) and c.__dataclass_params__.frozen]
    return found


def test_discovery_finds_the_configs_of_every_concern():
    from go1study import planner, rl

    found = config_classes()
    for cls in (go1.ModelConfig, go1.SceneConfig, runner.Scenario, runner.Push, go1env.RewardConfig,
                go1env.PushConfig, go1env.EnvConfig, planner.PlannerConfig, rl.PPOConfig):
        assert cls in found, cls


@pytest.mark.parametrize("module", MODULES)
def test_every_field_of_every_config_has_a_docstring(module):
    classes = [c for c in config_classes() if c.__module__ == module]
    undocumented = {c.__name__: [name for name, doc in configdoc.field_docs(c).items() if not doc] for c in classes}
    assert {k: v for k, v in undocumented.items() if v} == {}
    for c in classes:
        assert list(configdoc.field_docs(c)) == [f.name for f in dataclasses.fields(c)]


def test_field_docs_reports_a_missing_docstring():
    @dataclasses.dataclass(frozen=True)
    class Half:
        documented: int = 1
        """A field with a docstring."""
        bare: int = 2

    assert configdoc.field_docs(Half) == {"documented": "A field with a docstring.", "bare": ""}


def test_config_table_of_an_instance_and_a_class():
    table = configdoc.config_table(go1env.RewardConfig(gait=0.0))
    assert list(table.columns) == ["field", "value", "doc"]
    assert table.set_index("field").loc["gait", "value"] == 0.0
    defaults = configdoc.config_table(go1.SceneConfig).set_index("field")
    assert defaults.loc["foot_friction", "value"] == 0.6
    assert "friction" in defaults.loc["foot_friction", "doc"].lower()
    nested = configdoc.config_table(runner.Scenario()).set_index("field")
    assert nested.loc["scene", "value"] == "SceneConfig(...)"
