"""Block generation: Eqs. 16-17, the grid pre-check, the size law, bounds, a small end-to-end run."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from srmyade.config import load_config
from srmyade.errors import InputError
from srmyade.generate import (
    GenerationImpossible,
    PowerLaw,
    bounds_from_config,
    combine_coeffs,
    combined_size,
    draw_block_candidates,
    draw_weights,
    fit_power_exponent,
    generate,
    generate_set,
    grid_shape_stats,
    library_grid,
    load_generated,
)
from srmyade.sh import build_library, contains, fit_radius_grid, reconstruct_mesh
from srmyade.sh.fit import dh_colatitudes

DEG, GRID = 8, 10


def _faceted_shape(rng, D):
    """An ellipsoid cut by random planes (angular, star-shaped), as an SH fit in mm."""
    L = 2 * DEG + 2
    th = dh_colatitudes(L)
    ph = np.pi * np.arange(2 * len(th)) / len(th)
    T, P = np.meshgrid(th, ph, indexing="ij")
    d = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1)
    ax = np.array([rng.uniform(0.55, 0.9), 1.0, rng.uniform(1.1, 1.6)]) * D / 2
    r = 1.0 / np.sqrt(((d / ax) ** 2).sum(-1))
    for nv in rng.normal(size=(16, 3)):
        nv /= np.linalg.norm(nv)
        h = (1 - 0.3 * rng.uniform(0.5, 1.5)) * np.linalg.norm(ax * nv)
        cos = d @ nv
        with np.errstate(divide="ignore"):
            r = np.minimum(r, np.where(cos > 1e-6, h / cos, np.inf))
    return fit_radius_grid(r, DEG)


@pytest.fixture(scope="module")
def library():
    rng = np.random.default_rng(0)
    shapes = [_faceted_shape(rng, rng.uniform(20, 60)) for _ in range(6)]
    return build_library(shapes, [f"s{k}" for k in range(6)], degree=DEG, roundness=False,
                         lmax_grid=GRID)


def _small_cfg(**gen):
    cfg = load_config("demo")
    cfg.sh.degree = DEG
    cfg.box.diameter_mm, cfg.box.height_mm = 100.0, 60.0
    g = cfg.generation
    g.grid_lmax, g.rins_lmax, g.batch_size, g.pilot_candidates = GRID, 8, 4, 40
    g.gradation[0].d_min_mm, g.gradation[0].d_max_mm, g.gradation[0].vbp_pct = 12.0, 20.0, 2.0
    g.gradation[0].count = 8
    g.gradation[1].d_min_mm, g.gradation[1].d_max_mm, g.gradation[1].vbp_pct = 40.0, 45.0, 10.0
    for k, v in gen.items():
        setattr(g, k, v)
    return cfg


# ------------------------------------------------------------------ Eqs. 16-17
def test_weights_on_simplex_and_distinct_entries():
    idx, w = draw_weights(np.random.default_rng(1), 5000, 7, 3, alpha=1.0)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
    assert np.all(w >= 0)
    assert all(len(set(r)) == 3 for r in idx)
    # Dirichlet(1,1,1): each weight ~ Beta(1, 2)
    assert stats.kstest(w[:, 0], stats.beta(1, 2).cdf).pvalue > 0.01
    with pytest.raises(ValueError, match="n_per_draw"):
        draw_weights(np.random.default_rng(1), 1, 2, 3)


def test_eq16_eq17_are_weighted_sums(library):
    idx, w = np.array([[0, 3], [5, 1]]), np.array([[0.25, 0.75], [0.6, 0.4]])
    c = combine_coeffs(library.coeffs, idx, w)
    np.testing.assert_allclose(c[0], 0.25 * library.coeffs[0] + 0.75 * library.coeffs[3])
    np.testing.assert_allclose(c[1], 0.6 * library.coeffs[5] + 0.4 * library.coeffs[1])
    np.testing.assert_allclose(combined_size(library.D_mm, idx, w),
                               [0.25 * library.D_mm[0] + 0.75 * library.D_mm[3],
                                0.6 * library.D_mm[5] + 0.4 * library.D_mm[1]])


def test_grid_precheck_is_the_reconstructed_mesh(library):
    """Linearity: blended grid radii = the mesh of the blended coefficients, and its stats."""
    from srmyade.morphology import principal_axes

    grid = library_grid(library.coeffs, library.D_mm, GRID)
    cand = draw_block_candidates(grid, np.random.default_rng(2), 3, n_per_draw=2, alpha=1.0)
    for j in range(3):
        mesh = reconstruct_mesh(combine_coeffs(library.coeffs, cand["index"][j], cand["weights"][j]),
                                lmax_grid=GRID)
        np.testing.assert_allclose(grid.directions * cand["radii"][j][:, None], mesh.vertices,
                                   atol=1e-12)
        g = grid_shape_stats(cand["radii"][j], grid)
        assert g["volume"] == pytest.approx(mesh.volume, rel=1e-10)
        assert g["surface"] == pytest.approx(mesh.area, rel=1e-10)
        np.testing.assert_allclose([g["la"], g["lb"], g["lc"]], principal_axes(mesh)[2], rtol=1e-9)


# ------------------------------------------------------------------ size law
@pytest.mark.parametrize("b", [-2.0, 0.0, 1.0, 3.5, 12.0])
def test_power_law_sampling_ks_and_moments(b):
    law = PowerLaw(10.0, 20.0, b)
    x = law.sample(np.random.default_rng(3), 4000)
    assert stats.kstest(x, law.cdf).pvalue > 0.01
    dd = np.linspace(10, 20, 200001)
    p = dd ** -b
    assert law.moment(3.0) == pytest.approx(np.trapezoid(p * dd ** 3, dd) / np.trapezoid(p, dd), rel=1e-6)


def test_fitted_exponent_reproduces_table2_mean_volume():
    c = 0.45
    for d0, d1, vol, n in ((10, 20, 3077200, 3100), (60, 80, 9847040, 85), (20, 40, 12308800, 702)):
        b, exact = fit_power_exponent(d0, d1, vol / n, c)
        assert exact
        assert c * PowerLaw(d0, d1, b).moment(3.0) == pytest.approx(vol / n, rel=1e-8)
    b, exact = fit_power_exponent(60, 80, 50.0, c)   # below c*60^3: unreachable
    assert not exact and b == 60.0 and PowerLaw(60, 80, b).moment(3.0) < 61.5 ** 3


# ------------------------------------------------------------------ end to end
@pytest.fixture(scope="module")
def run(library, tmp_path_factory):
    cfg = _small_cfg()
    out = tmp_path_factory.mktemp("gen")
    gs = generate(cfg, library, out, seed=11, jobs=1)
    return cfg, gs, out


def test_outputs_and_roundtrip(run):
    cfg, gs, out = run
    for name in ("generated.npz", "blocks.csv", "fractures.csv", "generation_summary.json",
                 "generated_blocks.png", "generated_fractures.png"):
        assert (out / name).is_file(), name
    back = load_generated(out)
    for k, v in gs.arrays().items():
        np.testing.assert_array_equal(np.asarray(back.arrays()[k]), np.asarray(v))
    blocks = pd.read_csv(out / "blocks.csv")
    assert list(blocks.columns[:13]) == ["block_id", "D_mm", "la_mm", "lb_mm", "lc_mm", "EI", "FI",
                                         "form", "volume_mm3", "surface_mm2", "sphericity",
                                         "roundness", "n_fractures"]
    fr = pd.read_csv(out / "fractures.csv")
    assert list(fr.columns[:8]) == ["block_id", "fracture_id", "lfa_mm", "lfb_mm", "lfc_mm",
                                    "theta_deg", "gamma_deg", "volume_mm3"]
    assert len(fr) == gs.n_fractures and len(blocks) == gs.n_blocks
    np.testing.assert_array_equal(blocks["n_fractures"], gs.n_fractures_per_block())


def test_accepted_blocks_obey_their_bounds(run):
    """Recompute every block from the saved coefficients and check Eqs. 1, 3, 6 at its D."""
    from srmyade.morphology import describe_mesh

    cfg, gs, _ = run
    b = bounds_from_config(cfg.bounds)
    for k in range(gs.n_blocks):
        mesh = gs.block_mesh(k, unit="mm", lmax_grid=GRID)
        d = describe_mesh(mesh, roundness=False)
        D = gs.block_D_mm[k]
        assert d["D_mm"] == pytest.approx(D, rel=1e-9)
        assert d["volume_mm3"] == pytest.approx(gs.block_volume_mm3[k], rel=1e-9)
        assert b.shape_reason(D, d["la_mm"], d["lc_mm"], d["sphericity"]) is None
        cls = cfg.generation.gradation[gs.block_class[k]]
        assert cls.d_min_mm <= D <= cls.d_max_mm
        assert gs.block_scale[k] ** 3 * 1e9 == pytest.approx(gs.block_volume_mm3[k], rel=0.02)
    blocks = pd.read_csv(run[2] / "blocks.csv")
    for D, R in zip(blocks["D_mm"], blocks["roundness"]):
        assert b.roundness_ok(D, R)


def test_class_volumes_within_one_block(run):
    from srmyade.generate import box_volume_mm3, class_volumes_mm3

    cfg, gs, _ = run
    targets = class_volumes_mm3(cfg.generation.gradation,
                                box_volume_mm3(cfg.box.diameter_mm, cfg.box.height_mm))
    for ci, t in enumerate(targets):
        v = gs.block_volume_mm3[gs.block_class == ci]
        assert v.sum() >= t
        assert v.sum() - v[-1] < t          # the last block is the first to reach the target


def test_fractures_inside_blocks_with_eq18_counts_and_angles(run):
    from srmyade.generate import fracture_count
    from srmyade.morphology import fracture_orientation

    cfg, gs, _ = run
    lo, hi = cfg.fractures.block_size_range_mm
    inr = (gs.block_D_mm >= lo) & (gs.block_D_mm <= hi)
    want = np.where(inr, fracture_count(gs.block_volume_mm3, cfg.fractures.frequency_per_mm3), 0)
    np.testing.assert_array_equal(gs.n_fractures_per_block(), want)
    assert gs.n_fractures > 0
    for i in range(gs.n_fractures):
        k = gs.frac_block[i]
        corners_unit = gs.fracture_corners(i) / gs.block_scale[k]
        assert contains(gs.block_coeffs[k], corners_unit).all()
        R = gs.frac_rotation[i]
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-10)
        th, ga = fracture_orientation(gs.block_axes[k], R[:, 0])
        assert th == pytest.approx(gs.frac_theta_deg[i], abs=1e-6)
        assert ga == pytest.approx(gs.frac_gamma_deg[i], abs=1e-6)
        h = gs.frac_half_extents[i]
        assert h[0] >= h[1] >= h[2] > 0


def test_same_seed_same_output_any_jobs_other_seed_differs(library, run):
    cfg, gs, _ = run
    gs2, _, _ = generate_set(cfg, library, seed=11, jobs=2)
    for k, v in gs.arrays().items():
        if k != "config_json":
            np.testing.assert_array_equal(np.asarray(gs2.arrays()[k]), np.asarray(v), err_msg=k)
    gs3, _, _ = generate_set(cfg, library, seed=12, jobs=1)
    assert gs3.block_D_mm.shape != gs.block_D_mm.shape or not np.allclose(gs3.block_D_mm, gs.block_D_mm)


# ------------------------------------------------------------------ impossible requests
def test_bounds_rejecting_everything_stop_with_statistics(library):
    cfg = _small_cfg(max_candidates_per_block=25)
    cfg.bounds.la_over_D = [3.0, 3.1]
    with pytest.raises(GenerationImpossible, match=r"25 candidates in a row.*Statistics: \d+ candidates") as ei:
        generate_set(cfg, library, seed=1, jobs=1)
    assert ei.value.stats["candidates"] >= 25 and ei.value.stats["accepted"] == 0


def test_class_out_of_reach_of_the_bands_is_refused_up_front(library):
    cfg = _small_cfg()
    cfg.generation.gradation[1].d_min_mm, cfg.generation.gradation[1].d_max_mm = 400.0, 500.0
    with pytest.raises(InputError, match=r"gradation\[1\].*sphericity.*empty"):
        generate_set(cfg, library, seed=1, jobs=1)


def test_bounds_fitted_from_library_envelope_every_entry(library):
    from srmyade.generate import fit_bounds_from_library

    cfg = load_config("paper")
    d = library.descriptors
    b = fit_bounds_from_library(d, cfg.bounds)
    # this library has no roundness values: the configured Eq. 6 band is kept
    assert b.r == (cfg.bounds.roundness.slope_low, cfg.bounds.roundness.icpt_low,
                   cfg.bounds.roundness.slope_high, cfg.bounds.roundness.icpt_high)
    for _, row in d.iterrows():
        assert b.shape_reason(row["D_mm"], row["la_mm"], row["lc_mm"], row["sphericity"],
                              margin=1e-9) is None
    # the envelope is tight: the extreme entries sit on the limits
    la = d["la_mm"] / d["D_mm"]
    assert b.la_over_D == pytest.approx((la.min(), la.max()))
    lo = [b.sp_band(D)[0] - s for D, s in zip(d["D_mm"], d["sphericity"])]
    assert max(lo) == pytest.approx(0.0, abs=1e-12)
