"""One DST over 3 MPI worker ranks (YADE's ``yade.mpy``) against the serial script, same sample.

Demo-scale ``fractured`` scene (940 balls: two bonded blocks of 1.5 mm balls with a fracture, in
soil; 490 bonds of 0.15 MPa; the demo's inertial number, no density scaling); 4 processes
oversubscribed on 2 cores. The scene's own chaos, measured on two serial runs whose normal stress
differs by 1e-9: peaks 45.83 / 45.49 kPa (0.7 %), 151 / 143 cracks (5 %) (docs/benchmarks.md,
*MPI*). Smaller scenes were too chaotic for a 10 % crack count: 98 bonds of 0.1 MPa broke 93 in
the consolidation and the serial peak moved 4.6 % between ``-j1`` and ``-j2``; at 0.15 MPa the
53 cracks of 98 bonds moved 52 -> 58 with one post-peak cascade.

``test_mpi_short_shear_follows_the_serial_run`` (1 mm of shear, 2 workers, the 836-ball variant)
runs in every CI; the full acceptance test is gated (``SRMYADE_MPI_ACCEPTANCE=1``, ≈ 6.5 min here).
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


def make_sample(path, block_ball_radius: float = 0.0015):
    """The acceptance scene: a 60 x 40 mm box of soil (r 2.4-2.5 mm) with two fractured blocks of
    FCC balls (r 1.5 mm: 982 balls, 490 bonds; r 2 mm: 836 balls, 98 bonds)."""
    make_test_sample(path, diameter=0.06, height=0.04, soil_radius=(0.0024, 0.0025),
                     blocks=[((-0.012, 0.0, 0.02), 0.009), ((0.012, 0.0, 0.02), 0.009)],
                     block_ball_radius=block_ball_radius, fracture=True, seed=3)
    return path


def _cfg():
    # bonds of 0.15 MPa: the blocks crack in the shear (not all at once in the consolidation, as at
    # 0.1 MPa); 3 mm of shear: the peak (~2.5 mm) is a real peak, not the end value
    return load_config("demo", overrides={
        "dst": {"density_scaling": False, "shear_strain": 0.05, "record_interval_mm": 0.25,
                "rotation_snapshots_mm": [1.5]},
        "materials": {"block": {"bond_tensile_mpa": 0.15, "bond_shear_mpa": 0.15}}})


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    if not os.environ.get("SRMYADE_MPI_ACCEPTANCE"):
        pytest.skip("issue 19 acceptance test, about 4-8 min on 2 cores (docs/yade.md, MPI): "
                    "SRMYADE_MPI_ACCEPTANCE=1 python -m pytest tests/test_dst_mpi.py")
    if not _has_mpi():
        pytest.skip("MPI missing: apt-get install python3-mpi4py openmpi-bin")
    base = tmp_path_factory.mktemp("dst_mpi")
    sample = make_sample(base / "sample")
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


@pytest.fixture(scope="module")
def short_runs(tmp_path_factory):
    """The acceptance scene sheared 1 mm, serial and on 2 worker ranks: run in every CI."""
    if not _has_mpi():
        pytest.skip("MPI missing: apt-get install python3-mpi4py openmpi-bin")
    base = tmp_path_factory.mktemp("dst_mpi_short")
    sample = make_sample(base / "sample", block_ball_radius=0.002)
    # a checkpoint at 0.5 mm in both (the checkpoint brings the bond set up to date: both runs
    # check the bonds at the same steps)
    cfg = load_config("demo", overrides={
        "dst": {"density_scaling": False, "shear_strain": 1.0 / 60.0, "record_interval_mm": 0.25,
                "checkpoint_interval_mm": 0.5},
        "materials": {"block": {"bond_tensile_mpa": 0.15, "bond_shear_mpa": 0.15}}})
    out = {}
    for name, mpi in (("serial", 0), ("mpi2", 2)):
        run_dir, summ = run_dst(sample, base / name, variant="fractured", normal_stress_kpa=100.0,
                                cfg=cfg, threads=1, show_progress=False, mpi=mpi)
        out[name] = (run_dir, summ, pd.read_csv(run_dir / "timeseries.csv"),
                     pd.read_csv(run_dir / "cracks.csv"))
    return out


def test_mpi_short_shear_follows_the_serial_run(short_runs):
    """Before the trajectories part (the first mm), MPI = serial record by record: the bond
    criterion (with its moment terms) is the serial one, every collective is reached by every
    rank (a rank skipping one hangs the run), no body is lost and rank 0 records once."""
    _, s, ts_s, cr_s = short_runs["serial"]
    run_dir, m, ts_m, cr_m = short_runs["mpi2"]
    assert s["status"] == m["status"] == "ok"
    assert m["mpi"]["workers"] == 2 and m["mpi"]["n_balls_end"] == s["n_balls"]
    assert len(ts_m) == len(ts_s) >= 5
    # the consolidation breaks bonds (weak bonds, moment terms): the same ones, serial or MPI
    cons_s = cr_s[cr_s.phase == "consolidation"]
    cons_m = cr_m[cr_m.phase == "consolidation"]
    assert len(cons_s) > 5 and len(cons_m) == len(cons_s)
    assert m["cracks_by_moment"] > 0 and abs(m["cracks_by_moment"] - s["cracks_by_moment"]) <= 1
    assert len(cr_m) == m["cracks_tensile"] + m["cracks_shear"]
    tau_s, tau_m = ts_s.shear_stress_kpa.to_numpy(), ts_m.shear_stress_kpa.to_numpy()
    shear = ts_s.shear_disp_mm.to_numpy() > 0
    assert np.all(np.abs(tau_m[shear] - tau_s[shear]) <= 0.03 * np.abs(tau_s[shear]) + 0.5)
    assert np.all(np.isfinite(ts_m.inertial_number_band.to_numpy()[shear]))


def test_mpi_missing_names_packages(tmp_path, monkeypatch):
    from srmyade.run import mpi
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(YadeNotFound, match="python3-mpi4py openmpi-bin"):
        mpi.check_mpi("/usr/bin/yade")


def _resume_copy(run_dir, dest, mpi):
    """Resume a copy of a finished run from its last checkpoint (the one at 0.5 mm)."""
    from srmyade.run import resume_dst
    shutil.copytree(run_dir, dest)
    (dest / "summary.json").unlink()
    summ = resume_dst(dest, threads=1, show_progress=False, mpi=mpi)
    return summ, pd.read_csv(dest / "timeseries.csv"), pd.read_csv(dest / "cracks.csv")


def test_mpi_checkpoint_resumes_the_same_run(short_runs, tmp_path):
    """A checkpoint under MPI is a replay of the start scene (bodies, interactions with their
    history, alive bonds, counters): resumed on 2 workers it repeats the uninterrupted run
    (measured: to 8 digits; it was +4.2 % at the next record while the split still dropped the
    contacts between subdomains, +10 % while YADE zeroed the restored shear forces as fresh)."""
    import json

    run_dir, m, ts_m, cr_m = short_runs["mpi2"]
    side = json.loads((run_dir / "checkpoint.json").read_text())
    # one part per rank (rank 0: the box), named by the run's step; the older parts removed
    assert side["replay"] == ["checkpoint_replay_%09d_r%03d.pkl" % (side["iter"], r) for r in range(3)]
    assert side["phase"] == "shear" and side["ts_rows"] == 3
    assert sorted(p.name for p in run_dir.glob("checkpoint_replay_*")) == side["replay"]
    assert len(side["tracker"]["alive"]) == m["n_bonds"] - side["tracker"]["counts"][0] - side["tracker"]["counts"][1]
    summ, ts, cr = _resume_copy(run_dir, tmp_path / "resumed_mpi", 2)
    assert summ["status"] == "ok" and summ["resumed"] == 1 and summ["mpi"]["n_balls_end"] == m["n_balls"]
    assert len(ts) == len(ts_m)
    assert np.all(np.diff(ts.step) > 0) and np.all(np.diff(ts.time_s) > 0)   # step and time continue
    assert np.allclose(ts.step, ts_m.step) and np.allclose(ts.time_s, ts_m.time_s, rtol=1e-9)
    assert np.allclose(ts.shear_stress_kpa, ts_m.shear_stress_kpa, rtol=1e-4, atol=0.01)
    assert np.allclose(ts.normal_stress_kpa, ts_m.normal_stress_kpa, rtol=1e-4, atol=0.01)
    assert len(cr) == len(cr_m) and summ["cracks_by_moment"] == m["cracks_by_moment"]
    assert summ["contacts_patched"] == m["contacts_patched"] > 0   # counted on every rank, summed


def test_mpi_checkpoint_resumes_serially_and_serial_checkpoint_under_mpi(short_runs, tmp_path):
    run_dir, m, ts_m, _ = short_runs["mpi2"]
    summ, ts, _ = _resume_copy(run_dir, tmp_path / "mpi_then_serial", None)
    assert summ["status"] == "ok" and "mpi" not in summ
    assert np.allclose(ts.shear_stress_kpa, ts_m.shear_stress_kpa, rtol=1e-3, atol=0.05)
    s_dir, s, ts_s, _ = short_runs["serial"]
    assert not list(s_dir.glob("checkpoint_replay_*.pkl"))         # a serial run saves the scene
    summ, ts, _ = _resume_copy(s_dir, tmp_path / "serial_then_mpi", 2)
    assert summ["status"] == "ok" and summ["mpi"]["workers"] == 2
    assert summ["mpi"]["n_balls_end"] == s["n_balls"]
    # the serial run's interactions are put back after the split: it follows the serial run as
    # closely as an MPI run from the start does (test_mpi_short_shear_follows_the_serial_run)
    assert np.all(np.abs(ts.shear_stress_kpa - ts_s.shear_stress_kpa) <= 0.03 * np.abs(ts_s.shear_stress_kpa) + 0.5)
