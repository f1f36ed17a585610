"""SH degree study (Eq. 15, Fig. 10) and the ``srmyade sh`` verbs."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import trimesh

from srmyade.cli import main
from srmyade.errors import InputError
from srmyade.sh import degree_study, load_library, smallest_degree
from srmyade.sh.commands import parse_degrees
from srmyade.sh.degree_study import relative_error_pct

ROOT = Path(__file__).resolve().parents[1]
STONES = ROOT.parent / "shared" / "data" / "eesd-stones"
VCCTL = ROOT.parent / "shared" / "data" / "vcctl-aggregates" / "MA118AB-3-coarse"


def test_relative_error_and_smallest_degree():
    assert relative_error_pct(0.95, 1.0) == pytest.approx(5.0)
    assert relative_error_pct(1.1, 1.0) == pytest.approx(10.0)
    with pytest.raises(InputError):
        relative_error_pct(1.0, 0.0)
    t = pd.DataFrame({"mesh": ["a"] * 4 + ["b"] * 4, "degree": [1, 2, 3, 4] * 2,
                      "E_EI_pct": [9, 4, 6, 1, 3, 3, 3, 3], "E_R_pct": [20, 9, 9, 9, 30, 20, 9, 1]})
    best = smallest_degree(t, {"EI": 5.0, "R": 10.0})
    assert best == {"EI": 4, "R": 3, "all": 4}
    assert smallest_degree(t, {"EI": 0.5})["all"] is None


def test_degree_study_on_an_ellipsoid(tmp_path):
    mesh = trimesh.creation.icosphere(4)
    mesh.apply_scale([30.0, 20.0, 12.0])
    table, summary = degree_study([mesh], degrees=[0, 4, 12], out_dir=tmp_path, roundness=False)
    assert (tmp_path / "degree_study.csv").is_file() and (tmp_path / "degree_study.png").is_file()
    assert json.loads((tmp_path / "degree_study.json").read_text())["smallest_degree"] == summary["smallest_degree"]
    e = table.set_index("degree")
    # degree 0 is a sphere: EI = FI = 1, so the error is |1 - 2/3| / (2/3) and |1 - 0.6| / 0.6
    assert e.loc[0, "EI"] == pytest.approx(1.0, abs=1e-2)
    assert e.loc[0, "E_EI_pct"] == pytest.approx(50.0, rel=3e-2)
    assert e.loc[0, "E_FI_pct"] == pytest.approx(100 * 0.4 / 0.6, rel=3e-2)
    # the errors fall with the degree; the ellipsoid's series converges fast
    assert e.loc[12, "E_FI_pct"] < e.loc[4, "E_FI_pct"] < e.loc[0, "E_FI_pct"]
    assert e.loc[12, "E_EI_pct"] < 0.5 and e.loc[12, "E_FI_pct"] < 0.5 and e.loc[12, "E_Sp_pct"] < 0.5
    assert e.loc[12, "E_V_pct"] < 0.5
    assert e.loc[4, "E_FI_pct"] > 5 and summary["smallest_degree"]["all"] == 12
    assert "E_R_pct" not in table


@pytest.mark.skipif(not (STONES / "scans_15.stl").is_file(), reason="shared stone meshes not available")
def test_degree_study_real_stone_errors_fall(tmp_path):
    table, _ = degree_study([STONES / "scans_15.stl"], degrees=[2, 12], mesh_scale=1000.0,
                            lmax_grid=40)
    lo, hi = table.iloc[0], table.iloc[1]
    assert hi["E_Sp_pct"] < lo["E_Sp_pct"] and hi["E_R_pct"] < lo["E_R_pct"]
    assert hi["E_EI_pct"] < 5 and hi["E_V_pct"] < 2
    assert 0.99 < hi["star_fraction"] <= 1.0


def test_parse_degrees():
    assert parse_degrees("1:5") == [1, 2, 3, 4, 5]
    assert parse_degrees("2:10:4") == [2, 6, 10]
    assert parse_degrees("5,10,25") == [5, 10, 25]
    for bad in ("a:b", "1:2:3:4", "-3,2", ""):
        with pytest.raises(InputError):
            parse_degrees(bad)


def test_cli_fit_and_errors(tmp_path, capsys):
    mesh = trimesh.creation.icosphere(4)
    mesh.apply_scale([15.0, 10.0, 6.0])
    mesh.export(tmp_path / "egg.stl")
    out = tmp_path / "lib"
    assert main(["-q", "sh", "fit", str(tmp_path / "egg.stl"), "--degree", "8", "--no-roundness",
                 "--out", str(out)]) == 0
    lib = load_library(out)
    assert lib.degree == 8 and lib.names == ["egg"]
    assert lib.descriptors.loc[0, "volume_mm3"] == pytest.approx(mesh.volume, rel=1e-2)
    assert lib.D_mm[0] == pytest.approx(20.0, rel=2e-2)           # D = intermediate length 2b
    assert main(["sh", "fit", str(tmp_path / "none.stl"), "--out", str(out)]) == 1
    assert "no such file" in capsys.readouterr().err
    assert main(["sh", "degree-study", str(tmp_path / "egg.stl"), "--degrees", "x", "--out",
                 str(out)]) == 1


@pytest.mark.skipif(not VCCTL.is_dir(), reason="shared VCCTL data not available")
def test_cli_import_anm(tmp_path):
    f = sorted(VCCTL.glob("*.dat"))[0]
    assert main(["-q", "sh", "import-anm", str(f), "--voxel-mm", "2", "--degree", "6",
                 "--no-roundness", "--out", str(tmp_path)]) == 0
    lib = load_library(tmp_path)
    assert lib.degree == 6 and np.all(lib.D_mm > 0)
    rows = pd.read_csv(tmp_path / "library.csv")
    assert rows.loc[0, "D_mm"] == pytest.approx(lib.D_mm[0], rel=1e-5)
