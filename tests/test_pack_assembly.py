"""S-RM sample assembly: placement, soil threshold on the relaxed porosity, overlaps, files,
variants, impossible targets."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
from scipy.spatial import cKDTree

from srmyade.config import load_config
from srmyade.errors import InputError
from srmyade.generate.io import GeneratedSet
from srmyade.pack import build_sample, load_sample, union_porosity
from srmyade.run.balance import balance_sample


def _sphere_set(d_mm: np.ndarray, *, degree: int = 2, n_frac_block: int = 0) -> GeneratedSet:
    """Spherical blocks as SH coefficients (unit volume), scaled to diameter d_mm."""
    K = len(d_mm)
    c = np.zeros((K, 2, degree + 1, degree + 1), complex)
    r_unit = (3 / (4 * np.pi)) ** (1 / 3)
    c[:, 0, 0, 0] = 2 * np.sqrt(np.pi) * r_unit
    scale = 0.5 * d_mm * 1e-3 / r_unit
    vol = np.pi / 6 * d_mm ** 3
    fb = np.argsort(-d_mm)[:n_frac_block]  # the largest blocks: placed first
    F = len(fb)
    return GeneratedSet(block_coeffs=c, block_scale=scale, block_D_mm=d_mm, block_volume_mm3=vol,
                        block_class=np.zeros(K, int), frac_block=fb,
                        frac_center=np.zeros((F, 3)),
                        frac_half_extents=np.column_stack([0.2 * d_mm[fb] * 1e-3, 0.12 * d_mm[fb] * 1e-3,
                                                           np.full(F, 0.0006)]),
                        frac_rotation=np.tile(np.eye(3), (F, 1, 1)),
                        frac_theta_deg=np.zeros(F), frac_gamma_deg=np.zeros(F), degree=degree)


def _cfg(diameter, height, vbp, soil_r, porosity, rmax_over_D):
    cfg = load_config("demo")
    cfg.box.diameter_mm, cfg.box.height_mm, cfg.box.split_height_mm = diameter, height, height / 2
    cfg.sample.vbp_pct = vbp
    cfg.soil.radius_mm = list(soil_r)
    cfg.soil.target_porosity = porosity
    cfg.block_balls.rmax_over_D = rmax_over_D
    cfg.generation.gradation[0].d_min_mm, cfg.generation.gradation[0].d_max_mm = 10.0, 20.0
    cfg.generation.gradation[0].vbp_pct = vbp
    del cfg.generation.gradation[1:]
    return cfg


def _blocks_for(cfg, d_lo, d_hi, seed=0, extra=1.03):
    rng = np.random.default_rng(seed)
    v_box = np.pi / 4 * cfg.box.diameter_mm ** 2 * cfg.box.height_mm
    d = []
    while np.sum(np.pi / 6 * np.array(d) ** 3) < extra * cfg.sample.vbp_pct / 100 * v_box:
        d.append(rng.uniform(d_lo, d_hi))
    return np.array(d)


def _overlap_ratios(pos, r, own, kind):
    """Overlap / smaller radius of every overlapping pair of one kind (independent of
    srmyade.pack.relax)."""
    t = cKDTree(pos)
    p = t.query_pairs(2 * r.max(), output_type="ndarray")
    a, b = p[:, 0], p[:, 1]
    ov = r[a] + r[b] - np.linalg.norm(pos[a] - pos[b], axis=1)
    sel = {"soil_soil": (own[a] < 0) & (own[b] < 0),
           "soil_block": (own[a] < 0) != (own[b] < 0),
           "block_block": (own[a] >= 0) & (own[b] >= 0) & (own[a] != own[b])}[kind]
    m = sel & (ov > 0)
    return ov[m] / np.minimum(r[a], r[b])[m]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    # 140 x 100 mm box, soil r 4.8-5 mm (14 diameters across): the lowest porosity that relaxes
    # overlap-free here is 0.50-0.52 (measured; 0.522 with the volume void rule), so the target is 0.53
    cfg = _cfg(140, 100, 20.0, (4.8, 5.0), 0.53, 0.15)
    gs = _sphere_set(_blocks_for(cfg, 15, 20), n_frac_block=3)
    out = tmp_path_factory.mktemp("sample")
    build_sample(cfg, gs, out, seed=11, balance=False)
    return cfg, gs, out


def test_placement_has_no_overlaps(built):
    cfg, _, out = built
    s = load_sample(out)
    pos, r, own = s["ball_pos"], s["ball_radius"], s["ball_owner"]
    blk = own >= 0
    from scipy.spatial import cKDTree

    t = cKDTree(pos[blk])
    pairs = t.query_pairs(2 * r[blk].max(), output_type="ndarray")
    pb, rb, ob = pos[blk], r[blk], own[blk]
    other = ob[pairs[:, 0]] != ob[pairs[:, 1]]
    p = pairs[other]
    gap = np.linalg.norm(pb[p[:, 0]] - pb[p[:, 1]], axis=1) - rb[p[:, 0]] - rb[p[:, 1]]
    assert gap.min() >= -1e-9  # no block-block overlap
    R, H = float(s["box_diameter"]) / 2, float(s["box_height"])
    pb, rb = pos[blk], r[blk]  # no block-wall overlap (soil: test_sample_is_nearly_overlap_free)
    assert np.all(np.hypot(pb[:, 0], pb[:, 1]) + rb <= R + 1e-9)
    assert np.all(pb[:, 2] - rb >= -1e-9) and np.all(pb[:, 2] + rb <= H + 1e-9)
    v_box = np.pi * R ** 2 * H
    vbp = s["block_volume_mm3"].sum() * 1e-9 / v_box
    assert abs(vbp - cfg.sample.vbp_pct / 100) <= 0.01


def test_sample_is_nearly_overlap_free(built):
    cfg, _, out = built
    s = load_sample(out)
    meta = json.loads((out / "sample.json").read_text())
    pos, r, own = s["ball_pos"], s["ball_radius"], s["ball_owner"]
    tol = cfg.sample.max_overlap
    assert tol == 0.02
    for kind in ("soil_soil", "soil_block"):
        ratio = _overlap_ratios(pos, r, own, kind)
        assert len(ratio) == 0 or ratio.max() <= tol + 1e-9, kind
        assert meta["max_overlap"][kind] == pytest.approx(ratio.max() if len(ratio) else 0.0)
    assert len(_overlap_ratios(pos, r, own, "block_block")) == 0
    soil = own < 0
    R, H = float(s["box_diameter"]) / 2, float(s["box_height"])
    wall = np.max(np.column_stack([np.hypot(pos[:, 0], pos[:, 1]) + r - R, r - pos[:, 2],
                                   pos[:, 2] + r - H]), axis=1) / r
    assert wall[soil].max() <= tol + 1e-9 and wall[~soil].max() <= 1e-9
    # the fill really did overlap before: Eq. 20 kept balls up to the threshold
    assert meta["soil_threshold_pct"] > 10
    assert meta["relaxation"]["converged"] and meta["relaxation"]["tolerance"] == tol


def test_json_counts_match_npz_and_porosity(built):
    cfg, _, out = built
    s = load_sample(out)
    meta = json.loads((out / "sample.json").read_text())
    c = meta["counts"]
    assert c["n_balls"] == len(s["ball_radius"])
    assert c["n_bonds"] == len(s["bonds"]) and c["n_bonds_intact"] == len(s["bonds_intact"])
    assert c["n_blocks"] == len(s["block_size_mm"])
    assert c["n_soil_balls"] == int(np.sum(s["ball_owner"] < 0))
    assert c["n_fractures"] == len(s["frac_block"]) == 3
    v_box = np.pi * float(s["box_diameter"]) ** 2 / 4 * float(s["box_height"])
    keep = ~s["ball_in_void"]
    nominal = 1 - np.sum(4 / 3 * np.pi * s["ball_radius"][keep] ** 3) / v_box
    assert abs(nominal - cfg.soil.target_porosity) < 0.002  # after balancing (volumes conserved)
    assert meta["porosity_balls"] == pytest.approx(nominal)
    assert meta["porosity"] == pytest.approx(union_porosity(s["ball_pos"][keep],
                                                            s["ball_radius"][keep], v_box))
    assert abs(meta["porosity"] - cfg.soil.target_porosity) <= 0.01  # overlap-free: union ~ sum
    runs = meta["relaxation_runs"]
    assert runs[-1]["converged"] and runs[-1]["n_soil"] == meta["counts"]["n_soil_balls"]
    curve = meta["porosity_curve"]
    por = [row["porosity"] for row in curve]
    assert all(a >= b - 1e-12 for a, b in zip(por, por[1:]))  # more soil kept, lower porosity
    # rows keeping no more soil than the relaxed set are overlap-free after balancing
    for row in curve:
        if row["n_soil"] <= meta["counts"]["n_soil_balls"]:
            assert row["after_balancing_ok"] is True
    O = s["soil_overlap_degree"]
    assert O.max() * 100 <= meta["soil_threshold_pct"] + 1e-9
    assert (out / "sample.png").stat().st_size > 10000
    assert (out / "porosity_curve.png").is_file()


def test_variants_share_geometry(built):
    _, _, out = built
    s = load_sample(out)
    void, bonds, bi = s["ball_in_void"], s["bonds"], s["bonds_intact"]
    assert void.sum() > 0
    assert not np.any(void[bonds.ravel()])
    assert len(bi) > len(bonds)
    own = s["ball_owner"]
    for b in (bonds, bi):
        assert np.all(own[b[:, 0]] == own[b[:, 1]]) and np.all(own[b[:, 0]] >= 0)


def test_same_seed_same_sample(built, tmp_path):
    cfg, gs, out = built
    small = _sphere_set(np.array([18.0, 16.0, 15.0, 17.0]))
    cfg2 = _cfg(80, 60, 3.5, (3.8, 4.0), 0.45, 0.2)
    a = load_sample(build_sample(cfg2, small, tmp_path / "a", seed=5, balance=False))
    b = load_sample(build_sample(cfg2, small, tmp_path / "b", seed=5, balance=False))
    assert np.array_equal(a["ball_pos"], b["ball_pos"])
    assert np.array_equal(a["bonds"], b["bonds"])


def test_rebuild_reuses_the_block_models_and_gives_the_same_sample(built, tmp_path, monkeypatch):
    """A second build into the same directory resumes after the block models (block_models.npz)
    and writes the identical sample; other settings or another seed rebuild them."""
    import srmyade.pack.block_models as build_mod

    cfg, gs, out = built
    assert (out / "block_models.npz").is_file()
    first = load_sample(out)
    meta = json.loads((out / "sample.json").read_text())
    names = [st["stage"] for st in meta["stages"]]
    assert names[0] == "block_models" and "placement" in names and names[-1] == "save_sample"
    assert all(st["wall_s"] >= 0 and st["peak_rss_mb"]["self"] > 0 for st in meta["stages"])
    assert meta["peak_memory_mb"]["self"] >= max(st["peak_rss_mb"]["self"] for st in meta["stages"])

    def refuse(*a, **k):
        raise AssertionError("block models rebuilt although block_models.npz matches")

    monkeypatch.setattr(build_mod, "_new_block_models", refuse)
    again = load_sample(build_sample(cfg, gs, out, seed=11, balance=False))
    for k in ("ball_pos", "ball_radius", "ball_owner", "ball_in_void", "bonds", "bonds_intact"):
        assert np.array_equal(first[k], again[k]), k
    with pytest.raises(AssertionError, match="rebuilt"):  # another seed: other models
        build_sample(cfg, gs, out, seed=12, balance=False)
    import copy

    finer = copy.deepcopy(cfg.block_balls)
    finer.rmax_over_D = 0.14  # other settings: other models
    with pytest.raises(AssertionError, match="rebuilt"):
        build_mod.build_block_models(gs, finer, seed=np.random.SeedSequence(11).spawn(2)[0],
                                     cache=out / "block_models.npz")
    monkeypatch.undo()
    cache = out / "block_models.npz"  # a file cut short (a full disk, a kill): rebuilt, same sample
    cache.write_bytes(cache.read_bytes()[: cache.stat().st_size // 2])
    rebuilt = load_sample(build_sample(cfg, gs, out, seed=11, balance=False))
    assert np.array_equal(first["ball_pos"], rebuilt["ball_pos"])
    assert np.array_equal(first["bonds"], rebuilt["bonds"])
    from srmyade.pack.block_cache import load_block_models

    with np.load(cache) as z:
        key = str(z["key"])
    assert load_block_models(cache, key) is not None  # and written whole again


def test_rebuild_reuses_the_assembly_before_the_balancing(built, tmp_path, monkeypatch):
    """assembled.npz: a re-run skips placement, soil and relaxation and writes the identical
    sample; a balancing-only setting keeps it, an assembly setting or a file cut short
    assembles afresh (and gives the same sample again)."""
    import copy
    import shutil

    import srmyade.pack.build as build_mod

    cfg, gs, src = built
    out = tmp_path / "s"
    shutil.copytree(src, out)
    assert (out / "assembled.npz").is_file()
    first = load_sample(out)

    def refuse(*a, **k):
        raise AssertionError("assembled again although assembled.npz matches")

    monkeypatch.setattr(build_mod, "assemble_sample", refuse)
    cfg_b = copy.deepcopy(cfg)
    cfg_b.sample.balance_wall_minutes = 5.0  # a balancing setting: the assembly is the same
    cfg_b.sample.balance_check_every = 123
    again = load_sample(build_sample(cfg_b, gs, out, seed=11, balance=False))
    for k in first:
        assert np.array_equal(np.asarray(first[k]), np.asarray(again[k])), k
    meta = json.loads((out / "sample.json").read_text())
    reused = [st for st in meta["stages"] if st.get("reused_from_cache")]
    assert [st["stage"] for st in reused][:1] == ["placement"]
    assert meta["porosity_after_deletion"] == pytest.approx(
        json.loads((src / "sample.json").read_text())["porosity_after_deletion"], abs=0)
    cfg_s = copy.deepcopy(cfg)
    cfg_s.soil.target_porosity = 0.54  # an assembly setting
    with pytest.raises(AssertionError, match="assembled again"):
        build_sample(cfg_s, gs, out, seed=11, balance=False)
    with pytest.raises(AssertionError, match="assembled again"):  # another seed
        build_sample(cfg, gs, out, seed=12, balance=False)
    cfg_m = copy.deepcopy(cfg)
    cfg_m.sample.relax_moving = "overlapping"
    with pytest.raises(AssertionError, match="assembled again"):
        build_sample(cfg_m, gs, out, seed=11, balance=False)
    monkeypatch.undo()
    f = out / "assembled.npz"
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 3])
    rebuilt = load_sample(build_sample(cfg, gs, out, seed=11, balance=False))
    assert np.array_equal(first["ball_pos"], rebuilt["ball_pos"])
    assert not any(st.get("reused_from_cache")
                   for st in json.loads((out / "sample.json").read_text())["stages"])


def test_impossible_vbp_says_what_was_reached(tmp_path):
    cfg = _cfg(80, 60, 80.0, (3.8, 4.0), 0.4, 0.2)
    gs = _sphere_set(_blocks_for(cfg, 15, 20, extra=1.0))
    cfg.sample.max_placement_tries = 50
    with pytest.raises(InputError, match=r"reached VBP .* of the target 80"):
        build_sample(cfg, gs, tmp_path, seed=1, balance=False)


def test_impossible_porosity_says_what_was_reached(tmp_path):
    cfg = _cfg(80, 60, 10.0, (3.8, 4.0), 0.05, 0.2)
    gs = _sphere_set(_blocks_for(cfg, 15, 20))
    with pytest.raises(InputError, match=r"porosity 0.050 cannot be reached: keeping every soil ball"):
        build_sample(cfg, gs, tmp_path, seed=1, balance=False)


def test_unrelaxable_porosity_names_the_lowest_reachable(tmp_path):
    cfg = _cfg(80, 60, 10.0, (3.8, 4.0), 0.40, 0.2)
    gs = _sphere_set(_blocks_for(cfg, 15, 20))
    with pytest.raises(InputError, match=r"0.400 cannot be reached without overlaps") as e:
        build_sample(cfg, gs, tmp_path / "a", seed=1, balance=False)
    msg = str(e.value)
    assert "soil.target_porosity" in msg
    lowest = float(re.search(r"lowest porosity reached overlap-free is (0\.\d+)", msg).group(1))
    advice = float(re.search(r"soil.target_porosity >= (0\.\d+)", msg).group(1))
    # the advice is the first 0.005 grid value at or above the lowest that was re-checked to build
    assert 0.40 < lowest <= advice <= lowest + 0.005 * 4 + 1e-9
    assert "checked: a build at that target relaxes overlap-free" in msg
    assert e.value.advice == pytest.approx(advice, abs=1e-9)
    curve = json.loads((tmp_path / "a" / "porosity_curve.json").read_text())
    assert curve["porosity_lowest_reachable"] == pytest.approx(lowest, abs=5e-4)
    assert curve["porosity_advised"] == pytest.approx(advice, abs=1e-9)
    assert any(not r["converged"] for r in curve["relaxation_runs"])
    assert (tmp_path / "a" / "porosity_curve.png").is_file()
    assert not (tmp_path / "a" / "sample.npz").exists()
    # the advised target does build, overlap-free
    cfg.soil.target_porosity = advice
    s = load_sample(build_sample(cfg, gs, tmp_path / "b", seed=1, balance=False))
    ratio = _overlap_ratios(s["ball_pos"], s["ball_radius"], s["ball_owner"], "soil_block")
    assert ratio.max() <= cfg.sample.max_overlap + 1e-9


@pytest.mark.yade
def test_balancing_keeps_porosity(tmp_path):
    cfg = _cfg(100, 60, 15.0, (3.8, 4.0), 0.50, 0.2)
    cfg.sample.balance_max_iter = 1500
    gs = _sphere_set(_blocks_for(cfg, 12, 16))
    build_sample(cfg, gs, tmp_path, seed=2, balance=balance_sample)
    meta = json.loads((tmp_path / "sample.json").read_text())
    assert meta["balanced"] and meta["balance"]["iterations"] > 0
    assert meta["balance"]["max_overlap"] <= cfg.sample.max_overlap  # at rest, DST stiffness
    assert meta["balance"]["young"] >= 110e6  # no softer than the DST's soil-block contacts
    assert abs(meta["porosity"] - cfg.soil.target_porosity) <= 0.01
    assert max(meta["max_overlap"]["soil_soil"], meta["max_overlap"]["soil_block"]) <= 0.02
    assert meta["balance"]["n_escaped"] <= 0.002 * meta["counts"]["n_balls"]
    s = load_sample(tmp_path)
    # blocks moved rigidly: each block's balls keep their pairwise distances
    own = s["ball_owner"]
    for k in range(3):
        p = s["ball_pos"][own == k]
        c = p - s["block_pos"][k]
        loc = c @ s["block_rotation"][k]  # back to the block frame
        assert np.linalg.norm(loc, axis=1).max() < 0.6 * s["block_size_mm"][k] * 1e-3 + 1e-3
