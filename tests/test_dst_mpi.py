"""One DST over 3 MPI worker ranks (YADE's ``yade.mpy``) against the serial script, same sample.

Demo-scale ``fractured`` scene (836 balls: two bonded blocks with a fracture in soil, the demo's
inertial number, no density scaling, weak bonds); 4 processes oversubscribed on 2 cores. The
MPI run costs ~7x the serial one here (mpy's per-step PyRunners and barriers on 2 shared cores).
"""
from __future__ import annotations

import os
import shutil

import numpy as np
import pandas as pd
import pytest

from srmyade.config import load_config
from srmyade.errors import YadeNotFound
from srmyade.run import run_dst
from srmyade.run.synthetic import make_test_sample

pytestmark = pytest.mark.yade


def _has_mpi() -> bool:
    from srmyade.run.mpi import check_mpi
    from srmyade.run.yade_runner import find_yade
    try:
        check_mpi(find_yade())
    except YadeNotFound:
        return False
    return True


def _cfg():
    # weak bonds (0.1 MPa, as tests/test_dst_yade.py) so that the blocks crack; 3 mm of shear:
    # the peak (~2.3 mm) is a real peak, not the end value
    return load_config("demo", overrides={
        "dst": {"density_scaling": False, "shear_strain": 0.05, "record_interval_mm": 0.25,
                "rotation_snapshots_mm": [1.5]},
        "materials": {"block": {"bond_tensile_mpa": 0.1, "bond_shear_mpa": 0.1}}})


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    if not os.environ.get("SRMYADE_MPI_ACCEPTANCE"):
        pytest.skip("issue 19 acceptance test, about 8 min on 2 cores and not passing yet (docs/yade.md, "
                    "MPI): SRMYADE_MPI_ACCEPTANCE=1 python -m pytest tests/test_dst_mpi.py")
    if not _has_mpi():
        pytest.skip("MPI missing: apt-get install python3-mpi4py openmpi-bin")
    base = tmp_path_factory.mktemp("dst_mpi")
    sample = base / "sample"
    make_test_sample(sample, diameter=0.06, height=0.04, soil_radius=(0.0024, 0.0025),
                     blocks=[((-0.012, 0.0, 0.02), 0.009), ((0.012, 0.0, 0.02), 0.009)],
                     block_ball_radius=0.002, fracture=True, seed=3)
    out = {}
    for name, mpi in (("serial", 0), ("mpi3", 3)):
        run_dir, summ = run_dst(sample, base / name, variant="fractured", normal_stress_kpa=100.0,
                                cfg=_cfg(), threads=1, show_progress=False, mpi=mpi)
        out[name] = (run_dir, summ, pd.read_csv(run_dir / "timeseries.csv"))
    return out


def test_mpi_matches_serial(runs):
    _, s, ts_s = runs["serial"]
    run_dir, m, ts_m = runs["mpi3"]
    assert s["status"] == m["status"] == "ok"
    assert m["mpi"]["ranks"] == 4 and m["mpi"]["workers"] == 3
    # no body lost: every ball is on its rank at the end
    assert m["mpi"]["n_balls_end"] == m["n_balls"] == s["n_balls"]
    assert m["n_bonds"] == s["n_bonds"] > 0
    # every worker holds balls, rank 0 only the box
    assert m["mpi"]["balls_per_rank"][0] == 0 and min(m["mpi"]["balls_per_rank"][1:]) > 0
    assert abs(m["peak_shear_stress_kpa"] - s["peak_shear_stress_kpa"]) <= 0.03 * s["peak_shear_stress_kpa"]
    cs = s["cracks_tensile"] + s["cracks_shear"]
    cm = m["cracks_tensile"] + m["cracks_shear"]
    assert cs > 0 and abs(cm - cs) <= max(1, 0.10 * cs), (cs, cm)
    # one recorder: rank 0 wrote every row once; cracks.csv rows = the summed counters
    assert len(ts_m) == len(ts_s)
    assert len(pd.read_csv(run_dir / "cracks.csv")) == cm
    # the servo held sigma_n with the reduced plate force
    shear = ts_m[ts_m.shear_disp_mm > 0]
    assert np.all(np.abs(shear.normal_stress_kpa - 100.0) <= 2.0)
    # rotation snapshot gathered from all ranks: same balls as the serial one
    rot_s = pd.read_csv(runs["serial"][0] / "rotations" / "rot_0001.50mm.csv")
    rot_m = pd.read_csv(run_dir / "rotations" / "rot_0001.50mm.csv")
    assert abs(len(rot_m) - len(rot_s)) <= 0.02 * len(rot_s)
    assert 0 < m["mpi"]["comm_share"] < 1


def test_mpi_missing_names_packages(tmp_path, monkeypatch):
    from srmyade.run import mpi
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(YadeNotFound, match="python3-mpi4py openmpi-bin"):
        mpi.check_mpi("/usr/bin/yade")
