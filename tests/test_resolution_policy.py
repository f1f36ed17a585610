"""Block resolution policy by size class (issue 18 item 3): config, pack, records, crack counts."""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from srmyade.config import ConfigError, load_config
from srmyade.generate.io import GeneratedSet
from srmyade.pack import RadialShape, build_block_models, shape_volume, sphere_directions
from srmyade.pack.resolution import block_rmax_over_D, calibration_warnings, policy_record, resolution_calibrations
from srmyade.post.cracks_by_size import cracks_by_size, markdown_table
from srmyade.run.export import export_dst
from srmyade.run.materials import cohesion_from_pfc
from srmyade.run.synthetic import make_test_sample
from srmyade.yade_scripts.srm_contract import BOND_CLASS_KEYS, bond_cohesions, check_spec

COARSE = [{"d_max_mm": 25.0, "rmax_over_D": 0.1}]


def _bb(policy=None, base="paper"):
    over = {"block_balls": {"resolution_by_size": policy}} if policy is not None else None
    return load_config(base, overrides=over).block_balls


# --------------------------------------------------------------------------- config
def test_default_is_uniform_paper_resolution():
    for base in ("paper", "demo"):
        bb = load_config(base).block_balls
        assert bb.resolution_by_size is None
        assert np.all(block_rmax_over_D([5.0, 20.0, 80.0, 300.0], bb) == bb.rmax_over_D)
    assert load_config("paper").block_balls.rmax_over_D == 0.05  # D/20 stays the default


def test_classes_pick_the_first_upper_bound_at_or_above_D():
    bb = _bb([{"d_max_mm": 20, "rmax_over_D": 0.125}, {"d_max_mm": 40, "rmax_over_D": 0.1}])
    got = block_rmax_over_D([10.0, 20.0, 20.5, 40.0, 40.01, 80.0], bb)
    assert got.tolist() == [0.125, 0.125, 0.1, 0.1, 0.05, 0.05]


@pytest.mark.parametrize("policy, match", [
    ([{"d_max_mm": 20, "rmax_over_D": 0.6}], r"resolution_by_size\[0\]\.rmax_over_D = 0\.6: must be > 0 and <= 0\.5"),
    ([{"d_max_mm": 20, "rmax_over_D": 0.0}], r"resolution_by_size\[0\]\.rmax_over_D = 0\.0: must be > 0"),
    ([{"d_max_mm": 40, "rmax_over_D": 0.1}, {"d_max_mm": 20, "rmax_over_D": 0.1}],
     r"resolution_by_size\[1\]\.d_max_mm = 20\.0: must be > block_balls\.resolution_by_size\[0\]\.d_max_mm \(40\.0\)"),
    ([{"d_max_mm": 20, "rmax_over_D": 0.1}, {"d_max_mm": 20, "rmax_over_D": 0.2}],
     r"\[1\]\.d_max_mm = 20\.0: must be >"),
    ([{"d_max_mm": 20}], r"resolution_by_size\[0\]\.rmax_over_D: missing"),
    ([{"rmax_over_D": 0.1}], r"resolution_by_size\[0\]\.d_max_mm: missing"),
    ([{"d_max_mm": -5, "rmax_over_D": 0.1}], r"\[0\]\.d_max_mm = -5\.0: must be > 0"),
    ([{"d_max_mm": 20, "rmax_over_d": 0.1}], r"unknown key block_balls\.resolution_by_size\[0\]\.rmax_over_d"),
    (0.1, r"block_balls\.resolution_by_size = 0\.1: must be a list"),
])
def test_bad_policies_are_named(policy, match):
    with pytest.raises(ConfigError, match=match):
        _bb(policy)


# --------------------------------------------------------------------------- pack
def _generated(D_mm):
    """Generated-style blocks: the first builtin SH shape scaled to each intermediate extent D."""
    from srmyade.sh import load_library, normalise

    unit, _, _ = normalise(load_library("builtin:vcctl").coeffs[0])
    u = sphere_directions(4000)
    th, ph = np.arccos(u[:, 2]), np.arctan2(u[:, 1], u[:, 0])
    extent = np.ptp((u * RadialShape.from_sh(unit, 1.0).radius(th, ph)[:, None])[:, 1])
    scale = np.asarray(D_mm, float) * 1e-3 / extent
    vol = []
    for s in scale:
        shape = RadialShape.from_sh(unit, float(s))
        b = shape.r_max * 1.02
        vol.append(shape_volume(shape.contains, -np.full(3, b), np.full(3, b), n=96))
    K = len(scale)
    return GeneratedSet(block_coeffs=np.repeat(unit[None], K, axis=0), block_scale=scale,
                        block_D_mm=np.asarray(D_mm, float), block_volume_mm3=np.array(vol) * 1e9,
                        block_class=np.zeros(K, int), frac_block=np.zeros(0, int),
                        frac_center=np.zeros((0, 3)), frac_half_extents=np.zeros((0, 3)),
                        frac_rotation=np.zeros((0, 3, 3)), frac_theta_deg=np.zeros(0),
                        frac_gamma_deg=np.zeros(0), degree=unit.shape[-1] - 1)


@pytest.fixture(scope="module")
def two_builds():
    """A 20 mm and a 40 mm block, uniform D/20 and with the 20 mm one coarsened to D/10."""
    gs = _generated([20.0, 40.0])
    uniform = build_block_models(gs, _bb(), seed=11, jobs=1)
    coarse = build_block_models(gs, _bb(COARSE), seed=11, jobs=1)
    return uniform, coarse


def test_policy_coarsens_only_its_class(two_builds):
    uniform, coarse = two_builds
    small_u, small_c = uniform.models[0], coarse.models[0]
    # r_max = D/20 -> D/10: the largest ball doubles
    for m, r_max in ((small_u, 0.05 * 0.020), (small_c, 0.10 * 0.020)):
        assert 0.97 * r_max <= m.radius.max() <= r_max * (1 + 1e-9)
    assert small_c.radius.min() >= 0.4 * 0.10 * 0.020 * 0.999
    # ball count ~ r_max^-3: 2^3 = 8 (measured 1288 / 163 = 7.90; the coarse block is more wall
    # layer, solid fraction 0.574 against 0.643, and its radii spread over the same ratio)
    assert small_u.n / small_c.n == pytest.approx(8.0, rel=0.125)
    assert small_c.stats["solid_fraction"] < small_u.stats["solid_fraction"]
    # the 40 mm block is above the class: the same balls, bit for bit
    np.testing.assert_array_equal(uniform.models[1].pos, coarse.models[1].pos)
    np.testing.assert_array_equal(uniform.models[1].radius, coarse.models[1].radius)


def test_empty_policy_equals_uniform(two_builds):
    uniform, _ = two_builds
    again = build_block_models(_generated([20.0]), _bb([]), seed=11, jobs=1)
    np.testing.assert_array_equal(again.models[0].radius, uniform.models[0].radius)


# --------------------------------------------------------------------------- records
def _arrays(D_mm, balls_per_block, bonds_per_block):
    """Minimal sample arrays: block k has ``balls_per_block[k]`` balls in a chain of
    ``bonds_per_block[k]`` bonds (plus 3 soil balls)."""
    owner, bonds, off = [], [], 0
    for k, (nb, nbond) in enumerate(zip(balls_per_block, bonds_per_block)):
        owner += [k] * nb
        bonds += [(off + i, off + i + 1) for i in range(nbond)]
        off += nb
    owner += [-1] * 3
    return {"block_size_mm": np.asarray(D_mm, float), "ball_owner": np.array(owner),
            "bonds_intact": np.array(bonds, int).reshape(-1, 2)}


def test_policy_record_counts_per_class():
    arr = _arrays([10.0, 25.0, 50.0, 60.0], [5, 7, 11, 13], [4, 6, 10, 12])
    rec = policy_record(_bb(COARSE), arr)
    assert rec["uniform"] is False and rec["warnings"] == []
    small, big = rec["classes"]
    assert (small["D_min_mm"], small["D_max_mm"], small["rmax_over_D"]) == (0.0, 25.0, 0.1)
    assert (small["n_blocks"], small["n_balls"], small["n_bonds_intact"]) == (2, 12, 10)
    assert small["balls_per_block_mean"] == 6.0
    assert (big["D_min_mm"], big["D_max_mm"], big["rmax_over_D"]) == (25.0, None, 0.05)
    assert (big["n_blocks"], big["n_balls"], big["n_bonds_intact"]) == (2, 24, 22)
    uni = policy_record(_bb(), arr)
    assert uni["uniform"] is True and len(uni["classes"]) == 1
    assert uni["classes"][0]["n_balls"] == 36


def test_coarser_classes_warn_against_the_calibration():
    rec = policy_record(_bb(COARSE), _arrays([10.0, 50.0], [5, 9], [4, 8]), 0.05, "cal.yaml")
    assert len(rec["warnings"]) == 1
    w = rec["warnings"][0]
    assert "0 < D <= 25 mm (r_max = D/10)" in w and "coarser" in w and "D/20" in w
    assert "cal.yaml" in w and "1 blocks is not calibrated" in w
    # an empty class does not warn; a finer populated one does
    classes = [{"D_min_mm": 0.0, "D_max_mm": 20.0, "rmax_over_D": 0.1, "n_blocks": 0},
               {"D_min_mm": 20.0, "D_max_mm": None, "rmax_over_D": 0.04, "n_blocks": 3}]
    (w,) = calibration_warnings(classes, 0.05)
    assert "D > 20 mm (r_max = D/25) are finer" in w and "3 blocks" in w
    assert calibration_warnings(classes, None) == []


def _sample_with_policy(tmp_path, policy):
    sdir = tmp_path / "sample"
    make_test_sample(sdir, diameter=0.05, height=0.03,
                     blocks=[((0.0, 0.0, 0.015), 0.008)], block_ball_radius=0.002)
    with np.load(sdir / "sample.npz") as d:
        arrays = dict(d)
    rec = policy_record(_bb(policy), arrays)
    (sdir / "sample.json").write_text(json.dumps({"resolution_policy": rec}))
    return sdir, arrays


def test_spec_records_the_policy_and_warns_when_calibrated(tmp_path):
    sdir, arrays = _sample_with_policy(tmp_path, COARSE)
    D = float(arrays["block_size_mm"][0])
    assert D <= 25.0  # the test block is in the coarse class
    # calibrated profile (paper preset: r_max = D/20 calibration), no calibration at D/10
    run = export_dst(sdir, tmp_path / "cal", variant="fractured", normal_stress_kpa=100,
                     cfg=load_config("paper", overrides={"materials": {"calibration_block_by_resolution": []}}))
    spec = json.loads((run / "spec.json").read_text())
    pol = spec["sample_stats"]["resolution_policy"]
    assert pol["uniform"] is False and pol["calibration_rmax_over_D"] == 0.05
    assert [c["rmax_over_D"] for c in pol["classes"]] == [0.1, 0.05]
    assert pol["classes"][0]["n_blocks"] == 1
    assert pol["classes"][0]["n_balls"] == int(np.count_nonzero(arrays["ball_owner"] == 0))
    assert len(pol["warnings"]) == 1 and pol["warnings"][0] in spec["warnings"]
    assert [c["bond_calibration"] for c in pol["classes"]] == [None, "srmyade/presets/calibrated_block.yaml"]
    assert "block_bond_classes" not in spec["materials"]
    # table3 (the demo): no calibrated strength, the policy recorded, no warning
    run = export_dst(sdir, tmp_path / "t3", variant="fractured", normal_stress_kpa=100,
                     cfg=load_config("demo"))
    spec = json.loads((run / "spec.json").read_text())
    assert spec["sample_stats"]["resolution_policy"]["warnings"] == []
    assert spec["sample_stats"]["resolution_policy"]["calibration_rmax_over_D"] is None
    assert "warnings" not in spec


def _calibration_at(tmp_path, k, strength_mpa, name="cal.yaml", **block):
    """A block calibration file made at ``r_max = D * k`` with bond strength ``strength_mpa``
    (the shipped D/20 file's materials and bond law, ``block`` keys changed)."""
    import yaml

    from srmyade.config import calibration_file

    cal = yaml.safe_load(calibration_file("block", None).read_text())
    cal["block"].update(bond_tensile_mpa=strength_mpa, bond_shear_mpa=strength_mpa, **block)
    cal["calibration"]["rmax_over_D"] = k
    path = tmp_path / name
    path.write_text(yaml.safe_dump(cal))
    return str(path)


def test_a_class_with_its_own_calibration_takes_its_bond_strength(tmp_path):
    sdir, arrays = _sample_with_policy(tmp_path, COARSE)
    cal = _calibration_at(tmp_path, 0.1, 5.5)
    cfg = load_config("paper", overrides={"materials": {"calibration_block_by_resolution": [cal]}})
    run = export_dst(sdir, tmp_path / "r", variant="fractured", normal_stress_kpa=100, cfg=cfg)
    spec = json.loads((run / "spec.json").read_text())
    pol = spec["sample_stats"]["resolution_policy"]
    assert pol["warnings"] == [] and not any("resolution_by_size" in w for w in spec.get("warnings", []))
    assert [c["bond_calibration"] for c in pol["classes"]] == [cal, "srmyade/presets/calibrated_block.yaml"]
    (row,) = spec["materials"]["block_bond_classes"]
    assert set(row) == set(BOND_CLASS_KEYS)
    assert (row["D_min_mm"], row["D_max_mm"], row["rmax_over_D"], row["source"]) == (0.0, 25.0, 0.1, cal)
    assert row["bond_tensile_mpa"] == row["bond_shear_mpa"] == 5.5
    assert row["normal_cohesion"] == pytest.approx(math.pi * 5.5e6, rel=1e-12)
    assert row["normal_cohesion"] == pytest.approx(cohesion_from_pfc(5.5e6), rel=1e-12)
    assert f"(D/10): bond strengths 5.5 / 5.5 MPa of {cal}" in spec["materials_profile"]
    check_spec(spec)
    # the bonds of the block (D <= 25 mm) take the class's cohesion, not the D/20 material's
    own = arrays["ball_owner"]
    sn, ss = bond_cohesions(own[arrays["bonds"][:, 0]], arrays["block_size_mm"], spec["materials"])
    assert np.all(sn == row["normal_cohesion"]) and np.all(ss == row["shear_cohesion"])
    assert sn[0] != spec["materials"]["block"]["normal_cohesion"]


def test_bond_cohesions_follow_the_size_classes():
    mats = {"block": {"normal_cohesion": 1.0, "shear_cohesion": 2.0},
            "block_bond_classes": [
                {"D_min_mm": 0.0, "D_max_mm": 20.0, "normal_cohesion": 10.0, "shear_cohesion": 20.0},
                {"D_min_mm": 20.0, "D_max_mm": 40.0, "normal_cohesion": 30.0, "shear_cohesion": 40.0}]}
    D = np.array([10.0, 20.0, 20.5, 40.0, 40.01, 80.0])
    sn, ss = bond_cohesions([0, 1, 2, 3, 4, 5, 0], D, mats)
    assert sn.tolist() == [10.0, 10.0, 30.0, 30.0, 1.0, 1.0, 10.0]
    assert ss.tolist() == [20.0, 20.0, 40.0, 40.0, 2.0, 2.0, 20.0]
    # no classes, or no sizes: every bond takes the block material's
    assert bond_cohesions([0, 5], D, {"block": mats["block"]})[0].tolist() == [1.0, 1.0]
    assert bond_cohesions([0, 5], None, mats)[1].tolist() == [2.0, 2.0]
    with pytest.raises(Exception, match="outside 0..5 of sample.npz block_size_mm"):
        bond_cohesions([6], D, mats)


def test_resolution_calibrations_check_their_files(tmp_path):
    mats = load_config("paper").materials
    shipped, notes = resolution_calibrations(mats)
    assert notes == [] and list(shipped) == [pytest.approx(1 / 15)]  # presets/calibrated_block_d15.yaml
    for k, v in shipped.items():  # every shipped one applies to the paper preset, at a coarser resolution
        assert k > 0.05 and v["source"].startswith("srmyade/presets/calibrated_block_d")
        assert v["bond_tensile_mpa"] > 0
    assert resolution_calibrations(load_config("demo").materials) == ({}, [])  # table3
    ok = _calibration_at(tmp_path, 0.1, 5.0)
    for bad, match in ((_calibration_at(tmp_path, 0.1, 5.0, "E.yaml", young_mpa=50.0), "another block material"),
                       (_calibration_at(tmp_path, 0.05, 5.0, "same.yaml"), "main block calibration's resolution"),
                       (str(tmp_path / "missing.yaml"), "no such file")):
        with pytest.raises(ConfigError, match=match):
            resolution_calibrations(load_config("paper", overrides={
                "materials": {"calibration_block_by_resolution": [ok, bad]}}).materials)
    got, _ = resolution_calibrations(load_config("paper", overrides={
        "materials": {"calibration_block_by_resolution": [ok]}}).materials)
    assert list(got) == [0.1] and got[0.1]["bond_shear_mpa"] == 5.0
    # a second file at the same resolution, and a bad file named when the config loads
    with pytest.raises(ConfigError, match="a second file at r_max = D/10"):
        load_config("paper", overrides={"materials": {"calibration_block_by_resolution": [
            ok, _calibration_at(tmp_path, 0.1, 6.0, "again.yaml")]}})
    with pytest.raises(ConfigError, match=r"materials\.calibration_block_by_resolution: '.*nope\.yaml': no such file"):
        load_config("paper", overrides={"materials": {
            "calibration_block_by_resolution": [str(tmp_path / "nope.yaml")]}})


def test_shipped_per_resolution_files_only_go_with_the_shipped_main_calibration(tmp_path, caplog):
    """Another main calibration, or bond strengths set by the config, would mix with the shipped
    D/15 strengths: the shipped files are then not applied, and the export says so."""
    main = _calibration_at(tmp_path, 0.05, 2.0, "main.yaml")
    for over in ({"calibration_block": main}, {"block": {"bond_tensile_mpa": 2.0, "bond_shear_mpa": 2.0}}):
        got, notes = resolution_calibrations(load_config("paper", overrides={"materials": over}).materials)
        assert got == {} and len(notes) == 1 and "calibrated_block_d15.yaml not applied" in notes[0]
    sdir, _ = _sample_with_policy(tmp_path, [{"d_max_mm": 25.0, "rmax_over_D": 1 / 15}])
    cfg = load_config("paper", overrides={"materials": {"calibration_block": main}})
    spec = json.loads((export_dst(sdir, tmp_path / "r", variant="fractured", normal_stress_kpa=100,
                                  cfg=cfg) / "spec.json").read_text())
    assert "block_bond_classes" not in spec["materials"]
    assert any("calibrated_block_d15.yaml not applied" in w for w in spec["warnings"])
    assert any("not calibrated" in w for w in spec["warnings"])
    # with the shipped main calibration the D/15 class takes the shipped D/15 strengths
    spec = json.loads((export_dst(sdir, tmp_path / "s", variant="fractured", normal_stress_kpa=100,
                                  cfg=load_config("paper")) / "spec.json").read_text())
    (row,) = spec["materials"]["block_bond_classes"]
    assert row["source"] == "srmyade/presets/calibrated_block_d15.yaml" and row["bond_tensile_mpa"] > 3.0
    assert not any("resolution_by_size" in w for w in spec.get("warnings", []))


def test_spec_without_a_record_says_null(tmp_path):
    sdir = tmp_path / "s"
    make_test_sample(sdir, diameter=0.05, height=0.03, blocks=[((0.0, 0.0, 0.015), 0.008)],
                     block_ball_radius=0.002)
    run = export_dst(sdir, tmp_path / "r", variant="intact", normal_stress_kpa=100,
                     cfg=load_config("demo"))
    assert json.loads((run / "spec.json").read_text())["sample_stats"]["resolution_policy"] is None


# --------------------------------------------------------------------------- cracks by size
def _crack_run(tmp_path, variant="fractured"):
    """A run directory: 4 blocks (D 15, 18, 30, 55 mm) of 6 balls and 5 bonds each, cracks
    0, 2, 3, 5 in blocks 0..3 (one of block 3's in the consolidation)."""
    run = tmp_path / variant
    run.mkdir()
    D = [15.0, 18.0, 30.0, 55.0]
    n = 6 * len(D) + 2
    owner = np.concatenate([np.repeat(np.arange(len(D)), 6), [-1, -1]])
    bonds = np.array([(6 * k + i, 6 * k + i + 1) for k in range(len(D)) for i in range(5)])
    pos = np.column_stack([np.arange(n) * 0.003, np.zeros(n), np.full(n, 0.01)])
    np.savez(run / "sample.npz", format_version=np.int64(1), ball_pos=pos,
             ball_radius=np.full(n, 0.001), ball_owner=owner, ball_in_void=np.zeros(n, bool),
             bonds=bonds, bonds_intact=bonds, block_size_mm=np.array(D),
             box_diameter=0.2, box_height=0.05, box_split_z=0.025, box_floor_z=0.0)
    grad = [{"d_min_mm": 10.0, "d_max_mm": 20.0}, {"d_min_mm": 20.0, "d_max_mm": 40.0},
            {"d_min_mm": 40.0, "d_max_mm": 60.0}]
    (run / "spec.json").write_text(json.dumps({
        "variant": variant, "normal_stress_kpa": 100.0, "sample": "sample.npz",
        "provenance": {"config": {"generation": {"gradation": grad}}}}))
    cols = ["time_s", "x_mm", "y_mm", "z_mm", "type", "shear_disp_mm", "phase", "block", "ball1", "ball2"]
    rows = [(1, 2), (1, 2), (2, 3), (2, 3), (2, 3), (3, 5), (3, 5), (3, 5), (3, 5), (3, 4)]
    with (run / "cracks.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for i, (blk, disp) in enumerate(rows):
            phase = "consolidation" if i == len(rows) - 1 else "shear"
            w.writerow([0.1 * i, 0, 0, 0, "tensile", disp, phase, blk, 6 * blk, 6 * blk + 1])
    return run


def test_cracks_by_size_counts(tmp_path):
    rows = cracks_by_size(_crack_run(tmp_path))
    assert [(r["D_min_mm"], r["D_max_mm"]) for r in rows] == [(10.0, 20.0), (20.0, 40.0), (40.0, 60.0)]
    assert [r["n_blocks"] for r in rows] == [2, 1, 1]
    assert [r["n_blocks_cracked"] for r in rows] == [1, 1, 1]
    assert [r["n_bonds"] for r in rows] == [10, 5, 5]
    assert [r["n_cracks"] for r in rows] == [2, 3, 5]
    assert [r["cracks_per_block"] for r in rows] == [1.0, 3.0, 5.0]
    assert [r["fraction_bonds_broken"] for r in rows] == [0.2, 0.6, 1.0]
    shear = cracks_by_size(tmp_path / "fractured", phase="shear")
    assert [r["n_cracks"] for r in shear] == [2, 3, 4]
    fine = cracks_by_size(tmp_path / "fractured", edges_mm=[10, 16, 20, 60])
    assert [(r["n_blocks"], r["n_cracks"]) for r in fine] == [(1, 0), (1, 2), (2, 8)]
    assert "| 10–20 | 2 | 1 | 10 | 2 | 1 | 0.2 |" in markdown_table(rows)


def test_cracks_by_size_unbreakable_has_no_bonds(tmp_path):
    run = _crack_run(tmp_path, "unbreakable")
    (run / "cracks.csv").write_text("time_s,x_mm,y_mm,z_mm,type,shear_disp_mm,phase,block,ball1,ball2\n")
    rows = cracks_by_size(run)
    assert [r["n_bonds"] for r in rows] == [0, 0, 0] and [r["n_cracks"] for r in rows] == [0, 0, 0]
    assert all(math.isnan(r["fraction_bonds_broken"]) for r in rows)


def test_cracks_by_size_refuses_a_foreign_sample_and_bad_edges(tmp_path):
    from srmyade.errors import InputError

    run = _crack_run(tmp_path)
    with pytest.raises(InputError, match="increasing"):
        cracks_by_size(run, edges_mm=[20, 10])
    text = (run / "cracks.csv").read_text().replace(",3,18,19", ",9,54,55")
    (run / "cracks.csv").write_text(text)
    with pytest.raises(InputError, match="block 9 not in"):
        cracks_by_size(run)


def test_build_writes_the_policy_to_sample_json(tmp_path):
    """A small build end to end: sample.json's record matches sample.npz; calibrated strengths
    at a coarser class are warned about."""
    from srmyade.pack import build_sample, load_sample

    cfg = load_config("demo", overrides={"block_balls": {
        "rmax_over_D": 0.2, "resolution_by_size": [{"d_max_mm": 16.5, "rmax_over_D": 0.25}]}})
    cfg.box.diameter_mm, cfg.box.height_mm, cfg.box.split_height_mm = 80.0, 60.0, 30.0
    cfg.sample.vbp_pct, cfg.soil.radius_mm, cfg.soil.target_porosity = 3.5, [3.8, 4.0], 0.43
    cfg.soil.protocol = "paper"  # Eq. 20 deletion only: the soil is not what this test is about
    cfg.materials.profile = "calibrated"  # the shipped D/20 calibration: both classes coarser
    out = tmp_path / "sample"
    arr = load_sample(build_sample(cfg, _generated([18.0, 16.0, 15.0, 17.0]), out, seed=5,
                                   balance=False))
    rec = json.loads((out / "sample.json").read_text())["resolution_policy"]
    D, own = arr["block_size_mm"], arr["ball_owner"]
    small = np.flatnonzero(D <= 16.5)
    assert [c["rmax_over_D"] for c in rec["classes"]] == [0.25, 0.2]
    assert rec["classes"][0]["n_blocks"] == len(small) >= 1
    assert rec["classes"][0]["n_balls"] == int(np.count_nonzero(np.isin(own, small)))
    assert sum(c["n_balls"] for c in rec["classes"]) == int(np.count_nonzero(own >= 0))
    for k in range(len(D)):  # every block's largest ball is its class's r_max at most
        r_max = (0.25 if D[k] <= 16.5 else 0.2) * D[k] * 1e-3
        assert arr["ball_radius"][own == k].max() <= r_max * (1 + 1e-9)
    assert rec["calibration_rmax_over_D"] == 0.05
    assert len(rec["warnings"]) == 1 and "D/4" in rec["warnings"][0] and "D/5" in rec["warnings"][0]


@pytest.mark.yade
@pytest.mark.parametrize("test", ["ucs", "dst"])
def test_a_class_strength_reaches_the_bonds_in_yade(tmp_path, test):
    """The same block crushed (``ucs``, intact) or sheared in soil (``dst``, fractured) with its
    bond strength set by its size class and set directly on the block material gives the same
    run to the last digit; the main strength does not."""
    from srmyade.run import run_dst, run_ucs

    sdir = tmp_path / "s"
    make_test_sample(sdir, diameter=0.06, height=0.04, blocks=[((0.0, 0.0, 0.02), 0.012)],
                     block_ball_radius=0.002, fracture=test == "dst", seed=2)
    with np.load(sdir / "sample.npz") as d:
        arrays = dict(d)
    assert float(arrays["block_size_mm"][0]) <= 25.0
    (sdir / "sample.json").write_text(json.dumps({"resolution_policy": policy_record(_bb(COARSE), arrays)}))
    strength = 0.3 if test == "ucs" else 0.1
    cal = _calibration_at(tmp_path, 0.1, strength)
    runs = {}
    for name, mats in (("class", {"calibration_block_by_resolution": [cal]}),
                       ("direct", {"calibration_block_by_resolution": [],
                                   "block": {"bond_tensile_mpa": strength, "bond_shear_mpa": strength}}),
                       ("main", {"calibration_block_by_resolution": []})):
        over = {"materials": mats}
        if test == "ucs":
            run_dir, summ = run_ucs(sdir, tmp_path / name, cfg=load_config("paper", overrides=over),
                                    variant="intact", rate_m_s=0.1, max_strain=0.1, threads=1,
                                    show_progress=False)
            curve = "force_displacement.csv"
        else:
            over["dst"] = {"record_interval_mm": 0.1, "shear_strain": 0.02, "consolidation_unbalanced": 0.05}
            run_dir, summ = run_dst(sdir, tmp_path / name, cfg=load_config("paper", overrides=over),
                                    variant="fractured", normal_stress_kpa=200.0, threads=1,
                                    show_progress=False)
            curve = "timeseries.csv"
        assert summ["status"] == "ok"
        runs[name] = (summ, (run_dir / curve).read_text())
    (c, c_curve), (d, d_curve), (m, _) = runs["class"], runs["direct"], runs["main"]
    assert c_curve == d_curve
    assert (c["cracks_tensile"], c["cracks_shear"]) == (d["cracks_tensile"], d["cracks_shear"])
    assert c["cracks_tensile"] + c["cracks_shear"] > 0
    if test == "ucs":
        assert c["peak_force_kn"] == d["peak_force_kn"]
        assert m["peak_force_kn"] > 2 * c["peak_force_kn"]  # 3.77 MPa bonds against 0.3 MPa
    else:  # 0.1 MPa bonds crack in the shear; the calibrated 3.77 MPa ones far less
        assert m["cracks_tensile"] + m["cracks_shear"] < 0.5 * (c["cracks_tensile"] + c["cracks_shear"])
