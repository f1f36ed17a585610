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
        # two voxels, 0.67 r_max, and by the closed pores' roughness: < 3 r_max in all)
        assert not b[depth_true <= depth * r_max].any()
        assert b[depth_true > (depth + 3.0) * r_max].all()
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


def _two_blocks_and_soil(ball_sphere, rng):
    """The ball sphere twice (20 mm apart, the second rotated), 30 soil balls of 4 mm around them,
    in a shuffled order (owners interleaved)."""
    pos, rad = ball_sphere
    c, s = np.cos(0.7), np.sin(0.7)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    soil = rng.normal(size=(30, 3))
    soil = 0.02 * soil / np.linalg.norm(soil, axis=1)[:, None] + [0.01, 0, 0]
    P = np.vstack([pos, pos @ rot.T + [0.02, 0, 0], soil])
    r = np.concatenate([rad, rad, np.full(30, 4e-3)])
    own = np.concatenate([np.zeros(len(rad), int), np.ones(len(rad), int), -np.ones(30, int)])
    perm = rng.permutation(len(r))
    return P[perm], r[perm], own[perm], perm


def test_buried_balls_do_not_depend_on_the_order_of_the_balls(ball_sphere):
    pos, rad, own, perm = _two_blocks_and_soil(ball_sphere, np.random.default_rng(5))
    b = buried_balls(pos, rad, own)
    inv = np.argsort(perm)  # back to blocks first, soil last
    assert np.array_equal(b[inv], buried_balls(pos[inv], rad[inv], own[inv]))
    for k in (0, 1):  # each block as if alone, but for the balls the soil sunk into it keeps
        sel = np.flatnonzero(own == k)
        alone = buried_balls(pos[sel], rad[sel], np.zeros(len(sel), int))
        assert not (b[sel] & ~alone).any() and 0.05 < b[sel].mean() < 0.6
    assert not b[own < 0].any()
    # the guard: no ball a soil ball overlaps is buried, nor any within a soil diameter of one
    # sunk past the closed pores (overlap > 0.5 r_max); the case is in this scene
    soil = np.flatnonzero(own < 0)
    blk = np.flatnonzero(own >= 0)
    n_sunk = 0
    for i in soil:
        d = np.linalg.norm(pos[blk] - pos[i], axis=1)
        assert not b[blk[d < rad[blk] + rad[i]]].any()
        if np.any(rad[blk] + rad[i] - d > 0.5 * rad[blk].max()):
            n_sunk += 1
            assert not b[blk[d < rad[blk] + 3 * rad[i]]].any()
    assert n_sunk >= 1


def test_a_block_whose_pores_a_soil_ball_could_enter_keeps_every_ball(ball_sphere):
    pos, rad = ball_sphere
    P = np.vstack([pos, [[0.05, 0, 0]]])
    own = np.concatenate([np.zeros(len(rad), int), [-1]])
    for soil_r, any_buried in ((0.4 * rad.max(), False), (0.6 * rad.max(), True)):  # close = 0.5
        b = buried_balls(P, np.concatenate([rad, [soil_r]]), own)
        assert b.any() == any_buried


def _fake_yade(moves):
    """A stand-in for run_yade: moves each block's sent balls by a known rigid motion and every
    soil ball by a constant, and writes balanced.npz as balance.py does."""
    def run(work, *, script, threads, timeout_s, args=()):
        assert list(args) == []  # no checkpoint in a fresh work directory: not a resume
        z = np.load(work / "sample.npz")
        pos, own = z["ball_pos"].copy(), z["ball_owner"]
        for k, (R, t) in moves.items():
            pos[own == k] = pos[own == k] @ R.T + t
        pos[own < 0] += [1e-4, 0, 0]
        np.savez(work / "balanced.npz", ball_pos=pos, ball_radius=z["ball_radius"])
        run.scale = z["block_mass_scale"]
        return {"status": "converged", "n_balls": len(own), "iterations": 1}
    return run


@pytest.mark.parametrize("protocol", ["relaxed", "paper"])
def test_buried_balls_follow_their_block_and_paper_sends_every_ball(ball_sphere, monkeypatch, tmp_path,
                                                                    protocol):
    import srmyade.run.balance as bal
    from srmyade.config import load_config

    pos, rad, own, _ = _two_blocks_and_soil(ball_sphere, np.random.default_rng(6))
    a = 0.01
    moves = {0: (np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]),
                 np.array([1e-4, -2e-4, 3e-4])),
             1: (np.eye(3), np.array([0.0, 5e-4, 0.0]))}
    fake = _fake_yade(moves)
    monkeypatch.setattr(bal, "run_yade", fake)
    cfg = load_config("demo")
    cfg.soil.protocol = protocol
    arrays = {"ball_pos": pos, "ball_radius": rad, "ball_owner": own, "box_diameter": 0.2,
              "box_height": 0.1, "block_size_mm": np.array([16.0, 16.0]),
              "block_pos": np.array([[0.0, 0, 0], [0.02, 0, 0]]), "block_rotation": np.tile(np.eye(3), (2, 1, 1)),
              "frac_center_world": np.zeros((0, 3)), "frac_rotation_world": np.zeros((0, 3, 3)),
              "frac_block": np.zeros(0, int)}
    out, summary = bal.balance_sample(arrays, cfg, tmp_path)
    buried = buried_balls(pos, rad, own)
    if protocol == "paper":
        assert summary["n_balls_buried_skipped"] == 0 and summary["n_balls"] == len(rad)
        assert np.all(fake.scale == 1.0)
    else:
        assert summary["n_balls_buried_skipped"] == buried.sum() > 0
        assert summary["n_balls"] == len(rad) - buried.sum()
        for k in (0, 1):  # the clump of the sent balls has the whole block's mass
            sel = own == k
            assert fake.scale[k] == pytest.approx(np.sum(rad[sel] ** 3) / np.sum(rad[sel & ~buried] ** 3))
    for k, (R, t) in moves.items():  # every ball of a block, sent or buried, moved rigidly
        sel = own == k
        assert np.abs(out["ball_pos"][sel] - (pos[sel] @ R.T + t)).max() < 1e-12
        assert np.allclose(out["block_pos"][k], R @ arrays["block_pos"][k] + t, atol=1e-12)
    assert np.allclose(out["ball_pos"][own < 0], pos[own < 0] + [1e-4, 0, 0], atol=1e-15)
    assert np.array_equal(out["ball_radius"], rad)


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
