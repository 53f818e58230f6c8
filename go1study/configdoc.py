"""Tables of config dataclasses: each field with its value and its docstring.

Config fields are documented by the string literal under each field (the
style of this package). Python keeps no such docstrings at run time, so we read
them from the class source with ``ast``; notebooks show them with
:func:`config_table`.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import textwrap

import pandas as pd


@functools.cache
def field_docs(cls: type) -> dict[str, str]:
    """The docstring of each field of dataclass ``cls`` (``""`` where a field has none), by field name.

    Inherited fields are included, base classes first.
    """
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise TypeError(f"cls must be a dataclass type, got {cls!r}")
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        except (OSError, TypeError):  # defined interactively: no source to read
            continue
        body = tree.body[0].body
        for node, nxt in zip(body, body[1:] + [None]):
            if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                doc = ""
                if isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant) \
                        and isinstance(nxt.value.value, str):
                    doc = inspect.cleandoc(nxt.value.value)
                docs[node.target.id] = doc
    return {f.name: docs.get(f.name, "") for f in dataclasses.fields(cls)}


def config_table(config) -> pd.DataFrame:
    """One row per field of a config dataclass (instance or class): ``field``, ``value``, ``doc``.

    Args:
        config: a dataclass instance (its values are shown) or class (its defaults are shown).
    """
    cls = config if isinstance(config, type) else type(config)
    docs = field_docs(cls)
    rows = []
    for f in dataclasses.fields(cls):
        if isinstance(config, type):
            if f.default is not dataclasses.MISSING:
                value = f.default
            elif f.default_factory is not dataclasses.MISSING:
                value = f.default_factory()
            else:
                value = None
        else:
            value = getattr(config, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            value = f"{type(value).__name__}(...)"
        rows.append({"field": f.name, "value": value, "doc": docs[f.name]})
    return pd.DataFrame(rows, columns=["field", "value", "doc"])
