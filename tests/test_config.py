"""The paper preset holds the paper's numbers; bad configs fail naming the key."""
from __future__ import annotations

import math

import pytest

from srmyade.config import ConfigError, config_hash, load_config


@pytest.fixture(scope="module")
def paper():
    return load_config("paper")


def test_paper_values_match_the_text(paper):
    # Section 2.1.1 / 4.1: box 560 x 400 mm, split at mid-height
    assert paper.box.diameter_mm == 560.0 and paper.box.height_mm == 400.0
    assert paper.split_height_mm == 200.0
    # Section 5.1: 10 % shear strain = 56 mm; normal stresses 100-500 kPa; 0.1 mm/s
    assert math.isclose(paper.shear_displacement_mm, 56.0)
    assert paper.dst.normal_stresses_kpa == [100, 200, 300, 400, 500]
    assert paper.dst.lab_rate_mm_s == 0.1
    # Table 2
    g = paper.generation.gradation
    assert [(c.d_min_mm, c.d_max_mm) for c in g] == [(10, 20), (20, 40), (40, 60), (60, 80)]
    assert [c.vbp_pct for c in g] == [3.1, 12.5, 14.4, 10.0]
    assert [c.count for c in g] == [3100, 702, 198, 85]
    # Eqs. 1, 3, 6
    assert paper.bounds.la_over_D == [1.0, 2.0] and paper.bounds.lc_over_D == [0.4, 1.0]
    sp = paper.bounds.sphericity
    assert (sp.slope_low, sp.icpt_low, sp.slope_high, sp.icpt_high) == (-0.0006, 0.730, -0.0014, 0.984)
    r = paper.bounds.roundness
    assert (r.slope_low, r.icpt_low, r.slope_high, r.icpt_high) == (-0.00315, 0.489, -0.0039, 0.885)
    # Eqs. 7, 10, 11, 18
    fr = paper.fractures
    assert (fr.lfa.y0, fr.lfa.A, fr.lfa.mu, fr.lfa.sigma, fr.lfa.lo, fr.lfa.hi) == (6.1, 228.1, 5.2, 1.5, 2, 16)
    assert (fr.theta.mu, fr.theta.sigma, fr.theta.A) == (70.2, 22.7, -1441.5)
    assert (fr.gamma.mu, fr.gamma.sigma, fr.gamma.A) == (53.0, 15.3, 575.3)
    assert fr.frequency_per_mm3 == 1e-4 and fr.block_size_range_mm == [40, 80]
    # Eq. 8 and the corrected Eq. 9 (errata)
    assert (fr.lfb.a_low, fr.lfb.b_low, fr.lfb.a_high, fr.lfb.b_high) == (0.74, -4.88, 0.66, 2.98)
    assert (fr.lfc.a_low, fr.lfc.b_low, fr.lfc.a_high, fr.lfc.b_high) == (0.19, -0.44, 0.56, 0.74)
    # Table 3
    m = paper.materials
    table3 = load_config({"materials": {"profile": "table3"}}).materials
    assert (table3.soil.density_kg_m3, table3.soil.young_mpa, table3.soil.friction,
            table3.soil.rolling) == (1850, 10, 0.5, 0.05)
    assert (m.block.density_kg_m3, m.block.young_mpa, m.block.friction) == (2500, 110, 0.65)
    assert (table3.block.bond_tensile_mpa, table3.block.bond_shear_mpa) == (1.5, 1.5)
    # ... and the shipped soil calibration (issue 16: friction 0.452, E* 13.3 MPa, rolling 0)
    assert (m.soil.density_kg_m3, m.soil.young_mpa, m.soil.friction, m.soil.rolling) == (1850, 13.3, 0.452, 0.0)
    # the paper preset's default profile: the shipped block calibration (3.77 MPa bonds)
    assert m.profile == "calibrated" and 3.0 < m.block.bond_tensile_mpa == m.block.bond_shear_mpa < 4.5
    assert (m.soil_block.young_mpa, m.soil_block.friction, m.soil_block.rolling) == (110, 0.65, 0.10)
    assert m.soil.damping == m.block.damping == 0.2
    # Table 4
    assert (m.clump.density_kg_m3, m.clump.young_mpa, m.clump.friction, m.clump.rolling) == (2500, 110, 0.65, 0.10)
    # Sections 3.3, 4.1, 4.2
    assert paper.block_balls.porosity == 0.35 and paper.block_balls.rmax_over_D == 0.05
    assert paper.soil.radius_mm == [4.8, 5.0] and paper.soil.target_porosity == 0.38
    assert paper.soil.paper_threshold_pct == 75.0 and paper.sample.vbp_pct == 40.0
    assert paper.sh.degree == 25 and paper.ct.min_block_size_mm == 10.0
    assert paper.paper.ct_voxel_size_mm == [0.6, 0.45, 0.45]
    assert (paper.paper.soil_dem_cohesion_kpa, paper.paper.soil_dem_friction_deg) == (21.4, 29.6)
    assert (paper.paper.n_blocks, paper.paper.n_fractures) == (4085, 2335)


def test_demo_overrides_paper_but_keeps_materials(paper):
    demo = load_config("demo")
    assert demo.box.diameter_mm < paper.box.diameter_mm
    # the demo (D/10 blocks, where the D/20 block calibration does not hold) keeps Table 3's numbers
    assert demo.materials == load_config({"materials": {"profile": "table3"}}).materials
    assert config_hash(demo) != config_hash(paper)


def test_user_file_overrides_one_key(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("base: demo\ndst: {normal_stresses_kpa: [150]}\n")
    cfg = load_config(p)
    assert cfg.dst.normal_stresses_kpa == [150.0]
    assert cfg.box.diameter_mm == load_config("demo").box.diameter_mm


@pytest.mark.parametrize("override, key", [
    ({"box": {"diameter_mm": "wide"}}, "box.diameter_mm"),
    ({"box": {"diameter_mm": -5}}, "box.diameter_mm"),
    ({"soil": {"target_porosity": 1.0}}, "soil.target_porosity"),
    ({"block_balls": {"porosity": 1.2}}, "block_balls.porosity"),
    ({"dst": {"normal_stresses_kpa": [100, -1]}}, "dst.normal_stresses_kpa[1]"),
    ({"dst": {"variants": ["rubber"]}}, "dst.variants[0]"),
    ({"box": {"colour": "red"}}, "box.colour"),
    ({"nonsense": 1}, "nonsense"),
    ({"sh": {"degree": 2.5}}, "sh.degree"),
    ({"sample": {"balance": "yes"}}, "sample.balance"),
    ({"generation": {"gradation": [{"d_min_mm": 30, "d_max_mm": 20, "vbp_pct": 1}]}},
     "generation.gradation[0].d_min_mm"),
])
def test_bad_configs_name_the_key(override, key):
    with pytest.raises(ConfigError) as exc:
        load_config("paper", overrides=override)
    assert key in str(exc.value)


def test_missing_and_invalid_files(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("box: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(bad)


def test_a_yaml_file_is_parsed_once_per_content_and_reread_when_it_changes(tmp_path):
    from srmyade import config as cfgmod

    f = tmp_path / "c.yaml"
    f.write_text("dst: {normal_stresses_kpa: [100.0]}\n")
    a = cfgmod._read_yaml(f)
    a["dst"]["normal_stresses_kpa"].append(1e9)          # callers get their own copy
    assert cfgmod._read_yaml(f) == {"dst": {"normal_stresses_kpa": [100.0]}}
    f.write_text("dst: {normal_stresses_kpa: [100.0, 300.0]}\n")
    assert load_config(f).dst.normal_stresses_kpa == [100.0, 300.0]
    f.write_text("dst: {normal_stresses_kpa: [100.0, 400.0]}\n")   # same size, same instant
    assert load_config(f).dst.normal_stresses_kpa == [100.0, 400.0]
    f.unlink()
    with pytest.raises(cfgmod.ConfigError, match="not found"):
        cfgmod._read_yaml(f)
