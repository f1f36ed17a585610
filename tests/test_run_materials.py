"""Run stage without YADE: PFC -> YADE mapping numbers, shear velocity, export contract and errors."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from srmyade.config import load_config
from srmyade.errors import InputError
from srmyade.run.estimate import estimate_run, format_estimate
from srmyade.run.export import export_dst, export_ucs, shear_velocity_from_inertial
from srmyade.run.materials import bond_force_limits, pfc_linear_kn, yade_kn, yade_materials
from srmyade.run.synthetic import make_test_sample

TABLE3 = {"materials": {"profile": "table3"}}  # the mapping of the paper's own numbers


def test_linear_stiffness_matches_pfc_for_equal_balls():
    mats = yade_materials(load_config(TABLE3).materials)
    r = 0.005
    for name, e_star in (("soil", 10e6), ("block", 110e6), ("soil_block", 110e6)):
        m = mats[name]
        kn = yade_kn(m["young"], r, m["young"], r)
        # PFC deformability: kn = pi r^2 E* / (2 r) = pi r E* / 2
        assert kn == pytest.approx(math.pi * r * e_star / 2, rel=1e-12)
        assert kn == pytest.approx(pfc_linear_kn(e_star, r, r), rel=1e-12)
        assert m["poisson"] * kn == pytest.approx(0.5 * kn)  # ks/kn = 0.5 (Table 3)
    assert yade_kn(mats["block"]["young"], r, mats["block"]["young"], r) == pytest.approx(8.6394e5, rel=1e-4)


def test_bond_limits_equal_parallel_bond_strength_times_area():
    m = yade_materials(load_config({"materials": {"profile": "table3"}}).materials)["block"]
    r1, r2 = 0.005, 0.007
    fn, fs = bond_force_limits(m["normal_cohesion"], m["shear_cohesion"], r1, r2)
    area = math.pi * min(r1, r2) ** 2
    assert fn == pytest.approx(1.5e6 * area, rel=1e-12)
    assert fs == pytest.approx(1.5e6 * area, rel=1e-12)
    assert fn == pytest.approx(117.81, abs=0.01)  # YADE-NOTES: measured 117.8 N at r = 5 mm
    # the shear limit grows with the compressive normal force (Fn tan(phi))
    _, fs2 = bond_force_limits(m["normal_cohesion"], m["shear_cohesion"], r1, r2, fn=100.0,
                               friction_angle=m["friction_angle"])
    assert fs2 - fs == pytest.approx(65.0, rel=1e-9)


def test_rolling_and_friction_mapping():
    mats = yade_materials(load_config(TABLE3).materials)
    assert mats["soil"]["eta_roll"] == pytest.approx(0.025)  # mu_r 0.05 / 2
    assert mats["clump"]["eta_roll"] == pytest.approx(0.05)  # Table 4 mu_r 0.10
    assert mats["block"]["eta_roll"] == 0.0
    assert math.tan(mats["soil"]["friction_angle"]) == pytest.approx(0.5)
    assert math.tan(mats["soil_block"]["friction_angle"]) == pytest.approx(0.65)
    assert mats["soil_block"]["rolling"] == pytest.approx(0.10)
    # YADE kr = alpha ks R1 R2 equals PFC kr = ks Rbar^2 for equal balls
    r = 0.004
    assert mats["soil"]["alpha_kr"] * r * r == pytest.approx((r * r / (2 * r)) ** 2)


def test_shear_velocity_inverts_inertial_number():
    v = shear_velocity_from_inertial(1e-3, height=0.4, diameter=0.0098, density=1850.0,
                                     normal_stress_pa=1e5)
    inertial = (v / 0.4) * 0.0098 * math.sqrt(1850.0 / 1e5)
    assert inertial == pytest.approx(1e-3, rel=1e-12)
    assert v == pytest.approx(0.2999, rel=1e-3)
    with pytest.raises(InputError):
        shear_velocity_from_inertial(0.0, height=0.4, diameter=0.01, density=1850, normal_stress_pa=1e5)


@pytest.fixture
def sample_dir(tmp_path):
    make_test_sample(tmp_path / "sample", diameter=0.05, height=0.03,
                     blocks=[((0.0, 0.0, 0.015), 0.008)], block_ball_radius=0.002, fracture=True)
    return tmp_path / "sample"


def test_export_writes_contract(sample_dir, tmp_path):
    cfg = load_config("paper", overrides={"dst": {"rotation_snapshots_mm": [1.0]}})
    run = export_dst(sample_dir, tmp_path / "run", variant="fractured", normal_stress_kpa=150, cfg=cfg)
    for f in ("spec.json", "run_dst.py", "srm_common.py", "sample.npz"):
        assert (run / f).is_file(), f
    spec = json.loads((run / "spec.json").read_text())
    assert spec["variant"] == "fractured" and spec["normal_stress_pa"] == 150e3
    num = spec["numerics"]
    assert num["shear_displacement"] == pytest.approx(0.10 * 0.05)
    st = spec["sample_stats"]
    v = shear_velocity_from_inertial(1e-3, height=st["sample_height"], diameter=st["d_mean"],
                                     density=1850.0, normal_stress_pa=150e3)
    assert num["shear_velocity"] == pytest.approx(v)
    assert spec["output"]["rotation_snapshots_mm"] == [1.0]
    assert "config" in spec["provenance"] and "versions" in spec["provenance"]
    # the sample's soil balls (r 2.4-2.5 mm) are not the soil calibration's (r 4.8-5.0 mm): said
    note = ("the sample's soil balls (r 2.40-2.50 mm) are not those the soil was calibrated with "
            "(r 4.80-5.00 mm)")
    assert spec["materials_profile"].startswith("calibrated (block: ") and note in spec["materials_profile"]
    assert any(note in w for w in spec["warnings"])
    t3 = json.loads((export_dst(sample_dir, tmp_path / "t3", variant="soil", normal_stress_kpa=150,
                                cfg=load_config(TABLE3)) / "spec.json").read_text())
    assert t3["materials_profile"] == "table3" and not any("soil balls" in w for w in t3.get("warnings", []))
    est = estimate_run(run, threads=2)
    assert est["shear_steps"] == math.ceil(num["shear_displacement"] / (v * est["timestep_s"]))
    assert "balls" in format_estimate(est)


def test_export_velocity_override(sample_dir, tmp_path):
    cfg = load_config("paper", overrides={"dst": {"shear_velocity_m_s": 0.02}})
    run = export_dst(sample_dir, tmp_path / "r", variant="soil", normal_stress_kpa=100, cfg=cfg)
    assert json.loads((run / "spec.json").read_text())["numerics"]["shear_velocity"] == 0.02


def test_export_errors_name_the_fix(sample_dir, tmp_path):
    cfg = load_config("paper")
    with pytest.raises(InputError, match="no sample.npz"):
        export_dst(tmp_path / "nothing", tmp_path / "r", variant="soil", normal_stress_kpa=100, cfg=cfg)
    with pytest.raises(InputError, match="unknown variant"):
        export_dst(sample_dir, tmp_path / "r", variant="cracked", normal_stress_kpa=100, cfg=cfg)
    for bad in (0.0, -50.0):
        with pytest.raises(InputError, match="must be > 0"):
            export_dst(sample_dir, tmp_path / "r", variant="soil", normal_stress_kpa=bad, cfg=cfg)
    with pytest.raises(InputError, match="block 7 not in"):
        export_ucs(sample_dir, tmp_path / "u", cfg=cfg, block=7)


def test_cli_reports_bad_input(sample_dir, tmp_path, capsys):
    from srmyade.cli import main

    assert main(["run", "dst", str(tmp_path / "none"), "--normal-stress-kpa", "100",
                 "--out", str(tmp_path / "r")]) == 1
    assert "no sample.npz" in capsys.readouterr().err
    assert main(["run", "dst", str(sample_dir), "--out", str(tmp_path / "r")]) == 1
    assert "--normal-stress-kpa" in capsys.readouterr().err
    assert main(["run", "dst", "--resume", str(tmp_path)]) == 1
    assert "not a run directory" in capsys.readouterr().err
    assert main(["run", "dst", str(sample_dir), "--normal-stress-kpa", "100", "--variant", "soil",
                 "--out", str(tmp_path / "ok"), "--no-run"]) == 0
    assert (tmp_path / "ok" / "spec.json").is_file()


def test_synthetic_sample_layout(sample_dir):
    d = np.load(sample_dir / "sample.npz")
    own, void = d["ball_owner"], d["ball_in_void"]
    # fractured bonds never touch void balls, intact bonds are a superset
    assert not void[d["bonds"]].any()
    assert len(d["bonds_intact"]) > len(d["bonds"]) > 0
    # bonds only inside one block
    assert np.all(own[d["bonds_intact"][:, 0]] == own[d["bonds_intact"][:, 1]])
    assert np.all(own[d["bonds_intact"]] >= 0)
    # bonded balls touch (FCC nearest neighbours)
    p, r = d["ball_pos"], d["ball_radius"]
    gap = np.linalg.norm(p[d["bonds"][:, 0]] - p[d["bonds"][:, 1]], axis=1) - r[d["bonds"]].sum(1)
    assert np.allclose(gap, 0, atol=1e-12)
    # every ball inside the box
    R = 0.5 * float(d["box_diameter"])
    assert np.all(np.hypot(p[:, 0], p[:, 1]) + r <= R + 1e-12)
    assert np.all(p[:, 2] - r >= -1e-12)


def test_paper_scale_estimate_numbers():
    from srmyade.run.estimate import paper_scale_estimate

    e = paper_scale_estimate(threads=2)
    dt = 0.5 * 0.0048 * math.sqrt(1850.0 / (0.5 * math.pi * 10e6))
    assert e["timestep_s"] == pytest.approx(dt) and dt == pytest.approx(2.604e-5, rel=1e-3)
    assert e["shear_velocity_m_s"] == pytest.approx(0.2999, rel=1e-3)
    shear_steps = 0.056 / (e["shear_velocity_m_s"] * dt)
    assert e["steps"] > shear_steps
    assert e["wall_time_s"] == pytest.approx(78000 * e["steps"] / 7.8e5)


def test_paper_scale_srm_estimate_counts_the_paper_sample():
    """The printed S-RM projection is the built paper sample's (4.67 M balls in its fractured
    variant, 0.2 mm balls in its 10 mm blocks at D/20), not a guess: dt = 0.5 r_min sqrt(rho / E)."""
    from srmyade.run.estimate import PAPER_BLOCK_R_MIN, PAPER_SRM_BALLS, format_paper_scale, paper_scale_estimate

    assert PAPER_SRM_BALLS == 4_672_520 and PAPER_BLOCK_R_MIN == pytest.approx(2e-4)
    e = paper_scale_estimate(threads=2, n_balls=PAPER_SRM_BALLS, block_r_min=PAPER_BLOCK_R_MIN)
    dt = 0.5 * 2e-4 * math.sqrt(2500.0 / (0.5 * math.pi * 110e6))
    assert e["timestep_s"] == pytest.approx(dt) and dt == pytest.approx(3.80e-7, rel=1e-2)
    assert e["wall_time_s"] == pytest.approx(4_672_520 * e["steps"] / 7.8e5)
    line = format_paper_scale(2)
    assert "4.7 M balls" in line and f"{e['wall_time_s'] / 86400:.0f} days" in line


def test_estimate_uses_the_density_scaling_time_step(sample_dir, tmp_path):
    from srmyade.run.estimate import estimate_run

    steps = {}
    for on in (False, True):
        cfg = load_config("demo", overrides={"dst": {"density_scaling": on, "density_scaling_factor": 2.0}})
        run = export_dst(sample_dir, tmp_path / f"ds{on}", variant="fractured", normal_stress_kpa=100,
                         cfg=cfg)
        spec = json.loads((run / "spec.json").read_text())
        est = estimate_run(run, threads=1)
        assert est["timestep_s"] == pytest.approx(spec["density_scaling"]["target_timestep_s"])
        num = spec["numerics"]
        assert est["shear_steps"] == math.ceil(num["shear_displacement"] / (num["shear_velocity"] * est["timestep_s"]))
        steps[on] = est["shear_steps"]
    assert steps[True] == pytest.approx(steps[False] / 2, abs=1)


def test_estimate_consolidation_follows_the_samples_protocol(sample_dir, tmp_path):
    """A compacted sample's run is estimated with the compacted consolidation time (measured),
    any other with 0.6 s of simulated time per m of sample height."""
    from srmyade.run.estimate import consolidation_time_per_height, estimate_run

    run = export_dst(sample_dir, tmp_path / "c", variant="fractured", normal_stress_kpa=500,
                     cfg=load_config("demo"))
    spec = json.loads((run / "spec.json").read_text())
    height = spec["sample_stats"]["sample_height"]
    est = estimate_run(run, threads=1)
    assert spec["sample_stats"]["sample_state"] is None  # a sample built before the protocols: loose
    assert est["consolidation_steps"] == math.ceil(0.6 * height / est["timestep_s"])
    spec["sample_stats"]["sample_state"] = {"soil_protocol": "compacted"}
    (run / "spec.json").write_text(json.dumps(spec))
    est_c = estimate_run(run, threads=1)
    per_m = consolidation_time_per_height("compacted", 500.0)
    assert per_m < 0.6
    assert est_c["consolidation_steps"] == math.ceil(per_m * height / est["timestep_s"])
    assert est_c["shear_steps"] == est["shear_steps"]
    del spec["sample_stats"]["sample_state"]  # a spec written before the protocols existed: loose
    (run / "spec.json").write_text(json.dumps(spec))
    assert estimate_run(run, threads=1)["consolidation_steps"] == est["consolidation_steps"]


def test_export_writes_the_estimate_and_a_bad_one_reads_as_none(sample_dir, tmp_path):
    from srmyade.run.estimate import estimate_run, read_estimate

    cfg = load_config("demo")
    run = export_dst(sample_dir, tmp_path / "r", variant="fractured", normal_stress_kpa=100,
                     cfg=cfg, threads=1)
    est = read_estimate(run)
    assert est == pytest.approx(estimate_run(run, threads=1)) and est["threads"] == 1
    # balls x steps at the one-thread throughput of docs/benchmarks.md (5.4e5 particle-steps/s)
    spec = json.loads((run / "spec.json").read_text())
    assert est["n_balls"] == spec["sample_stats"]["n_balls"]
    assert est["wall_time_s"] == pytest.approx(
        est["n_balls"] * (est["consolidation_steps"] + est["shear_steps"]) / 5.4e5, rel=1e-6)
    (run / "estimate.json").write_text("{not json")
    assert read_estimate(run) is None
    (run / "estimate.json").unlink()
    assert read_estimate(run) is None


def test_the_run_records_the_samples_own_seed(sample_dir, tmp_path):
    """`srmyade build --seed N` overrides the config's seed: the export copies sample.json's
    seed into the spec and the report's provenance reads it from there; a sample without a
    sample.json falls back to the config's seed."""
    import pandas as pd

    from srmyade.post.parse import RunData

    def provenance(run):
        spec = json.loads((run / "spec.json").read_text())
        return RunData(run, run.name, "intact", 100.0, "ok", True, pd.DataFrame(), pd.DataFrame(),
                       spec=spec).provenance

    cfg = load_config("demo")  # seed 7
    bare = export_dst(sample_dir, tmp_path / "bare", variant="intact", normal_stress_kpa=100, cfg=cfg)
    assert json.loads((bare / "spec.json").read_text())["sample_stats"]["sample_seed"] is None
    assert provenance(bare)["seed"] == cfg.seed == 7
    (sample_dir / "sample.json").write_text(json.dumps({"seed": 42}))
    run = export_dst(sample_dir, tmp_path / "r", variant="intact", normal_stress_kpa=100, cfg=cfg)
    assert json.loads((run / "spec.json").read_text())["sample_stats"]["sample_seed"] == 42
    assert provenance(run)["seed"] == 42
