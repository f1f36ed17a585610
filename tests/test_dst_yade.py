"""Direct shear and single-block tests with the real YADE (CI-sized scenes, ~1000 balls).

Threads: ``SRMYADE_TEST_THREADS`` (default 1: deterministic, and robust on a shared machine).
"""
from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pandas as pd
import pytest

from srmyade.config import load_config
from srmyade.errors import InputError, YadeError
from srmyade.run import export_dst, resume_dst, run_dst, run_ucs
from srmyade.run.synthetic import make_test_sample

pytestmark = pytest.mark.yade
THREADS = int(os.environ.get("SRMYADE_TEST_THREADS", "1"))
CONTRACT_TS = ["time_s", "shear_disp_mm", "vertical_disp_mm", "shear_stress_kpa", "normal_stress_kpa",
               "cracks_tensile", "cracks_shear", "unbalanced_force", "inertial_number", "coordination"]
SUMMARY_KEYS = ["peak_shear_stress_kpa", "shear_disp_at_peak_mm", "normal_stress_kpa", "variant",
                "n_balls", "n_bonds", "cracks_tensile", "cracks_shear", "steps", "wall_time_s", "status",
                "shear_velocity_m_s", "inertial_number", "warnings"]


def _cfg(**dst):
    base = {"record_interval_mm": 0.1, "shear_strain": 0.04}
    base.update(dst)
    return load_config("paper", overrides={"dst": base})


@pytest.fixture(scope="session")
def soil_sample(tmp_path_factory):
    d = tmp_path_factory.mktemp("soil_sample")
    make_test_sample(d, diameter=0.06, height=0.04, soil_radius=(0.0024, 0.0025), seed=1)
    return d


@pytest.fixture(scope="session")
def block_sample(tmp_path_factory):
    d = tmp_path_factory.mktemp("block_sample")
    make_test_sample(d, diameter=0.06, height=0.04, soil_radius=(0.0024, 0.0025),
                     blocks=[((0.0, 0.0, 0.02), 0.012)], block_ball_radius=0.002, fracture=True, seed=2)
    return d


@pytest.fixture(scope="session")
def soil_runs(soil_sample, tmp_path_factory):
    out = tmp_path_factory.mktemp("soil_runs")
    cfg = _cfg(rotation_snapshots_mm=[1.0, 2.0])
    runs = {}
    for s in (100.0, 200.0):
        run_dir, summ = run_dst(soil_sample, out / f"soil_{s:.0f}", variant="soil", normal_stress_kpa=s,
                                cfg=cfg, threads=THREADS, show_progress=False)
        runs[s] = (run_dir, summ, pd.read_csv(run_dir / "timeseries.csv"))
    return runs


def _overlap(R, d):
    return 2 * R * R * np.arccos(d / (2 * R)) - 0.5 * d * np.sqrt(4 * R * R - d * d)


def test_soil_servo_and_peak(soil_runs):
    peaks = {}
    for s, (_run_dir, summ, ts) in soil_runs.items():
        assert summ["status"] == "ok"
        for k in SUMMARY_KEYS:
            assert k in summ, k
        for c in CONTRACT_TS:
            assert c in ts.columns, c
        shear = ts[ts.shear_disp_mm > 0]
        # servo holds the normal stress within +-2 % during shear
        assert np.all(np.abs(shear.normal_stress_kpa - s) <= 0.02 * s), shear.normal_stress_kpa.describe()
        # tau rises from ~0 to its peak
        tau = ts.shear_stress_kpa.to_numpy()
        assert abs(tau[0]) < 0.1 * tau.max()  # the consolidated sample carries ~no shear
        assert tau.max() > 0.3 * s
        assert summ["peak_shear_stress_kpa"] == pytest.approx(tau.max(), rel=1e-6)
        k = int(np.argmax(tau))
        assert summ["shear_disp_at_peak_mm"] == pytest.approx(ts.shear_disp_mm[k], rel=1e-6)
        # records at the requested interval, reaching 4 % of the diameter (2.4 mm)
        dd = np.diff(ts.shear_disp_mm)
        assert np.all(np.abs(dd - 0.1) < 0.01)
        assert ts.shear_disp_mm.iloc[-1] == pytest.approx(2.4, abs=0.01)
        # area correction: overlap of two circles of the box radius
        R = 30.0
        assert np.allclose(ts.area_mm2, _overlap(R, ts.shear_disp_mm), rtol=1e-9)
        assert np.allclose(ts.shear_stress_kpa, 1e6 * ts.shear_force_kn / ts.area_mm2, rtol=1e-6)
        assert np.allclose(ts.normal_stress_kpa, 1e6 * ts.normal_force_kn / ts.area_mm2, rtol=1e-6)
        # upper-ring force and lower-ring reaction agree (smooth walls)
        late = shear.iloc[len(shear) // 2:]
        assert np.allclose(late.shear_force_kn, late.shear_force_lower_kn, rtol=0.1)
        # time runs at the shear velocity
        v = summ["shear_velocity_m_s"]
        assert np.allclose(np.diff(ts.shear_disp_mm) / 1e3 / np.diff(ts.time_s), v, rtol=1e-6)
        assert summ["inertial_number"] < 2e-3
        assert np.all(ts.unbalanced_force < 0.1) and np.all(ts.coordination > 3)
        peaks[s] = summ["peak_shear_stress_kpa"]
    assert peaks[200.0] > 1.3 * peaks[100.0]


def test_rotation_snapshots(soil_runs):
    run_dir, summ, ts = soil_runs[100.0]
    files = sorted((run_dir / "rotations").glob("rot_*mm.csv"))
    assert [f.name for f in files] == ["rot_0001.00mm.csv", "rot_0002.00mm.csv"]
    r1 = pd.read_csv(files[0])
    r2 = pd.read_csv(files[1])
    assert list(r1.columns) == ["x_mm", "y_mm", "z_mm", "radius_mm", "owner", "rot_y_rad"]
    assert np.all(np.abs(r1.y_mm) < 2 * 2.5 + 1e-9) and len(r1) > 30
    assert np.all(r1.owner == -1)
    # rotations grow with shearing; mean rotation positive (upper ring moves +x)
    assert np.abs(r2.rot_y_rad).mean() > np.abs(r1.rot_y_rad).mean() > 0
    assert r2.rot_y_rad.mean() > 0


def _check_cracks(run_dir, summ):
    cr = pd.read_csv(run_dir / "cracks.csv")
    assert set(cr.type) <= {"tensile", "shear"}
    assert summ["cracks_tensile"] == int((cr.type == "tensile").sum())
    assert summ["cracks_shear"] == int((cr.type == "shear").sum())
    # each bond reported once
    pairs = {tuple(sorted(p)) for p in cr[["ball1", "ball2"]].to_numpy().tolist()}
    assert len(pairs) == len(cr)
    return cr


def test_bonded_block_breaks_into_counted_cracks(block_sample, tmp_path):
    cfg = load_config("paper")
    run_dir, summ = run_ucs(block_sample, tmp_path / "ucs", cfg=cfg, variant="intact", rate_m_s=0.1,
                            max_strain=0.1, threads=THREADS, show_progress=False)
    assert summ["status"] == "ok"
    d = np.load(block_sample / "sample.npz")
    assert summ["n_bonds"] == len(d["bonds_intact"])
    cr = _check_cracks(run_dir, summ)
    assert len(cr) > 0
    fd = pd.read_csv(run_dir / "force_displacement.csv")
    # the force rises to a peak and drops as bonds break
    assert fd.axial_force_kn.max() == pytest.approx(summ["peak_force_kn"])
    assert fd.axial_force_kn.iloc[-1] < fd.axial_force_kn.max()
    assert fd.cracks_tensile.is_monotonic_increasing and fd.cracks_shear.is_monotonic_increasing
    # crack positions lie inside the block (its balls span the block radius 12 mm)
    assert np.all(np.hypot(cr.x_mm, cr.y_mm) < 14.0)


@pytest.fixture(scope="session")
def block_runs(block_sample, tmp_path_factory):
    out = tmp_path_factory.mktemp("block_runs")
    # weak bonds (0.1 MPa instead of 1.5) so that the block cracks within 1.2 mm of shear
    cfg = load_config("paper", overrides={
        "dst": {"record_interval_mm": 0.1, "shear_strain": 0.02, "consolidation_unbalanced": 0.05},
        "materials": {"block": {"bond_tensile_mpa": 0.1, "bond_shear_mpa": 0.1}}})
    runs = {}
    for v in ("fractured", "unbreakable"):
        run_dir, summ = run_dst(block_sample, out / v, variant=v, normal_stress_kpa=200.0, cfg=cfg,
                                threads=THREADS, show_progress=False)
        runs[v] = (run_dir, summ)
    return runs


def test_fractured_block_dst(block_runs, block_sample):
    run_dir, summ = block_runs["fractured"]
    assert summ["status"] == "ok"
    d = np.load(block_sample / "sample.npz")
    assert summ["n_balls"] == int((~d["ball_in_void"]).sum())
    assert summ["n_bonds"] == len(d["bonds"])
    assert summ["contacts_patched"] > 0
    cr = _check_cracks(run_dir, summ)
    assert len(cr) > 0
    spec = json.loads((run_dir / "spec.json").read_text())
    assert spec["materials"]["block"]["normal_cohesion"] == pytest.approx(math.pi * 0.1e6)
    ts = pd.read_csv(run_dir / "timeseries.csv")
    assert ts.cracks_tensile.iloc[-1] + ts.cracks_shear.iloc[-1] <= summ["cracks_tensile"] + summ["cracks_shear"]


def test_unbreakable_has_no_cracks_and_keeps_clumps(block_runs):
    run_dir, summ = block_runs["unbreakable"]
    assert summ["status"] == "ok"
    assert summ["n_bonds"] == 0 and summ["cracks_tensile"] == 0 and summ["cracks_shear"] == 0
    assert summ["n_clumps"] == 1 and summ["n_clumps_end"] == 1
    assert len(pd.read_csv(run_dir / "cracks.csv")) == 0


def _kill_after_rows(run_dir, rows, timeout_s=300):
    """Run ``run_dst.py`` in ``run_dir`` and SIGKILL it once ``timeseries.csv`` has more than
    ``rows`` lines (or after ``timeout_s``)."""
    proc = subprocess.Popen(["yade", "-n", f"-j{THREADS}", "-x", "run_dst.py"], cwd=run_dir,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    ts_path = run_dir / "timeseries.csv"
    t0 = time.time()
    try:
        while time.time() - t0 < timeout_s:
            if ts_path.exists() and len(ts_path.read_text().splitlines()) > rows:
                break
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def test_kill_mid_shear_and_resume(soil_sample, soil_runs, tmp_path):
    cfg = _cfg(checkpoint_interval_mm=0.5)
    run_dir = export_dst(soil_sample, tmp_path / "rs", variant="soil", normal_stress_kpa=100.0, cfg=cfg)
    _kill_after_rows(run_dir, 14)
    ts_path = run_dir / "timeseries.csv"
    side = json.loads((run_dir / "checkpoint.json").read_text())
    assert side["phase"] == "shear" and side["ts_rows"] >= 6
    assert not (run_dir / "summary.json").exists()
    assert side["scene_token"] and not list(run_dir.glob("checkpoint*.tmp*"))
    # a scene and a side-car of two different checkpoints are refused
    bad = tmp_path / "not_a_pair"
    shutil.copytree(run_dir, bad)
    (bad / "checkpoint.json").write_text(json.dumps(dict(side, scene_token="1-other")))
    with pytest.raises(YadeError, match="not a pair"):
        resume_dst(bad, threads=THREADS, show_progress=False)
    # a kill between the scene's rename and the side-car's: the resume finishes the rename
    (run_dir / "checkpoint.json").rename(run_dir / "checkpoint.json.tmp")
    (run_dir / "checkpoint.json").write_text(json.dumps(dict(side, scene_token="1-older",
                                                             ts_rows=side["ts_rows"] - 1)))
    summ = resume_dst(run_dir, threads=THREADS, show_progress=False)
    assert not (run_dir / "checkpoint.json.tmp").exists()
    assert summ["status"] == "ok" and summ["resumed"] == 1
    ts = pd.read_csv(ts_path)
    dd = np.diff(ts.shear_disp_mm)
    assert np.all(np.abs(dd - 0.1) < 0.01)  # continuous: no gap, no duplicate rows
    assert np.all(np.diff(ts.time_s) > 0) and np.all(np.diff(ts.step) > 0)
    assert ts.shear_disp_mm.iloc[-1] == pytest.approx(2.4, abs=0.01)
    # the resumed run follows the uninterrupted one
    ref = soil_runs[100.0][2]
    assert len(ts) == len(ref)
    assert np.allclose(ts.shear_stress_kpa, ref.shear_stress_kpa, rtol=0.03, atol=1.0)


def test_bad_run_dirs_fail_clearly(soil_sample, tmp_path):
    from srmyade.run.yade_runner import run_yade

    cfg = _cfg()
    run_dir = export_dst(soil_sample, tmp_path / "nosample", variant="soil", normal_stress_kpa=100.0, cfg=cfg)
    (run_dir / "sample.npz").unlink()
    with pytest.raises(YadeError, match="sample"):
        run_yade(run_dir, "run_dst.py", threads=1, show_progress=False)
    run_dir = export_dst(soil_sample, tmp_path / "badvariant", variant="soil", normal_stress_kpa=100.0, cfg=cfg)
    spec = json.loads((run_dir / "spec.json").read_text())
    spec["variant"] = "cracked"
    (run_dir / "spec.json").write_text(json.dumps(spec))
    with pytest.raises(YadeError, match="variant"):
        run_yade(run_dir, "run_dst.py", threads=1, show_progress=False)
    spec["variant"], spec["normal_stress_pa"] = "soil", 0.0
    (run_dir / "spec.json").write_text(json.dumps(spec))
    with pytest.raises(YadeError, match="normal_stress_pa"):
        run_yade(run_dir, "run_dst.py", threads=1, show_progress=False)


def test_timed_steps_measure_the_scene_and_compare_with_the_estimate(block_sample, tmp_path):
    """``--time-steps N``: YADE builds the scene, steps it N times, writes the cost; no shear."""
    run_dir, summ = run_dst(block_sample, tmp_path / "timed", variant="fractured",
                            normal_stress_kpa=100.0, cfg=_cfg(), threads=THREADS,
                            show_progress=False, time_steps=300)
    assert summ["status"] == "timed"
    t = summ["timing"]
    assert t["steps"] == 300 and summ["steps"] == 301  # the first step apart, then N
    assert t["first_step_s"] > 0
    assert summ["shear_steps"] == 0 and not (run_dir / "timeseries.csv").exists()
    assert t["s_per_step"] == pytest.approx(t["wall_s"] / 300)
    assert t["particle_steps_per_s"] == pytest.approx(summ["n_balls"] * 300 / t["wall_s"])
    assert t["n_interactions"] >= summ["n_bonds"] > 0  # every bond is a real interaction
    assert t["peak_rss_mb"] > 10 and t["scene_build_s"] > 0
    cmp_ = json.loads((run_dir / "timing.json").read_text())
    assert cmp_["measured_s_per_step"] == pytest.approx(t["s_per_step"])
    assert cmp_["ratio"] == pytest.approx(t["s_per_step"] / cmp_["estimated_s_per_step"])
    assert cmp_["projected_wall_time_s"] == pytest.approx(t["s_per_step"] * cmp_["steps_estimated"])
    est = cmp_["estimate"]
    assert cmp_["steps_estimated"] == est["consolidation_steps"] + est["shear_steps"]
    assert cmp_["estimated_s_per_step"] == pytest.approx(est["n_balls"] / 5.4e5 if THREADS == 1
                                                         else est["n_balls"] / 7.8e5)
    with pytest.raises(InputError, match="--mpi 0"):  # refused before anything is built
        run_dst(block_sample, tmp_path / "timed_mpi", variant="fractured", normal_stress_kpa=100.0,
                cfg=_cfg(), threads=THREADS, show_progress=False, time_steps=300, mpi=2)
    assert not (tmp_path / "timed_mpi").exists()


@pytest.fixture(scope="session")
def fine_block_sample(tmp_path_factory):
    """Two blocks of 0.8 mm balls among 2.4-2.5 mm soil: the clump members' P-wave step is a
    third of the soil's."""
    d = tmp_path_factory.mktemp("fine_block_sample")
    make_test_sample(d, diameter=0.06, height=0.04, soil_radius=(0.0024, 0.0025),
                     blocks=[((-0.012, 0.0, 0.02), 0.008), ((0.013, 0.0, 0.02), 0.007)],
                     block_ball_radius=0.0008, seed=3)
    return d


def test_unbreakable_without_buried_members_runs_as_the_whole_clumps(fine_block_sample, tmp_path):
    """dst.skip_buried_members: the clumps leave their buried members out and carry stand-ins; each
    clump's YADE mass, centre of mass and inertia tensor equal the whole block's (to round-off),
    and the run follows the one with every member (same time step and steps; peak and dilation
    within the round-off divergence of these 1.2 mm runs)."""
    from srmyade.run.yade_runner import run_yade

    over = {"record_interval_mm": 0.1, "shear_strain": 0.02, "consolidation_unbalanced": 0.05,
            "rotation_snapshots_mm": [1.0]}
    res = {}
    for skip in (True, False):
        cfg = load_config("paper", overrides={"dst": dict(over, skip_buried_members=skip)})
        run_dir, summ = run_dst(fine_block_sample, tmp_path / str(skip), variant="unbreakable",
                                normal_stress_kpa=200.0, cfg=cfg, threads=THREADS, show_progress=False)
        assert summ["status"] == "ok" and summ["n_clumps"] == summ["n_clumps_end"] == 2
        res[skip] = (run_dir, summ, pd.read_csv(run_dir / "timeseries.csv"))
    (rd, cut, ts_cut), (_, whole, ts_whole) = res[True], res[False]
    c = cut["clumps"]
    assert c["n_buried_members_skipped"] == c["n_buried_members"] > 100 and c["n_ghost_bodies"] >= 12
    assert cut["n_balls"] == whole["n_balls"] - c["n_buried_members"]
    chk = c["check"]
    assert chk["n_clumps"] == 2 and chk["mass_rel"] < 1e-12 and chk["centre_m"] < 1e-14
    assert chk["inertia_rel"] < 1e-10
    assert whole["clumps"]["check"] is None and whole["clumps"]["n_ghost_bodies"] == 0
    assert cut["critical_timestep_s"] == whole["critical_timestep_s"]  # from every member
    assert abs(cut["steps"] - whole["steps"]) <= 0.02 * whole["steps"]
    assert cut["peak_shear_stress_kpa"] == pytest.approx(whole["peak_shear_stress_kpa"], rel=0.02)
    assert abs(ts_cut.vertical_disp_mm.iloc[-1] - ts_whole.vertical_disp_mm.iloc[-1]) < 0.01
    n = min(len(ts_cut), len(ts_whole), 4)  # the first records: round-off apart
    np.testing.assert_allclose(ts_cut.shear_stress_kpa[:n], ts_whole.shear_stress_kpa[:n], rtol=1e-3, atol=0.05)
    # the coordination counts the bodies of the whole scene, the band rate and the rotation
    # snapshot the members left out (placed by their clump's rigid motion)
    np.testing.assert_allclose(ts_cut.coordination[:n], ts_whole.coordination[:n], rtol=1e-3)
    np.testing.assert_allclose(ts_cut.shear_rate_band_1_s[1:n], ts_whole.shear_rate_band_1_s[1:n], rtol=2e-2)
    rot = [pd.read_csv(next((r[0] / "rotations").glob("rot_*.csv"))) for r in (res[True], res[False])]
    counts = [r.owner.value_counts().sort_index() for r in rot]
    assert counts[0].equals(counts[1])  # the buried members are in the left-out run's snapshot too
    per = [r[r.owner >= 0].groupby("owner")[["x_mm", "y_mm", "z_mm", "rot_y_rad"]].mean() for r in rot]
    np.testing.assert_allclose(per[0][["x_mm", "y_mm", "z_mm"]], per[1][["x_mm", "y_mm", "z_mm"]], atol=0.05)
    np.testing.assert_allclose(per[0].rot_y_rad, per[1].rot_y_rad, atol=0.01)
    with pytest.raises(InputError, match="serial only"):
        resume_dst(rd, mpi=2)
    # a buried.npz of another sample (a soil row listed) is refused by name
    spec = json.loads((rd / "spec.json").read_text())
    with np.load(rd / spec["sample"]) as d:
        soil_row = int(np.flatnonzero(np.asarray(d["ball_owner"]) < 0)[0])
    with np.load(rd / "buried.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["buried_index"] = np.r_[arrays["buried_index"], soil_row]
    np.savez(rd / "buried.npz", **arrays)
    with pytest.raises(YadeError, match="another sample"):
        run_yade(rd, "run_dst.py", threads=1, show_progress=False)


def test_unbreakable_without_buried_members_resumes(fine_block_sample, tmp_path):
    """A run that left its buried clump members out, killed mid-shear and resumed: it finishes,
    and its rotation snapshot (written after the resume) has every block rigid, kept and left-out
    members alike (their place and rotation come from the clump frames saved in checkpoint.json)."""
    cfg = load_config("paper", overrides={"dst": {"record_interval_mm": 0.1, "shear_strain": 0.02,
                                                  "consolidation_unbalanced": 0.05, "checkpoint_interval_mm": 0.3,
                                                  "rotation_snapshots_mm": [1.0]}})
    run_dir = export_dst(fine_block_sample, tmp_path / "r", variant="unbreakable", normal_stress_kpa=200.0, cfg=cfg)
    _kill_after_rows(run_dir, 6)
    side = json.loads((run_dir / "checkpoint.json").read_text())
    assert side["phase"] == "shear" and side["n_buried_skipped"] > 100 and len(side["clump_frames0"]) == 2
    assert not list(run_dir.glob("rotations/*.csv"))  # the 1 mm snapshot is the resumed process's
    summ = resume_dst(run_dir, threads=THREADS, show_progress=False)
    assert summ["status"] == "ok" and summ["resumed"] == 1
    assert summ["clumps"]["n_buried_members_skipped"] == side["n_buried_skipped"]
    assert summ["clumps"]["check"]["inertia_rel"] < 1e-10
    rot = pd.read_csv(next((run_dir / "rotations").glob("rot_*.csv")))
    blk = rot[rot.owner >= 0]
    spread = blk.groupby("owner").rot_y_rad.agg(lambda x: float(x.max() - x.min()))
    assert len(spread) == 2 and spread.max() < 1e-5  # one rigid rotation per block
    # the slab holds the left-out members too: about as many block rows as every member had there
    # at the start, more than the kept ones alone (the blocks move < 1.2 mm)
    from srmyade.yade_scripts import srm_contract as contract

    with np.load(run_dir / "sample.npz") as d:
        sel = contract.select_variant(d, "unbreakable")
    with np.load(run_dir / "buried.npz") as z:
        bur = np.isin(sel["index"], z["buried_index"])
    half = 2.0 * float(sel["radius"][sel["owner"] < 0].max())
    in_slab = (np.abs(sel["pos"][:, 1]) < half) & (sel["owner"] >= 0)
    n_all0, n_bur0 = int(in_slab.sum()), int((in_slab & bur).sum())
    assert n_bur0 > 50 and abs(len(blk) - n_all0) <= 0.05 * n_all0 and len(blk) > n_all0 - n_bur0 + 0.5 * n_bur0


def test_stiffness_time_step_runs_clumps_at_the_soil_step(fine_block_sample, tmp_path):
    """dst.timestep_rule stiffness: the unbreakable variant (rigid clumps of small balls) runs at
    the stepper's step, above the clump members' P-wave step and never above the contact-free
    soil ball's cap; fewer steps, and the same peak and dilation as the pwave run within the
    tolerance of these 1.2 mm runs; refused with density scaling."""
    from srmyade.yade_scripts import srm_contract as contract

    over = {"record_interval_mm": 0.1, "shear_strain": 0.02, "consolidation_unbalanced": 0.05}
    res = {}
    for rule in ("pwave", "stiffness"):
        cfg = load_config("paper", overrides={"dst": dict(over, timestep_rule=rule)})
        run_dir, summ = run_dst(fine_block_sample, tmp_path / rule, variant="unbreakable",
                                normal_stress_kpa=200.0, cfg=cfg, threads=THREADS, show_progress=False)
        assert summ["status"] == "ok" and summ["timestep_rule"] == rule
        assert summ["n_clumps"] == 2 and summ["n_clumps_end"] == 2
        res[rule] = (run_dir, summ, pd.read_csv(run_dir / "timeseries.csv"))
    spec = json.loads((res["stiffness"][0] / "spec.json").read_text())
    assert spec["numerics"]["timestep_rule"] == "stiffness"
    d = np.load(fine_block_sample / "sample.npz")
    sel = contract.select_variant(d, "unbreakable")
    cap = 0.5 * contract.soil_timestep(sel["radius"], sel["owner"], spec["materials"])
    pw, st = res["pwave"][1], res["stiffness"][1]
    assert pw["timestep_mean_s"] == pytest.approx(0.5 * pw["critical_timestep_s"], rel=1e-9)
    assert 2.0 * pw["timestep_mean_s"] < st["timestep_mean_s"] <= cap * (1 + 1e-9)
    assert st["steps"] < 0.5 * pw["steps"]
    assert st["peak_shear_stress_kpa"] == pytest.approx(pw["peak_shear_stress_kpa"], rel=0.10)
    dv = [r[2].vertical_disp_mm.iloc[-1] for r in res.values()]
    assert abs(dv[1] - dv[0]) < 0.1 * 2 * 0.0025e3  # within a tenth of a soil diameter
    est = json.loads((res["stiffness"][0] / "estimate.json").read_text())
    assert est["timestep_rule"] == "stiffness" and est["timestep_s"] == pytest.approx(cap, rel=1e-12)
    bad = load_config("paper", overrides={"dst": dict(over, timestep_rule="stiffness",
                                                      density_scaling=True)})
    with pytest.raises(InputError, match="density_scaling"):
        export_dst(fine_block_sample, tmp_path / "bad", variant="unbreakable", normal_stress_kpa=200.0,
                   cfg=bad)
    with pytest.raises(InputError, match="serial only"):  # no MPI resume of a stiffness run
        resume_dst(res["stiffness"][0], mpi=2)
    # bonded blocks: the pwave step is the cap (the stepper may only shorten it)
    cfg = load_config("paper", overrides={"dst": dict(over, timestep_rule="stiffness")})
    run_dir, fr = run_dst(fine_block_sample, tmp_path / "fractured", variant="fractured",
                          normal_stress_kpa=200.0, cfg=cfg, threads=THREADS, show_progress=False)
    assert fr["status"] == "ok" and fr["timestep_rule"] == "stiffness"
    assert 0.5 * 0.5 * fr["critical_timestep_s"] < fr["timestep_mean_s"] <= 0.5 * fr["critical_timestep_s"] * (1 + 1e-9)
