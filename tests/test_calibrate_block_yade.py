"""``srmyade calibrate block --quick`` end to end on a small block, and its resume."""
from __future__ import annotations

import csv
import json
import math

import pytest

from srmyade.calibrate.block import calibrate_block
from srmyade.calibrate.point_load import point_load_ucs
from srmyade.config import load_config

pytestmark = pytest.mark.yade

SMALL = {"calibrate_block": {"size_mm": 30.0, "quick_rmax_over_D": 0.1, "quick_max_evaluations": 2,
                             "seeds": [4, 5, 6], "max_strain": 0.25, "rate_m_s": 0.1}}


def _rows(out):
    with open(out / "evaluations.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_quick_block_calibration_runs_writes_and_resumes(tmp_path):
    cfg = load_config(SMALL)
    out = tmp_path / "cal"
    s = calibrate_block(cfg, out, quick=True, log=lambda m: None)
    rows = _rows(out)
    search = [r for r in rows if r["purpose"] == "search"]
    assert len(search) == len(s["search"]) <= 2 and s["seeds"] == [4]
    assert [r["variant"] for r in rows if r["purpose"] == "companion"] == ["fractured"]
    # every row's UCS equivalent is the ISRM rule applied to its own peak and geometry
    for r in rows:
        pl = point_load_ucs(float(r["peak_force_kn"]), float(r["width_mm"]), float(r["height_mm"]))
        assert float(r["ucs_eq_mpa"]) == pytest.approx(pl["ucs_eq_mpa"], rel=1e-9)
        assert float(r["peak_force_kn"]) > 0 and int(r["n_balls"]) > 50
    # the accepted strength is the search evaluation closest to the target (in log UCS_eq)
    best = min(s["search"], key=lambda e: abs(math.log(e["mean_ucs_eq_mpa"] / 4.3)))
    assert s["bond_tensile_mpa"] == pytest.approx(best["bond_strength_mpa"])
    assert s["achieved_ucs_mpa"] == pytest.approx(best["mean_ucs_eq_mpa"])
    for f in ("block_calibration.yaml", "summary.json", "calibration.png"):
        assert (out / f).stat().st_size > 0
    # the file is a calibrated profile at its own resolution (and refused at another)
    cal = load_config({"block_balls": {"rmax_over_D": 0.1},
                       "materials": {"profile": "calibrated",
                                     "calibration_block": str(out / "block_calibration.yaml")}})
    assert cal.materials.block.bond_tensile_mpa == pytest.approx(s["bond_tensile_mpa"])
    # resume: nothing is run again
    t_first = json.loads((out / "summary.json").read_text())["wall_time_s"]
    s2 = calibrate_block(cfg, out, quick=True, log=lambda m: None)
    assert len(_rows(out)) == len(rows)
    assert s2["bond_tensile_mpa"] == s["bond_tensile_mpa"] and s2["wall_time_s"] < 0.5 * t_first
