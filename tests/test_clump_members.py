"""Rigid clumps without their buried members (dst.skip_buried_members): the stand-in spheres keep
each block's volume, centroid and second moments (so a YADE clump's mass, centre of mass and
inertia tensor) against analytic sets of spheres, and the export writes what it left out."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from srmyade.config import load_config
from srmyade.run.clump_members import BURIED_FILE
from srmyade.run.export import export_dst
from srmyade.run.synthetic import make_test_sample
from srmyade.yade_scripts import srm_contract as contract


def _moments_of(pos, rad):
    return contract.sphere_moments(pos, rad)


def test_sphere_moments_by_hand():
    r = 0.003
    v = 4.0 / 3.0 * math.pi * r ** 3
    V, c, S = _moments_of([[0.01, -0.02, 0.03]], [r])
    assert V == pytest.approx(v, rel=1e-14)
    np.testing.assert_allclose(c, [0.01, -0.02, 0.03], rtol=1e-14)
    np.testing.assert_allclose(S, np.eye(3) * v * r * r / 5.0, rtol=1e-12)
    # a solid sphere's inertia per unit density: 2/5 V r^2 on every axis
    np.testing.assert_allclose(contract.inertia_of_moments(S), np.eye(3) * 0.4 * v * r * r, rtol=1e-12)
    # two equal spheres at +-a on x: S_xx = 2 v a^2 + 2 v r^2 / 5, parallel-axis theorem
    a = 0.01
    V, c, S = _moments_of([[a, 0, 0], [-a, 0, 0]], [r, r])
    np.testing.assert_allclose(c, 0.0, atol=1e-18)
    np.testing.assert_allclose(np.diag(S), [2 * v * a * a + 2 * v * r * r / 5, 2 * v * r * r / 5,
                                            2 * v * r * r / 5], rtol=1e-12)
    np.testing.assert_allclose(S - np.diag(np.diag(S)), 0.0, atol=1e-30)


def _check_conserved(pos, rad, owner, buried, g_pos, g_rad, g_own):
    for k in np.unique(owner[owner >= 0]):
        whole = _moments_of(pos[owner == k], rad[owner == k])
        kept = (owner == k) & ~buried
        mixed = _moments_of(np.r_[pos[kept], g_pos[g_own == k]], np.r_[rad[kept], g_rad[g_own == k]])
        assert mixed[0] == pytest.approx(whole[0], rel=1e-12)
        assert np.abs(mixed[1] - whole[1]).max() < 1e-12 * np.abs(pos).max()
        assert np.abs(mixed[2] - whole[2]).max() < 1e-11 * np.abs(whole[2]).max()


def test_stand_ins_keep_volume_centroid_and_second_moments_of_random_blocks():
    rng = np.random.default_rng(7)
    pos, rad, own, bur = [], [], [], []
    for k in range(5):  # ellipsoidal blocks of random balls, the inner ones buried
        axes = rng.uniform(0.004, 0.012, 3)
        p = rng.uniform(-1, 1, (4000, 3)) * axes
        rho = np.linalg.norm(p / axes, axis=1)
        p, rho = p[rho < 1][:400], rho[rho < 1][:400]
        rot, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        pos.append(p @ rot.T + rng.uniform(-0.05, 0.05, 3))
        rad.append(rng.uniform(2e-4, 6e-4, len(p)))
        own.append(np.full(len(p), k))
        bur.append(rho < rng.uniform(0.4, 0.8))
    pos, rad, own, bur = (np.concatenate(x) for x in (pos, rad, own, bur))
    # soil balls are never members
    pos = np.r_[pos, rng.uniform(-0.05, 0.05, (30, 3))]
    rad = np.r_[rad, np.full(30, 0.004)]
    own = np.r_[own, np.full(30, contract.SOIL)]
    bur = np.r_[bur, np.zeros(30, bool)]
    g_pos, g_rad, g_own = contract.clump_ghosts(pos, rad, own, bur)
    assert set(g_own) == set(range(5)) and len(g_rad) == 30  # six per block: q = 1 here
    _check_conserved(pos, rad, own, bur, g_pos, g_rad, g_own)
    # a block with nothing buried gets no stand-in
    bur2 = bur & (own != 2)
    assert 2 not in set(contract.clump_ghosts(pos, rad, own, bur2)[2])


def test_a_thin_buried_layer_needs_smaller_stand_ins():
    """A flat buried layer (second moment along z from the balls' own size only): six spheres of
    its volume are too big to match it, so q doubles until they fit; still conserved."""
    g = np.arange(-10, 11) * 0.001
    X, Y = np.meshgrid(g, g, indexing="ij")
    layer = np.c_[X.ravel(), Y.ravel(), np.zeros(X.size)]
    shell = np.array([[0.02, 0, 0], [-0.02, 0, 0], [0, 0.02, 0], [0, -0.02, 0], [0, 0, 0.01], [0, 0, -0.01]])
    pos = np.r_[layer, shell]
    rad = np.r_[np.full(len(layer), 0.0005), np.full(len(shell), 0.001)]
    own = np.zeros(len(rad), int)
    bur = np.r_[np.ones(len(layer), bool), np.zeros(len(shell), bool)]
    g_pos, g_rad, g_own = contract.clump_ghosts(pos, rad, own, bur)
    assert len(g_rad) > 6 and len(g_rad) % 6 == 0
    assert g_rad.max() <= 0.0005 * (1 + 1e-12) * 2 ** (1 / 3)  # shrunk to about the layer's balls
    _check_conserved(pos, rad, own, bur, g_pos, g_rad, g_own)


@pytest.fixture
def fine_sample(tmp_path):
    make_test_sample(tmp_path / "sample", diameter=0.06, height=0.04, soil_radius=(0.0024, 0.0025),
                     blocks=[((-0.012, 0.0, 0.02), 0.008), ((0.013, 0.0, 0.02), 0.007)],
                     block_ball_radius=0.0008, seed=3)
    return tmp_path / "sample"


def test_export_writes_the_buried_members_and_their_stand_ins(fine_sample, tmp_path):
    cfg = load_config("paper")
    run = export_dst(fine_sample, tmp_path / "u", variant="unbreakable", normal_stress_kpa=100, cfg=cfg)
    spec = json.loads((run / "spec.json").read_text())
    sec = spec["clumps"]
    assert sec["skip_buried_members"] and sec["buried_file"] == BURIED_FILE and sec["skip_reason"] is None
    with np.load(run / "sample.npz") as d:
        sel = contract.select_variant(d, "unbreakable")
        own_all = np.asarray(d["ball_owner"])
    with np.load(run / BURIED_FILE) as z:
        rows, g_pos, g_rad, g_own = (z[k] for k in ("buried_index", "ghost_pos", "ghost_radius", "ghost_owner"))
    assert len(rows) == sec["n_buried_members"] > 0 and len(g_rad) == sec["n_ghosts"] >= 6
    assert 0.0 <= sec["ghost_overhang_m"] < 0.008  # within a block radius of its kept members
    own_rows = own_all[rows]
    for k in np.unique(g_own):  # only blocks that come out with fewer bodies
        assert (g_own == k).sum() < (own_rows == k).sum()
    assert np.all(own_all[rows] >= 0)  # block balls only
    bur = np.isin(sel["index"], rows)
    _check_conserved(sel["pos"], sel["radius"], sel["owner"], bur, g_pos, g_rad, g_own)
    est = json.loads((run / "estimate.json").read_text())
    assert est["n_balls"] == len(sel["radius"]) - len(rows) and est["n_buried_members_skipped"] == len(rows)
    # nothing is left out: another variant, the setting off, an MPI run
    off = load_config("paper", overrides={"dst": {"skip_buried_members": False}})
    for name, kw in (("fractured", dict(variant="fractured", cfg=cfg)),
                     ("off", dict(variant="unbreakable", cfg=off)),
                     ("mpi", dict(variant="unbreakable", cfg=cfg, mpi=2))):
        r = export_dst(fine_sample, tmp_path / name, normal_stress_kpa=100, **kw)
        s = json.loads((r / "spec.json").read_text())["clumps"]
        assert s["buried_file"] is None and s["n_buried_members"] == 0 and s["skip_reason"]
        assert not (r / BURIED_FILE).exists()
    assert "MPI" in s["skip_reason"]


def test_blocks_with_fewer_buried_members_than_stand_ins_keep_them(tmp_path):
    """A coarse block (8 mm, 2 mm balls) has only a few buried members: fewer than the six
    stand-ins they would need, so nothing is left out and the reason says why."""
    make_test_sample(tmp_path / "s", diameter=0.05, height=0.03, blocks=[((0.0, 0.0, 0.015), 0.008)],
                     block_ball_radius=0.002, fracture=True)
    run = export_dst(tmp_path / "s", tmp_path / "u", variant="unbreakable", normal_stress_kpa=100,
                     cfg=load_config("paper"))
    sec = json.loads((run / "spec.json").read_text())["clumps"]
    assert sec["buried_file"] is None and sec["n_buried_members"] == 0 and sec["n_ghosts"] == 0
    assert "stand-ins" in sec["skip_reason"] or "deep enough" in sec["skip_reason"]
    assert not (run / BURIED_FILE).exists()
