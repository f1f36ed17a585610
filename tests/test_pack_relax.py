"""Geometric overlap relaxation (srmyade.pack.relax): conservation, walls, trapped balls,
overfull boxes, and the per-pair-type overlap statistics."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import cdist, pdist, squareform

from srmyade.pack.relax import overlap_stats, relax_soil


def _pair_ratio_max(x, r):
    d = squareform(pdist(x))
    ov = r[:, None] + r[None, :] - d
    np.fill_diagonal(ov, -np.inf)
    return float(np.max(ov / np.minimum(r[:, None], r[None, :])))


def _wall_ratio_max(x, r, D, H):
    w = np.max(np.column_stack([np.hypot(x[:, 0], x[:, 1]) + r - D / 2, r - x[:, 2],
                                x[:, 2] + r - H]), axis=1)
    return float(np.max(w / r))


def test_pair_pushed_apart_conserves_centre_of_mass():
    x = np.array([[0.0, 0.0, 5.0], [0.6, 0.2, 5.1]])
    r = np.array([0.5, 0.4])
    res = relax_soil(x, r, np.zeros((0, 3)), np.zeros(0), diameter=20.0, height=10.0, tol=0.01)
    assert res.converged and res.reason == "converged"
    d = np.linalg.norm(res.pos[0] - res.pos[1])
    assert d >= 0.9 - 0.01 * 0.4 - 1e-12  # overlap <= 1 % of the smaller radius
    assert d < 0.9 + 0.1 * 0.4  # relaxes, does not fling them far apart
    # equal and opposite pair forces, unit masses: the centre of mass does not move
    assert np.allclose(res.pos.mean(0), x.mean(0), atol=1e-12)
    # and they separate along the line of centres
    u0 = (x[1] - x[0]) / np.linalg.norm(x[1] - x[0])
    u1 = (res.pos[1] - res.pos[0]) / d
    assert u0 @ u1 == pytest.approx(1.0, abs=1e-9)


def test_balls_pushed_inside_the_cylinder():
    D, H = 10.0, 4.0
    x = np.array([[4.8, 0.0, 2.0], [0.0, -2.0, 0.3], [1.0, 1.0, 3.9]])
    r = np.array([0.5, 0.5, 0.5])
    res = relax_soil(x, r, np.zeros((0, 3)), np.zeros(0), diameter=D, height=H, tol=0.02)
    assert res.converged
    assert _wall_ratio_max(res.pos, r, D, H) <= 0.02 + 1e-12
    assert _wall_ratio_max(x, r, D, H) > 0.5  # they did poke out before


def test_random_overlapping_soil_relaxes_below_tolerance():
    rng = np.random.default_rng(3)
    D, H, n = 20.0, 10.0, 400  # ball volume / box volume = 0.31
    rr, ang = 9.5 * np.sqrt(rng.uniform(size=n)), rng.uniform(0, 2 * np.pi, n)
    x = np.column_stack([rr * np.cos(ang), rr * np.sin(ang), rng.uniform(0.5, 9.5, n)])
    r = rng.uniform(0.9, 1.0, n)
    assert _pair_ratio_max(x, r) > 1.0
    res = relax_soil(x, r, np.zeros((0, 3)), np.zeros(0), diameter=D, height=H, tol=0.02,
                     seed=1)
    assert res.converged
    assert _pair_ratio_max(res.pos, r) <= 0.02 + 1e-9
    assert _wall_ratio_max(res.pos, r, D, H) <= 0.02 + 1e-9


def test_overfull_box_is_reported_not_hidden():
    rng = np.random.default_rng(0)
    D, H, n = 6.0, 2.0, 40  # ball volume 168 > box volume 57: cannot fit
    x = np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(0.5, 1.5, n)])
    res = relax_soil(x, np.ones(n), np.zeros((0, 3)), np.zeros(0), diameter=D, height=H,
                     tol=0.02, max_iter=5000, seed=0)
    assert not res.converged and res.reason in ("stalled", "max_iter")
    assert res.max_overlap > 0.1
    # the reported figure is the real largest overlap of the returned positions
    worst = max(_pair_ratio_max(res.pos, np.ones(n)), _wall_ratio_max(res.pos, np.ones(n), D, H))
    assert res.max_overlap == pytest.approx(worst, rel=1e-9)


def test_ball_trapped_inside_a_block_escapes():
    # a block: cubic lattice of balls r = 0.5, spacing 0.98 (touching), 7 x 7 x 7
    g = (np.arange(7) - 3) * 0.98
    xb = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T + [0.0, 0.0, 6.0]
    rb = np.full(len(xb), 0.5)
    soil = np.array([[0.49, 0.49, 6.49], [5.0, 0.0, 6.0]])  # one deep inside, one free
    rs = np.array([0.5, 0.5])
    res = relax_soil(soil, rs, xb, rb, diameter=14.0, height=12.0, tol=0.02, seed=2,
                     block_owner=np.zeros(len(xb), int))
    assert res.converged
    ov = rs[:, None] + rb[None, :] - cdist(res.pos, xb)
    assert np.max(ov / 0.5) <= 0.02 + 1e-9
    # the trapped ball left the block's bounding cube; the free one did not move
    assert np.max(np.abs(res.pos[0] - [0.0, 0.0, 6.0])) > 3 * 0.98
    assert np.allclose(res.pos[1], soil[1])


def test_overlap_stats_by_pair_type():
    pos = np.array([[0.0, 0.0, 5.0], [1.9, 0.0, 5.0],       # soil-soil: 0.1 / 1
                    [0.0, 3.0, 5.0], [1.4, 3.0, 5.0],       # soil (1) - block (0.5): 0.1 / 0.5
                    [9.55, 0.0, 5.0],                       # block ball 0.05 out of the wall
                    [-5.0, 0.0, 5.0], [-4.2, 0.0, 5.0]])    # two blocks: 0.2 / 0.5
    r = np.array([1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 0.5])
    own = np.array([-1, -1, -1, 0, 1, 2, 3])
    st = overlap_stats(pos, r, own, diameter=20.0, height=10.0)
    assert st["soil_soil"]["max"] == pytest.approx(0.1)
    assert st["soil_soil"]["n_overlapping"] == 1
    assert st["soil_block"]["max"] == pytest.approx(0.2)
    assert st["block_wall"]["max"] == pytest.approx(0.1)
    assert st["block_block"]["max"] == pytest.approx(0.4)
    assert st["soil_wall"]["n_overlapping"] == 0 and st["soil_wall"]["max"] == 0.0
    # balls of one block may overlap (bonded model): not counted
    st2 = overlap_stats(pos, r, np.array([-1, -1, -1, 0, 1, 2, 2]), diameter=20.0, height=10.0)
    assert st2["block_block"]["n_overlapping"] == 0


def test_bad_input_is_rejected():
    with pytest.raises(ValueError, match="radii must be positive"):
        relax_soil(np.zeros((1, 3)), np.array([0.0]), np.zeros((0, 3)), np.zeros(0),
                   diameter=1.0, height=1.0)
    with pytest.raises(ValueError, match="tol"):
        relax_soil(np.zeros((1, 3)), np.array([1.0]), np.zeros((0, 3)), np.zeros(0),
                   diameter=1.0, height=1.0, tol=0.0)


def _block_and_grid_soil():
    """A 7 x 7 x 7 lattice block (balls r 0.5) at (0, 0, 6), soil on a 1.4 grid (r 0.45, gaps
    of 0.5) filling the cylinder D 20, H 12 outside the block, the first grid shell overlapping
    the block by up to 0.87 of its radius, and one soil ball deep inside the block."""
    g = (np.arange(7) - 3) * 0.98
    xb = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T + [0.0, 0.0, 6.0]
    rb = np.full(len(xb), 0.5)
    s = np.arange(-6.3, 6.4, 1.4)
    xs = np.array(np.meshgrid(s, s, s + 6.0, indexing="ij")).reshape(3, -1).T
    rs = np.full(len(xs), 0.45)
    inside = (np.hypot(xs[:, 0], xs[:, 1]) + rs <= 9.9) & (xs[:, 2] >= rs) & (xs[:, 2] <= 12 - rs)
    cheb = np.max(np.abs(xs - [0.0, 0.0, 6.0]), axis=1)
    xs, rs = xs[inside & (cheb > 3.0)], rs[inside & (cheb > 3.0)]
    xs = np.vstack([xs, [[0.49, 0.49, 6.49]]])
    rs = np.append(rs, 0.45)
    return xs, rs, xb, rb


def _all_overlaps_max(x, r, xb, rb, D, H):
    sb = np.max((r[:, None] + rb[None, :] - cdist(x, xb)) / np.minimum(r[:, None], rb[None, :]))
    return max(_pair_ratio_max(x, r), _wall_ratio_max(x, r, D, H), float(sb))


def test_overlapping_mode_moves_only_the_overlapping_balls_and_meets_the_tolerance():
    """moving="overlapping": the balls that overlap nothing stay exactly where they are, the
    result meets the tolerance over every pair of the whole set (fixed soil included), and the
    trapped ball escapes, as with moving="all"."""
    xs, rs, xb, rb = _block_and_grid_soil()
    D, H, tol = 20.0, 12.0, 0.02
    own = np.zeros(len(xb), int)
    start = np.max((rs[:, None] + rb[None, :] - cdist(xs, xb)) / 0.45, axis=1)
    hit = start > 0
    assert 30 < hit.sum() < 0.5 * len(xs) and start.max() > 0.7  # a real overlapping shell
    res = relax_soil(xs, rs, xb, rb, diameter=D, height=H, tol=tol, seed=3, block_owner=own,
                     moving="overlapping")
    full = relax_soil(xs, rs, xb, rb, diameter=D, height=H, tol=tol, seed=3, block_owner=own)
    for r_ in (res, full):
        assert r_.converged
        assert _all_overlaps_max(r_.pos, rs, xb, rb, D, H) <= tol + 1e-9
        assert np.max(np.abs(r_.pos[-1] - [0.0, 0.0, 6.0])) > 3 * 0.98  # escaped the block
    # the grid's gaps (0.5) exceed the halo: exactly the overlapping balls moved
    assert res.n_moving == int(hit.sum()) and full.n_moving == len(xs)
    assert np.array_equal(res.pos[~hit], xs[~hit])
    assert np.all(np.linalg.norm(res.pos[hit] - xs[hit], axis=1) > 0)
    assert res.max_overlap == pytest.approx(max(0.0, _all_overlaps_max(res.pos, rs, xb, rb, D, H)),
                                            abs=1e-9)


def test_overlapping_mode_takes_the_neighbours_along_and_reports_a_jam():
    """A soil neighbour within the halo moves too; an overfull box is reported as with "all"
    (every ball overlaps, so every ball moves), with the real largest overlap."""
    xb = np.array([[0.0, 0.0, 5.0]])
    rb = np.array([1.0])
    xs = np.array([[1.3, 0.0, 5.0], [2.4, 0.0, 5.0], [-6.0, 0.0, 5.0]])  # overlap 0.2, gap 0.1, far
    rs = np.array([0.5, 0.5, 0.5])
    res = relax_soil(xs, rs, xb, rb, diameter=20.0, height=10.0, tol=0.01, moving="overlapping")
    assert res.converged and res.n_moving == 2
    assert np.array_equal(res.pos[2], xs[2])
    assert _all_overlaps_max(res.pos, rs, xb, rb, 20.0, 10.0) <= 0.01 + 1e-9
    rng = np.random.default_rng(0)
    n = 40
    x = np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(0.5, 1.5, n)])
    jam = relax_soil(x, np.ones(n), np.zeros((0, 3)), np.zeros(0), diameter=6.0, height=2.0,
                     tol=0.02, max_iter=3000, seed=0, moving="overlapping")
    assert not jam.converged and jam.n_moving == n and jam.max_overlap > 0.1
    assert jam.max_overlap == pytest.approx(max(_pair_ratio_max(jam.pos, np.ones(n)),
                                                _wall_ratio_max(jam.pos, np.ones(n), 6.0, 2.0)),
                                            rel=1e-9)
    with pytest.raises(ValueError, match="moving"):
        relax_soil(x, np.ones(n), np.zeros((0, 3)), np.zeros(0), diameter=6.0, height=2.0,
                   moving="some")


def test_the_skin_changes_speed_not_the_result():
    """relax_skin: the neighbour lists' skin changes how often they are rebuilt, not the
    relaxation (the same steps, positions equal to rounding)."""
    rng = np.random.default_rng(3)
    D, H, n = 20.0, 10.0, 400
    rr, ang = 9.5 * np.sqrt(rng.uniform(size=n)), rng.uniform(0, 2 * np.pi, n)
    x = np.column_stack([rr * np.cos(ang), rr * np.sin(ang), rng.uniform(0.5, 9.5, n)])
    r = rng.uniform(0.9, 1.0, n)
    ref = relax_soil(x, r, np.zeros((0, 3)), np.zeros(0), diameter=D, height=H, tol=0.02, seed=1)
    for skin in (1.0, 3.0, 10.0):
        res = relax_soil(x, r, np.zeros((0, 3)), np.zeros(0), diameter=D, height=H, tol=0.02,
                         seed=1, skin=skin)
        assert res.converged and res.iterations == ref.iterations
        assert np.max(np.abs(res.pos - ref.pos)) < 1e-9
    with pytest.raises(ValueError, match="skin"):
        relax_soil(x, r, np.zeros((0, 3)), np.zeros(0), diameter=D, height=H, skin=0.0)


def test_overlapping_mode_frees_a_ball_fenced_in_by_fixed_soil():
    """A soil ball deep in a block, inside a shell of soil balls that overlap nothing and lie
    beyond the halo (so they are held fixed), with no hole it fits through: the first pass
    stalls (escape moves off), the second moves the shell balls beside it, and the whole set
    ends within the tolerance; the shell's far side never moves."""
    c = np.array([0.0, 0.0, 6.0])
    n = 90  # Fibonacci shell of radius 3.1: spacing >= 1.01, every spot at 2.5 within 0.98 of one
    i = np.arange(n) + 0.5
    phi, th = np.arccos(1 - 2 * i / n), np.pi * (1 + 5 ** 0.5) * i
    shell = c + 3.1 * np.column_stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)])
    a = c + np.array([1.8, 0.0, 0.0])  # overlaps the block (r 2) by 0.7
    xs = np.vstack([a, shell])
    rs = np.full(len(xs), 0.5)
    xb, rb = c[None, :], np.array([2.0])
    assert np.min(np.linalg.norm(shell - a, axis=1)) > 1.5 * 0.5 + 0.5  # beyond the halo
    res = relax_soil(xs, rs, xb, rb, diameter=20.0, height=12.0, tol=0.02, escape_rounds=0,
                     moving="overlapping", seed=0)
    assert res.converged
    assert _all_overlaps_max(res.pos, rs, xb, rb, 20.0, 12.0) <= 0.02 + 1e-9
    moved = np.linalg.norm(res.pos - xs, axis=1) > 0
    assert moved[0] and moved[1:].sum() >= 1 and res.n_moving > 1  # the shell made room
    far = (shell - c) @ np.array([1.0, 0.0, 0.0]) < -2.0
    assert far.sum() > 10 and not moved[1:][far].any()


def test_escape_candidates_step_a_quarter_radius_out_to_reach_times_the_radius():
    """A ball of radius 4 with a reach of 5.5 gets rays of 22 steps of 1, the last at 22 = 5.5 x 4
    (the longer rays every recorded sample was relaxed with; _ray_candidates' docstring)."""
    from srmyade.pack.relax import _ray_candidates

    dirs = np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])
    p0 = np.array([1.0, 2.0, 3.0])
    pts = _ray_candidates(p0, 4.0, dirs, 5.5)
    dist = np.linalg.norm(pts - p0, axis=1).reshape(2, -1)
    assert dist.shape == (2, 22)
    np.testing.assert_allclose(dist[0], np.arange(1, 23) * 1.0)
    np.testing.assert_allclose(dist[1], dist[0])
    np.testing.assert_allclose(pts[21], p0 + [22.0, 0.0, 0.0])
    np.testing.assert_allclose(pts[22], p0 + [0.0, 0.6, 0.8])  # the second ray starts at ri / 4
