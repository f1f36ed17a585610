"""Provenance: versions of the software that made an output, and JSON writing with it."""
from __future__ import annotations

import datetime as _dt
import json
import platform
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["software_versions", "provenance", "write_json", "to_jsonable"]

_PACKAGES = ("srmyade", "numpy", "scipy", "trimesh", "scikit-image", "pyshtools", "pyyaml",
             "pandas", "matplotlib", "tifffile")


def software_versions() -> dict[str, str]:
    """Versions of Python, the platform and the design-card packages (``"missing"`` if absent)."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in _PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "missing"
    return out


def provenance(config: Any = None, **extra: Any) -> dict:
    """A provenance record: time, versions, the config (as data) and any extra fields."""
    from srmyade.config import Config, config_hash, config_to_dict

    rec: dict[str, Any] = {
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "versions": software_versions(),
    }
    if config is not None:
        data = config_to_dict(config) if isinstance(config, Config) else config
        rec["config"] = data
        rec["config_hash"] = config_hash(data)
    rec.update(extra)
    return rec


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, paths and sets into JSON-safe values."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and obj != obj:  # NaN is not JSON
        return None
    return obj


def write_json(path: str | Path, data: dict) -> Path:
    """Write ``data`` as indented JSON (numpy-safe); return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(to_jsonable(data), indent=2, sort_keys=False) + "\n")
    return path
