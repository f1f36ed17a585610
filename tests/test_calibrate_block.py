"""Block calibration (issue 15): point-load conversion, root search, void rule, peak finding,
the calibrated materials profile, and the parallel-bond criterion (numpy side)."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import yaml

from srmyade.calibrate import point_load
from srmyade.calibrate.block import first_peak
from srmyade.calibrate.strength_search import UnreachableTarget, find_strength
from srmyade.config import ConfigError, load_config, materials_profile_label
from srmyade.pack.voids import balls_in_voids, grown_half_extents
from srmyade.yade_scripts import srm_contract as contract


# --------------------------------------------------------------------------- ISRM point load
def test_point_load_hand_computed():
    # W = D = 50 mm, P = 1 kN: De^2 = 4 * 2500 / pi = 3183.10 mm^2, De = 56.419 mm,
    # Is = 1000 / 3183.10 = 0.314159 MPa, F = (56.419 / 50)^0.45 = 1.05586,
    # Is(50) = 0.331707 MPa, UCS = 22 Is(50) = 7.2976 MPa
    r = point_load.point_load_ucs(1.0, 50.0, 50.0)
    assert r["De_mm"] == pytest.approx(56.4190, abs=1e-4)
    assert r["Is_mpa"] == pytest.approx(0.314159, abs=1e-6)
    assert r["F"] == pytest.approx(1.05586, abs=1e-5)
    assert r["Is50_mpa"] == pytest.approx(0.331707, abs=1e-6)
    assert r["ucs_eq_mpa"] == pytest.approx(7.2976, abs=1e-4)
    # at De = 50 mm the size factor is exactly 1
    w = math.pi * 2500.0 / (4.0 * 40.0)  # W D = pi 50^2 / 4 with D = 40
    assert point_load.size_factor(point_load.equivalent_diameter_mm(w, 40.0)) == pytest.approx(1.0)


def test_point_load_inverse_and_k():
    p = point_load.force_for_ucs_kn(4.3, 55.0, 40.0)
    assert point_load.point_load_ucs(p, 55.0, 40.0)["ucs_eq_mpa"] == pytest.approx(4.3, rel=1e-12)
    assert point_load.point_load_ucs(p, 55.0, 40.0, k=25.0)["ucs_eq_mpa"] == pytest.approx(4.3 * 25 / 22)
    # a 64 mm block of W 55 mm, D 40 mm needs about 0.7 kN for 4.3 MPa (issue 15)
    assert 0.5 < p < 0.9
    with pytest.raises(ValueError, match="must be > 0"):
        point_load.equivalent_diameter_mm(0.0, 40.0)


# --------------------------------------------------------------------------- root search
def test_root_search_synthetic_monotone_response():
    calls = []

    def response(x):  # UCS_eq of bond strength x, mildly non-proportional
        calls.append(x)
        return 0.9 * x ** 0.85

    r = find_strength(response, 4.3, 1.5, bounds=(0.05, 200.0), tolerance=0.01)
    truth = (4.3 / 0.9) ** (1 / 0.85)
    assert r.converged
    assert r.x == pytest.approx(truth, rel=0.015)
    assert len(calls) <= 4  # proportional first step, then secants on log-log


def test_root_search_resumes_from_history():
    def response(x):
        return 2.0 * x

    first = find_strength(response, 4.3, 1.0, bounds=(0.05, 200.0), tolerance=0.01, max_evaluations=1)
    assert not first.converged and len(first.history) == 1
    calls = []
    again = find_strength(lambda x: calls.append(x) or response(x), 4.3, 1.0, bounds=(0.05, 200.0),
                          tolerance=0.01, history=first.history)
    assert again.converged and again.x == pytest.approx(2.15, rel=0.01)
    assert 1.0 not in calls  # the finished evaluation is not run again


@pytest.mark.parametrize("resp, reached", [(lambda x: min(x, 2.0), "1.5..2"),
                                           (lambda x: 10.0 + x, "10.05..11.5")])
def test_root_search_unreachable_names_range(resp, reached):
    with pytest.raises(UnreachableTarget, match=rf"gave {reached}.*0\.05\.\.200"):
        find_strength(resp, 4.3, 1.5, bounds=(0.05, 200.0), tolerance=0.02)


# --------------------------------------------------------------------------- void rule
def _cubic_lattice(a: float, n: int):
    g = (np.arange(n) - (n - 1) / 2) * a
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    return pos, np.full(len(pos), a / 2)


def test_void_rules_on_a_cuboid_of_known_volume():
    a = 1.0
    pos, rad = _cubic_lattice(a, 15)
    vol = 4 / 3 * np.pi * rad ** 3
    phi = np.pi / 6  # simple cubic solid fraction
    h = np.array([2.5, 1.5, 0.5]) * a  # 5 x 3 x 1 lattice cells, centred on a lattice point
    fr = [(np.zeros(3), h, np.eye(3))]
    V = 8 * np.prod(h)
    centre = balls_in_voids(pos, rad, fr, "centre")
    assert centre.sum() == 15 and vol[centre].sum() / V == pytest.approx(phi)
    # touch: a box 0.1 a larger on each side meets the 15 spheres inside and those of the
    # face-adjacent cells (distance 0.4 a < a/2): 2 (3 x 1) + 2 (5 x 1) + 2 (5 x 3) = 46; the edge
    # cells lie 0.4 sqrt(2) a = 0.57 a away and are not touched
    big = [(np.zeros(3), h + 0.1 * a, np.eye(3))]
    touch = balls_in_voids(pos, rad, big, "touch")
    assert touch.sum() == 61 and balls_in_voids(pos, rad, big, "centre").sum() == 15
    assert vol[touch].sum() / (8 * np.prod(h + 0.1 * a)) == pytest.approx(61 * np.pi / 6 / (8 * 2.6 * 1.6 * 0.6))
    # the grown box holds V / phi of space: prod(h + delta) = prod(h) / phi
    g = grown_half_extents(h, phi)
    assert np.prod(g) == pytest.approx(np.prod(h) / phi, rel=1e-9)
    assert np.allclose(g - h, (g - h)[0])


def test_volume_rule_removes_the_cuboid_volume_on_average():
    rng = np.random.default_rng(5)
    pos, rad = _cubic_lattice(1.0, 21)
    pos = pos + rng.normal(0, 0.05, pos.shape)  # a lattice is exact enough; jitter breaks alignment
    vol = 4 / 3 * np.pi * rad ** 3
    phi = np.pi / 6
    ratios = {"centre": [], "volume": []}
    for _ in range(300):
        h = rng.uniform([1.0, 0.5, 0.2], [4.0, 2.0, 1.0])
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        c = rng.uniform(-2, 2, 3)
        for rule in ratios:
            hit = balls_in_voids(pos, rad, [(c, h, q)], rule, phi)
            ratios[rule].append(vol[hit].sum() / (8 * np.prod(h)))
    assert np.mean(ratios["volume"]) == pytest.approx(1.0, abs=0.08)
    assert np.mean(ratios["centre"]) == pytest.approx(phi, abs=0.05)
    with pytest.raises(ValueError, match="void rule"):
        balls_in_voids(pos, rad, [(c, h, q)], "overlap")


# --------------------------------------------------------------------------- peak finding
def _curve(force, strain, cracks):
    return pd.DataFrame({"axial_force_kn": force, "axial_strain": strain,
                         "cracks_tensile": cracks, "cracks_shear": np.zeros_like(cracks)})


def test_first_peak_ignores_rattle_and_compaction():
    e = np.linspace(0, 0.3, 3001)
    f = np.where(e < 0.08, 2.5 * e, 0.0)  # linear loading to 0.2 kN at 8 % strain, then failure
    f = np.where(e > 0.15, 10 * (e - 0.15), f)  # compaction of the fragments: 1.5 kN at the end
    f[400:403] = 0.001  # a rattle dip at 4 % strain after the first crack (3 records)
    cracks = (e > 0.03).astype(int)
    i, dropped = first_peak(_curve(f, e, cracks))
    assert dropped and e[i] == pytest.approx(0.08, abs=2e-4) and f[i] == pytest.approx(0.2, rel=1e-3)
    # no failure drop at all: the largest force
    i, dropped = first_peak(_curve(2.5 * e, e, cracks))
    assert not dropped and i == len(e) - 1


# --------------------------------------------------------------------------- parallel bond
def test_parallel_bond_stresses_and_failures():
    rb = 1e-3
    A, I, J = np.pi * rb ** 2, np.pi * rb ** 4 / 4, np.pi * rb ** 4 / 2
    s, t = contract.parallel_bond_stresses(-2.0, 3.0, 4e-4, 5e-4, rb)
    assert s == pytest.approx(2.0 / A + 4e-4 * rb / I)
    assert t == pytest.approx(3.0 / A + 5e-4 * rb / J)
    s0, t0 = contract.parallel_bond_stresses(-2.0, 3.0, 4e-4, 5e-4, rb, beta=0.0)
    assert s0 == pytest.approx(2.0 / A) and t0 == pytest.approx(3.0 / A)
    # a bond in compression that fails by bending alone
    lim = 1.5e6 * A
    tens, shear = contract.parallel_bond_failures([5.0, 5.0, 0.0], [0.0, 0.0, 6.0], [3e-3, 1e-4, 0.0],
                                                  [0.0, 0.0, 0.0], [rb] * 3, [lim] * 3, [lim] * 3)
    assert tens.tolist() == [True, False, False] and shear.tolist() == [False, False, True]


def test_pair_kn_pfc_and_yade():
    e = 1.7e8
    assert contract.pair_kn(e, 2e-3, 2e-3, "pfc") == pytest.approx(e * 2e-3)
    assert contract.pair_kn(e, 2e-3, 2e-3, "yade") == pytest.approx(e * 2e-3)
    # 0.2 mm block ball against a 4.9 mm soil ball: YADE's kn is r_max / r_min = 24.5 x PFC's
    ratio = contract.pair_kn(e, 0.2e-3, 4.9e-3, "yade") / contract.pair_kn(e, 0.2e-3, 4.9e-3, "pfc")
    assert ratio == pytest.approx(24.5)
    with pytest.raises(contract.SpecError, match="pair_stiffness"):
        contract.pair_kn(e, 1.0, 1.0, "linear")


# --------------------------------------------------------------------------- calibrated profile
def _cal_file(tmp_path, k=0.05, strength=4.2):
    p = tmp_path / "block_calibration.yaml"
    p.write_text(yaml.safe_dump({
        "block": {"bond_tensile_mpa": strength, "bond_shear_mpa": strength},
        "bond_law": {"moment_strength": False},
        "calibration": {"rmax_over_D": k}}))
    return p


def test_calibrated_profile_reads_the_file(tmp_path):
    p = _cal_file(tmp_path)
    cfg = load_config({"materials": {"profile": "calibrated", "calibration_block": str(p)}})
    assert cfg.materials.block.bond_tensile_mpa == 4.2 and cfg.materials.block.bond_shear_mpa == 4.2
    assert cfg.materials.bond_law.moment_strength is False
    assert cfg.materials.block.young_mpa == 110.0  # what the file does not set stays Table 3's
    assert cfg.materials.soil.friction == 0.452  # the shipped soil calibration (issue 16)
    label = materials_profile_label(cfg.materials)
    assert label.startswith("calibrated (block: ") and str(p) in label
    assert "soil: srmyade/presets/calibrated_soil.yaml" in label
    assert load_config({"materials": {"profile": "table3"}}).materials.block.bond_tensile_mpa == 1.5
    assert materials_profile_label(load_config({"materials": {"profile": "table3"}}).materials) == "table3"


def test_calibrated_profile_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such file.*srmyade calibrate block"):
        load_config({"materials": {"profile": "calibrated", "calibration_block": str(tmp_path / "x.yaml")}})
    p = _cal_file(tmp_path, k=0.1)
    with pytest.raises(ConfigError, match="D/10 but block_balls.rmax_over_D is 0.05"):
        load_config({"materials": {"profile": "calibrated", "calibration_block": str(p)}})
    bad = tmp_path / "bad.yaml"
    bad.write_text("soil: {friction: 0.4}\n")
    with pytest.raises(ConfigError, match="not a block calibration file"):
        load_config({"materials": {"profile": "calibrated", "calibration_block": str(bad)}})


# --------------------------------------------------------------------------- bad meshes
def test_block_mesh_must_be_watertight_and_star_shaped(tmp_path):
    import trimesh

    from srmyade.calibrate.specimen import mesh_shape
    from srmyade.errors import InputError

    box = trimesh.creation.box((0.06, 0.05, 0.04))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-1], process=False)
    open_box.export(tmp_path / "open.stl")
    with pytest.raises(InputError, match="not watertight"):
        mesh_shape(tmp_path / "open.stl", 0.064)
    ring = trimesh.creation.annulus(r_min=0.02, r_max=0.03, height=0.01)
    ring.export(tmp_path / "ring.stl")
    with pytest.raises(InputError):
        mesh_shape(tmp_path / "ring.stl", 0.064)
    # a closed convex block is accepted and scaled to D = 64 mm (intermediate extent)
    box.export(tmp_path / "box.stl")
    shape, basis, name = mesh_shape(tmp_path / "box.stl", 0.064)
    from srmyade.calibrate.specimen import principal_basis

    assert name == "box" and principal_basis(shape)[1][1] == pytest.approx(0.064, rel=0.02)


def test_config_keys_win_over_the_calibration_and_are_named(tmp_path):
    p = _cal_file(tmp_path)
    cfg = load_config({"materials": {"profile": "calibrated", "calibration_block": str(p),
                                     "block": {"bond_shear_mpa": 9.0}}})
    assert cfg.materials.block.bond_tensile_mpa == 4.2 and cfg.materials.block.bond_shear_mpa == 9.0
    assert cfg.materials.calibration_overrides == ["materials.block.bond_shear_mpa"]
    assert materials_profile_label(cfg.materials).endswith("overridden by the config: "
                                                           "materials.block.bond_shear_mpa")


def _evaluations(path, k, table):
    """An evaluations.csv of finished tests: ``table`` maps (strength, variant) to UCS_eq by seed."""
    import csv

    from srmyade.calibrate.block import EVAL_COLUMNS

    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=EVAL_COLUMNS)
        w.writeheader()
        for (x, variant), ucs in table.items():
            for seed, u in enumerate(ucs, start=1):
                w.writerow({"bond_strength_mpa": x, "seed": seed, "rmax_over_D": k, "variant": variant,
                            "rate_m_s": 0.05, "purpose": "search" if variant == "intact" else "companion",
                            "peak_force_kn": 0.15 * u, "De_mm": 58.0, "ucs_eq_mpa": u, "width_mm": 64.0,
                            "height_mm": 42.0, "strain_at_peak": 0.1, "cracks_tensile": 5, "cracks_shear": 0,
                            "cracks_by_moment": 3, "n_balls": 575, "n_bonds": 1100, "steps": 20000,
                            "wall_s": 20.0, "post_peak_drop_seen": u < 8, "status": "ok", "run_dir": "runs/x"})


@pytest.mark.parametrize("statistic", ["median", "mean"])
def test_calibration_statistic_with_a_ball_model_that_does_not_fail(tmp_path, monkeypatch, statistic):
    """Seed 3 of 5 never fails (UCS_eq 30 MPa): the median of the others' 4.3 MPa matches the
    target at 3 MPa, the mean (9.4 MPa) matches nothing. Resumed from finished tests: no YADE."""
    import srmyade.calibrate.block_plots as plots
    from srmyade.calibrate.block import CalibrationFailed, calibrate_block

    monkeypatch.setattr(plots, "plot_block_calibration", lambda *a, **k: None)
    k = 1.0 / 15
    cfg = load_config("paper", overrides={"materials": {"profile": "table3"}, "calibrate_block": {
        "rmax_over_D": k, "seeds": [1, 2, 3, 4, 5], "statistic": statistic, "rate_check": False,
        "max_evaluations": 2}})
    _evaluations(tmp_path / "evaluations.csv", k, {
        (1.5, "intact"): [2.0, 2.1, 2.2, 1.9, 2.0], (1.5, "fractured"): [1.8] * 5,
        (3.0, "intact"): [4.2, 4.3, 30.0, 4.4, 4.3], (3.0, "fractured"): [3.6, 3.7, 25.0, 3.9, 3.8]})
    if statistic == "mean":
        with pytest.raises(CalibrationFailed, match="closest bond strength 1.5 MPa gives UCS_eq 2.04 MPa"):
            calibrate_block(cfg, tmp_path, log=lambda *a: None)
        return
    s = calibrate_block(cfg, tmp_path, log=lambda *a: None)
    assert s["bond_tensile_mpa"] == s["bond_shear_mpa"] == 3.0
    assert s["statistic"] == "median" and s["achieved_ucs_mpa"] == 4.3
    assert s["ucs_eq_mean_mpa"] == pytest.approx(9.44) and s["fractured_ucs_eq_mpa"] == 3.8
    cal = yaml.safe_load((tmp_path / "block_calibration.yaml").read_text())
    assert cal["calibration"]["statistic"] == "median" and cal["calibration"]["rmax_over_D"] == k
    assert cal["block"]["bond_tensile_mpa"] == 3.0
