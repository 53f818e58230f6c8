"""Config dataclasses document every field; the notebooks show those docs with config_table."""

from __future__ import annotations

import dataclasses

import pytest

from go1study import configdoc, runner
from go1study import env as go1env
from go1study import model as go1

DOCUMENTED = [go1.ModelConfig, go1.SceneConfig, runner.Scenario, runner.Push, go1env.RewardConfig, go1env.PushConfig]


@pytest.mark.parametrize("cls", DOCUMENTED, ids=lambda c: c.__name__)
def test_every_field_has_a_docstring(cls):
    docs = configdoc.field_docs(cls)
    assert list(docs) == [f.name for f in dataclasses.fields(cls)]
    assert [name for name, doc in docs.items() if not doc] == []


def test_config_table_of_an_instance_and_a_class():
    table = configdoc.config_table(go1env.RewardConfig(gait=0.0))
    assert list(table.columns) == ["field", "value", "doc"]
    assert table.set_index("field").loc["gait", "value"] == 0.0
    defaults = configdoc.config_table(go1.SceneConfig).set_index("field")
    assert defaults.loc["foot_friction", "value"] == 0.6
    assert "friction" in defaults.loc["foot_friction", "doc"].lower()
    nested = configdoc.config_table(runner.Scenario()).set_index("field")
    assert nested.loc["scene", "value"] == "SceneConfig(...)"
