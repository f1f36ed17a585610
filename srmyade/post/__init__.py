"""Post-processing of direct shear runs (Sections 5.1-5.3): curves, Mohr-Coulomb, cracks,
stages O-A-B-C, localisation band, figures and a self-contained ``report.html``.

The public API is flat (``from srmyade.post import analyze, fit_mohr_coulomb, ...``); names are
imported on first use so that ``srmyade --help`` does not load pandas and matplotlib.
"""
from __future__ import annotations

import importlib

_EXPORTS = {
    "analyze": "analyze", "band_table": "analyze", "strength_table": "analyze",
    "band_thickness": "band",
    "fit_mohr_coulomb": "mohr_coulomb",
    "RunData": "parse", "read_run": "parse", "read_lab_csv": "parse", "read_rotation_snapshot": "parse",
    "detect_stages": "stages", "find_peak": "stages", "residual_stress": "stages", "run_metrics": "stages",
    "synthetic_curve": "synthetic", "write_synthetic_run": "synthetic",
    "write_report": "report",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f"srmyade.post.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'srmyade.post' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
