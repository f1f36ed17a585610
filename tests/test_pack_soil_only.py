"""Soil-only samples (issue 16): a random dense packing filling the whole box, no crystal order."""
from __future__ import annotations

import json

import numpy as np
import pytest

from srmyade.config import load_config
from srmyade.errors import InputError
from srmyade.pack import build_sample, load_sample
from srmyade.pack.relax import overlap_stats
from srmyade.pack.soil_only import (
    FCC_Q6,
    bond_order_q6,
    interior_solid_fraction,
    radial_distribution,
    soil_only_arrays,
)
from srmyade.yade_scripts import srm_contract as contract

R0, R1 = 0.0048, 0.005  # the paper's soil radii
D_BALL = R0 + R1


def _fcc(n_cells: int, d: float, jitter: float = 0.02, seed: int = 0):
    """A jittered FCC lattice of touching balls of diameter ``d`` (the crystalline reference)."""
    a = d * np.sqrt(2.0)
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    g = np.array(np.meshgrid(*[range(n_cells)] * 3, indexing="ij")).reshape(3, -1).T
    pos = ((g[:, None, :] + base[None]) * a).reshape(-1, 3)
    pos += np.random.default_rng(seed).normal(0.0, jitter * d, pos.shape)
    return pos, np.full(len(pos), 0.495 * d), n_cells * a


@pytest.fixture(scope="module")
def sample15(tmp_path_factory):
    """A soil-only sample of 15 ball diameters (147 x 105 mm), built through `build_sample`."""
    out = tmp_path_factory.mktemp("soil15")
    cfg = load_config("paper", overrides={"sample": {"kind": "soil"},
                                          "box": {"diameter_mm": 147.0, "height_mm": 105.0}})
    build_sample(cfg, None, out, seed=3)
    return out, cfg


def _inner(pos, D, H, margin):
    return ((np.hypot(pos[:, 0], pos[:, 1]) < 0.5 * D - margin) & (pos[:, 2] > margin)
            & (pos[:, 2] < H - margin))


def test_fcc_reference_order():
    pos, r, L = _fcc(8, D_BALL)
    inner = np.all((pos > 2 * D_BALL) & (pos < L - 2 * D_BALL), axis=1)
    q = bond_order_q6(pos, r, centre_mask=inner)
    assert q["q6_global"] == pytest.approx(FCC_Q6, abs=0.02)
    assert q["q6_local_mean"] == pytest.approx(FCC_Q6, abs=0.02)
    assert q["coordination"] == pytest.approx(12.0)


def test_soil_only_packing_has_no_crystalline_order(sample15):
    out, _ = sample15
    a = load_sample(out)
    pos, r = a["ball_pos"], a["ball_radius"]
    D, H = float(a["box_diameter"]), float(a["box_height"])
    inner = _inner(pos, D, H, 2 * D_BALL)
    assert inner.sum() > 150
    q = bond_order_q6(pos, r, centre_mask=inner)
    # isotropic: global Q6 at the noise level 1/sqrt(bonds), far below one FCC crystal (0.5745)
    assert q["q6_global"] < max(0.12, 3.0 / np.sqrt(q["n_bonds"]))
    assert q["q6_global"] < 0.25 * FCC_Q6
    assert q["q6_local_mean"] < 0.50  # FCC 0.5745; dense random packings 0.35-0.45
    # radial distribution: FCC has empty shells (g = 0 between d and sqrt(2) d, near 1.55 d) and
    # spikes (g ~ 3.8 at sqrt(3) d); the random packing fills every shell beyond contact
    r_fcc, g_fcc = _rdf_fcc()
    x, g = radial_distribution(pos, r_max=3 * D_BALL, n_bins=30, centre_mask=inner,
                               volume=np.pi * 0.25 * D * D * H)
    band = (x > 1.3 * D_BALL) & (x < 2.6 * D_BALL)
    assert g_fcc[band].min() < 0.1 and g_fcc[band].max() > 3.0
    assert g[band].min() > 0.25
    assert g[band].max() < 2.5
    s = json.loads((out / "sample.json").read_text())
    assert s["q6_global"] == pytest.approx(bond_order_q6(pos, r, centre_mask=_inner(
        pos, D, H, s["interior_margin_m"]))["q6_global"], rel=1e-9)


def _rdf_fcc():
    pos, r, L = _fcc(8, D_BALL)
    inner = np.all((pos > 3 * D_BALL) & (pos < L - 3 * D_BALL), axis=1)
    return radial_distribution(pos, r_max=3 * D_BALL, n_bins=30, centre_mask=inner, volume=L ** 3)


def test_soil_only_density_as_stated(sample15):
    """The stated density: the template's random close packing in the bulk; the wall layer is
    what makes the whole box looser (porosity 0.41 at 15 diameters)."""
    out, _ = sample15
    a = load_sample(out)
    s = json.loads((out / "sample.json").read_text())
    pos, r = a["ball_pos"], a["ball_radius"]
    D, H = float(a["box_diameter"]), float(a["box_height"])
    assert s["kind"] == "soil"
    assert np.all(a["ball_owner"] == contract.SOIL) and len(a["block_size_mm"]) == 0
    assert r.min() >= R0 * (1 - 1e-9) and r.max() <= R1 * (1 + 1e-9)
    v_box = np.pi * 0.25 * D * D * H
    por = 1 - np.sum(4 / 3 * np.pi * r ** 3) / v_box
    assert s["porosity_balls"] == pytest.approx(por, abs=1e-12)
    assert 0.39 <= por <= 0.43
    assert 0.62 <= s["template_solid_fraction"] <= 0.645
    # interior solid fraction (independent probe set) equals the template's, i.e. RCP
    phi_in = interior_solid_fraction(pos, r, diameter=D, height=H, margin=2 * D_BALL,
                                     n_probe=300_000, seed=11)
    assert phi_in == pytest.approx(s["template_solid_fraction"], abs=0.015)
    assert s["solid_fraction_interior"] == pytest.approx(phi_in, abs=0.01)
    # the paper's 78,000 balls would be a solid fraction of 0.39 (not a stable packing)
    assert s["paper_solid_fraction_78000_balls"] == pytest.approx(0.390, abs=0.002)
    # overlap-free within sample.max_overlap, every ball in the box
    ov = overlap_stats(pos, r, a["ball_owner"], diameter=D, height=H)
    assert ov["soil_soil"]["max"] <= 0.02 + 1e-9 and ov["soil_wall"]["max"] <= 0.02 + 1e-9
    assert s["counts"]["n_soil_balls"] == len(r)
    sel = contract.select_variant(a, "soil")
    assert len(sel["index"]) == len(r) and len(sel["bonds"]) == 0


def test_soil_only_is_seeded():
    a1, i1 = soil_only_arrays(0.06, 0.05, 0.0024, 0.0025, seed=5)
    a2, _ = soil_only_arrays(0.06, 0.05, 0.0024, 0.0025, seed=5)
    a3, _ = soil_only_arrays(0.06, 0.05, 0.0024, 0.0025, seed=6)
    assert np.array_equal(a1["ball_pos"], a2["ball_pos"])
    assert len(a3["ball_pos"]) != len(a1["ball_pos"]) or not np.allclose(a1["ball_pos"], a3["ball_pos"])
    assert i1["relaxation"]["converged"]


def test_soil_only_box_too_small_is_a_clear_error(tmp_path):
    cfg = load_config("paper", overrides={"sample": {"kind": "soil"},
                                          "box": {"diameter_mm": 30.0, "height_mm": 60.0}})
    with pytest.raises(InputError, match=r"box.diameter_mm = 30 mm is 3.0 soil-ball diameters; "
                                         r"a soil sample needs >= 4"):
        build_sample(cfg, None, tmp_path)


def test_sample_kind_is_checked():
    from srmyade.config import ConfigError

    with pytest.raises(ConfigError, match="sample.kind = 'sand': must be one of srm, soil"):
        load_config("paper", overrides={"sample": {"kind": "sand"}})
