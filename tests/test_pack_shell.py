"""Buried block balls (srmyade.pack.shell): which balls a rigid-clump balancing may leave out,
checked against a ball-packed sphere (analytic depths), probe spheres pressed onto the block,
soil balls sunk into it, and the clump mass they leave."""
from __future__ import annotations

import json

import numpy as np
import pytest
from test_pack_assembly import _blocks_for, _cfg, _sphere_set

from srmyade.pack import build_sample, load_sample
from srmyade.pack.shell import buried_balls, clump_mass_scale
from srmyade.pack.template import template_packing
from srmyade.run.balance import balance_sample

R_BLOCK = 8.0  # block radius in units of r_max


@pytest.fixture(scope="module")
def ball_sphere():
    """A sphere of radius 8 r_max (r_max = 1 mm) cut from the dense template packing (rho 0.4):
    every template ball whose centre lies inside; ~1000 balls."""
    t = template_packing(0.4, n=3000, seed=12345)
    box = t.box
    shifts = np.array([[i, j, k] for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)], float)
    pos = (t.pos[None, :, :] + box * shifts[:, None, :]).reshape(-1, 3) - 0.5 * box
    rad = np.tile(t.radius, len(shifts))
    keep = np.linalg.norm(pos, axis=1) + rad <= R_BLOCK
    return 1e-3 * pos[keep], 1e-3 * rad[keep]


def test_buried_balls_of_a_ball_packed_sphere_follow_the_analytic_depth(ball_sphere):
    pos, rad = ball_sphere
    owner = np.zeros(len(rad), int)
    r_max = rad.max()
    surface = (np.linalg.norm(pos, axis=1) + rad).max()  # the envelope sphere's radius
    depth_true = surface - np.linalg.norm(pos, axis=1) - rad  # ball surface below the envelope
    for depth in (0.5, 1.0):
        b = buried_balls(pos, rad, owner, depth=depth)
        # never a ball near the surface; every ball well below it (the method errs shallow by
        # the pore closing and two voxel half-diagonals, < 2.5 r_max in all)
        assert not b[depth_true <= depth * r_max].any()
        assert b[depth_true > (depth + 2.5) * r_max].all()
        assert 0.05 < b.mean() < 0.6
    # deeper threshold, fewer balls buried
    assert buried_balls(pos, rad, owner, depth=1.0).sum() < buried_balls(pos, rad, owner, depth=0.5).sum()


def test_no_probe_pressed_onto_the_block_touches_a_buried_ball(ball_sphere):
    """Spheres of 0.5-3 r_max brought along random rays until they touch the outermost ball,
    then pushed 0.2 r_max further in: every ball they overlap is kept."""
    pos, rad = ball_sphere
    owner = np.zeros(len(rad), int)
    buried = buried_balls(pos, rad, owner, depth=0.5)
    r_max = rad.max()
    rng = np.random.default_rng(3)
    n_touched = 0
    for _ in range(400):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        rp = rng.uniform(0.5, 3.0) * r_max
        # largest s at which the probe at s u touches a ball: |s u - p| = r + rp
        b = pos @ u
        c = np.sum(pos * pos, axis=1) - (rad + rp) ** 2
        disc = b * b - c
        ok = disc >= 0
        s = np.max(b[ok] + np.sqrt(disc[ok])) - 0.2 * r_max
        hit = np.linalg.norm(pos - s * u, axis=1) < rad + rp
        n_touched += int(hit.sum())
        assert not buried[hit].any()
    assert n_touched > 400


def test_a_soil_ball_sunk_into_a_block_keeps_the_balls_it_overlaps(ball_sphere):
    pos, rad = ball_sphere
    soil_pos = np.array([[0.0, 0.0, 0.0]])  # at the block's centre, as the paper protocol may leave one
    soil_r = np.array([2.5e-3])
    P = np.vstack([pos, soil_pos])
    r = np.concatenate([rad, soil_r])
    own = np.concatenate([np.zeros(len(rad), int), [-1]])
    b = buried_balls(P, r, own, depth=0.5)
    touched = np.linalg.norm(pos - soil_pos[0], axis=1) < rad + soil_r[0]
    assert touched.sum() > 10
    assert not b[:-1][touched].any() and not b[-1]
    alone = buried_balls(pos, rad, np.zeros(len(rad), int), depth=0.5)
    assert alone[touched].all()  # the same balls are buried without the soil ball


def test_clump_mass_scale_restores_each_blocks_volume():
    rad = np.array([1.0, 1.0, 2.0, 2.0, 1.0, 3.0])
    owner = np.array([0, 0, 0, 0, -1, 2])
    keep = np.array([True, False, True, False, True, True])
    s = clump_mass_scale(rad, owner, keep)
    assert s == pytest.approx([(2 + 16) / (1 + 8), 1.0, 1.0])
    with pytest.raises(ValueError, match="depth > 0"):
        buried_balls(np.zeros((1, 3)), np.ones(1), np.zeros(1, int), depth=0.0)


@pytest.mark.yade
def test_balancing_without_the_buried_balls_moves_every_block_rigidly(tmp_path):
    cfg = _cfg(100, 60, 15.0, (3.8, 4.0), 0.50, 0.07)  # 12-16 mm blocks of ~500 balls
    cfg.sample.balance_max_iter = 1000
    gs = _sphere_set(_blocks_for(cfg, 12, 16))
    runs = {}
    for skip in (True, False):
        cfg.sample.balance_skip_buried = skip
        d = tmp_path / ("skip" if skip else "all")
        build_sample(cfg, gs, d, seed=2, balance=balance_sample)
        runs[skip] = (json.loads((d / "sample.json").read_text()), load_sample(d))
    meta, s = runs[True]
    meta_all, s_all = runs[False]
    n_block = int(np.sum(s["ball_owner"] >= 0))
    assert 0.05 * n_block < meta["balance"]["n_balls_buried_skipped"] < 0.6 * n_block
    assert meta_all["balance"]["n_balls_buried_skipped"] == 0
    assert meta["balance"]["n_balls"] == meta["counts"]["n_balls"] - meta["balance"]["n_balls_buried_skipped"]
    for m in (meta, meta_all):
        assert m["balance"]["max_overlap"] <= cfg.sample.max_overlap
    own = s["ball_owner"]
    for k in range(len(s["block_size_mm"])):
        sel = own == k
        # the buried balls followed their block: the block frame sees every ball where it was
        loc = (s["ball_pos"][sel] - s["block_pos"][k]) @ s["block_rotation"][k]
        loc_all = (s_all["ball_pos"][sel] - s_all["block_pos"][k]) @ s_all["block_rotation"][k]
        assert np.abs(loc - loc_all).max() < 1e-9
        # and the clump's motion is that of the full clump within a small fraction of a ball
        assert np.linalg.norm(s["block_pos"][k] - s_all["block_pos"][k]) < 0.2 * s["ball_radius"][sel].max()
    assert meta["porosity"] == pytest.approx(meta_all["porosity"], abs=2e-3)
