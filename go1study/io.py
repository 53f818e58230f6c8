"""Atomic writes, config serialization and config hashing.

Every result file is written to a temporary file in the same folder and then
renamed, so an interrupted run never leaves a half-written file behind.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import pandas as pd


def _atomic_write(path: Path, write, *, binary: bool = False) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with (os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", newline="")) as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    return _atomic_write(Path(path), lambda fh: fh.write(text))


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` (an image, say) to ``path`` atomically."""
    return _atomic_write(Path(path), lambda fh: fh.write(data), binary=True)


def atomic_write_csv(path: str | Path, frame: pd.DataFrame) -> Path:
    """Write ``frame`` (without its index) as CSV to ``path`` atomically."""
    return _atomic_write(Path(path), lambda fh: frame.to_csv(fh, index=False))


def config_to_dict(cfg: Any) -> Any:
    """A JSON-safe dict of a (nested) dataclass config; tuples become lists."""
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: config_to_dict(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, (list, tuple)):
        return [config_to_dict(v) for v in cfg]
    if isinstance(cfg, dict):
        return {str(k): config_to_dict(v) for k, v in cfg.items()}
    if hasattr(cfg, "item"):  # numpy scalar
        return cfg.item()
    return cfg


def config_hash(cfg: Any, *, length: int = 12) -> str:
    """A stable short hash of a config (dataclass, dict or JSON-able value)."""
    blob = json.dumps(config_to_dict(cfg), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:length]


def env_config_from_dict(d: dict):
    """Rebuild an :class:`~go1study.env.EnvConfig` from :func:`config_to_dict` output."""
    from go1study import env as go1env
    from go1study import model as go1
    from go1study import randomization

    d = dict(d)
    d["scene"] = go1.SceneConfig(**d["scene"])
    d["model"] = go1.ModelConfig(**d["model"])
    d["reward"] = go1env.RewardConfig(**d["reward"])
    push = dict(d["push"])
    push["interval_s"] = tuple(push["interval_s"])
    d["push"] = go1env.PushConfig(**push)
    d["randomization"] = randomization.from_dict(d.get("randomization"))
    return go1env.EnvConfig(**d)
