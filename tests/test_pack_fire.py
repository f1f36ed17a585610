"""FIRE relaxation and the harmonic overlap-force kernel (srmyade.pack.fire)."""
from __future__ import annotations

import dataclasses
from itertools import combinations

import numpy as np
import pytest

from srmyade.pack.fire import PACKING, SOIL, FireParams, fire, net_force, overlap_forces, row_norms


def _all_pairs(n):
    p = np.array(list(combinations(range(n), 2)))
    return p[:, 0], p[:, 1]


def _pair_forces(r):
    """Force callback for free balls with harmonic overlaps; info = largest overlap ratio."""
    i, j = _all_pairs(len(r))

    def force(x):
        pf = overlap_forces(i, j, x, r)
        return net_force(len(x), pf), float(pf.ratio.max(initial=0.0))

    return force


# --- the kernel -----------------------------------------------------------------------------

def test_pair_force_by_hand():
    x = np.array([[0.0, 0.0, 0.0], [1.5, 0.0, 0.0]])
    r = np.array([1.0, 1.0])
    pf = overlap_forces(np.array([0]), np.array([1]), x, r)
    assert pf.overlap.tolist() == [0.5]
    assert pf.ratio.tolist() == [0.5]
    assert pf.force.tolist() == [[-0.5, 0.0, 0.0]]  # on ball 0, away from ball 1
    assert net_force(2, pf).tolist() == [[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0]]


def test_triplet_forces_by_hand_and_newton_third_law():
    # 0-1 overlap 0.4, 0-2 overlap 0.3 (ratio 0.6), 1-2 at distance 2.0 > 1.5: dropped
    x = np.array([[0.0, 0.0, 0.0], [1.6, 0.0, 0.0], [0.0, 1.2, 0.0]])
    r = np.array([1.0, 1.0, 0.5])
    i, j = _all_pairs(3)
    for kw in ({}, {"distance": "linalg", "rng": np.random.default_rng(0)}):
        pf = overlap_forces(i, j, x, r, **kw)
        assert pf.i.tolist() == [0, 0] and pf.j.tolist() == [1, 2]
        assert pf.overlap == pytest.approx([0.4, 0.3], abs=1e-15)
        assert pf.ratio == pytest.approx([0.4, 0.6], abs=1e-15)
        F = net_force(3, pf)
        assert F == pytest.approx(np.array([[-0.4, -0.3, 0.0], [0.4, 0.0, 0.0],
                                            [0.0, 0.3, 0.0]]), abs=1e-15)
        assert np.abs(F.sum(axis=0)).max() <= 1e-15


def test_periodic_minimum_image():
    x = np.array([[0.2, 1.0, 1.0], [2.9, 1.0, 1.0]])  # 0.3 apart across the face of a 3-cube
    r = np.array([0.5, 0.5])
    pf = overlap_forces(np.array([0]), np.array([1]), x, r, box=3.0)
    assert pf.overlap == pytest.approx([0.7], abs=1e-12)
    assert pf.force == pytest.approx(np.array([[0.7, 0.0, 0.0]]), abs=1e-12)
    assert len(overlap_forces(np.array([0]), np.array([1]), x, r).i) == 0  # not periodic


def test_fixed_partner_gets_no_reaction():
    xs = np.array([[0.0, 0.0, 0.9]])
    xb, rb = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]]), np.array([0.5, 0.5])
    pf = overlap_forces(np.array([0, 0]), np.array([0, 1]), xs, np.array([0.6]), x_j=xb, r_j=rb)
    assert pf.j.tolist() == [0]
    assert pf.ratio == pytest.approx([0.2 / 0.5])
    assert net_force(1, pf, reaction=False) == pytest.approx(np.array([[0.0, 0.0, 0.2]]))


def test_coincident_centres():
    x = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    r = np.array([0.5, 0.3])
    i, j = np.array([0]), np.array([1])
    assert net_force(2, overlap_forces(i, j, x, r)).tolist() == [[0.0] * 3] * 2
    F = net_force(2, overlap_forces(i, j, x, r, rng=np.random.default_rng(1)))
    assert np.linalg.norm(F[0]) == pytest.approx(0.8)  # full overlap, random direction
    assert F[1].tolist() == (-F[0]).tolist()


def test_row_norms_agree():
    a = np.array([[3.0, 4.0, 0.0], [1.0, 2.0, 2.0]])
    assert row_norms(a).tolist() == [5.0, 3.0]
    assert row_norms(a, "linalg").tolist() == [5.0, 3.0]


# --- the FIRE loop --------------------------------------------------------------------------

@pytest.mark.parametrize("params", [PACKING, SOIL])
def test_quadratic_bowl_reaches_its_minimum(params):
    k = np.array([[1.0, 4.0, 0.25], [2.0, 1.0, 9.0]])
    x_star = np.array([[0.3, -0.2, 1.0], [-1.0, 0.5, 0.0]])
    x0 = np.zeros((2, 3))

    def force(x):
        F = -k * (x - x_star)
        return F, float(np.abs(F).max())

    run = fire(x0, force, lambda _, fmax: "done" if fmax < 1e-12 else None, max_steps=5000,
               params=params)
    assert run.reason == "done" and 0 < run.steps < 5000
    assert run.x == pytest.approx(x_star, abs=1e-11)
    assert x0.tolist() == [[0.0] * 3] * 2  # the start is copied, not moved


@pytest.mark.parametrize("max_step", [0.05, 1e-4])
def test_two_balls_separate_to_touching(max_step):
    """Overlap 0.3: they part along the line of centres until they just touch. The last step
    (at most ``max_step`` per ball) can overshoot; without force they then stay."""
    x0 = np.array([[0.0, 0.0, 0.0], [1.2, 0.0, 0.0]])
    r = np.array([1.0, 0.5])
    run = fire(x0, _pair_forces(r), lambda _, w: "apart" if w <= 0.0 else None,
               max_steps=10000, params=dataclasses.replace(PACKING, max_step=max_step))
    assert run.reason == "apart"
    d = run.x[1] - run.x[0]
    assert 1.5 <= d[0] <= 1.5 + 2 * max_step
    assert d[1:].tolist() == [0.0, 0.0]
    assert run.x.mean(axis=0) == pytest.approx(x0.mean(axis=0), abs=1e-12)  # no net force


@pytest.mark.parametrize("params", [PACKING, SOIL])
def test_harmonic_chain_between_walls(params):
    """Six balls (r = 0.5) between walls at 0 and 5.4: at the minimum every contact, ball-ball
    and ball-wall, overlaps by the same delta = (6 * 1.0 - 5.4) / 7."""
    n, L, rad = 6, 5.4, 0.5
    r = np.full(n, rad)
    pair_force = _pair_forces(r)

    def force(x):
        F, _ = pair_force(x)
        F[:, 0] += np.maximum(rad - x[:, 0], 0.0) - np.maximum(x[:, 0] + rad - L, 0.0)
        return F, float(np.abs(F).max())

    x0 = np.zeros((n, 3))
    x0[:, 0] = np.linspace(0.3, 5.0, n) + [0.0, 0.2, -0.1, 0.15, 0.0, 0.1]
    run = fire(x0, force, lambda _, fmax: "done" if fmax < 1e-12 else None, max_steps=20000,
               params=params)
    assert run.reason == "done"
    delta = (n * 2 * rad - L) / (n + 1)
    expect = rad - delta + np.arange(n) * (2 * rad - delta)
    assert run.x[:, 0] == pytest.approx(expect, abs=1e-10)
    assert expect[-1] + rad - L == pytest.approx(delta)


def test_step_limit_and_info():
    calls = []

    def force(x):
        calls.append(x.copy())
        return -x, len(calls)

    run = fire(np.ones((1, 3)), force, lambda *_: None, max_steps=3)
    assert run.reason is None and run.steps == 3
    assert run.info == 3 and len(calls) == 3  # no evaluation after the last step
    assert fire(np.ones((1, 3)), force, lambda *_: None, max_steps=0).info is None
    run = fire(np.ones((1, 3)), force, lambda steps, _: "now" if steps == 2 else None,
               max_steps=10)
    assert (run.reason, run.steps) == ("now", 2)


# the first step sees F . v = 0 (uphill branch): dt halves, so the raw step is (dt0 / 2)^2 F
@pytest.mark.parametrize("params, length, moved", [
    (PACKING, 1.0, [[0.05, 0.0, 0.0], [0.0, 0.00005, 0.0]]),  # uniform: 0.0025 F x 0.05 / 2.5
    (PACKING, 2.0, [[0.1, 0.0, 0.0], [0.0, 0.0001, 0.0]]),    # cap in units of length
    (SOIL, 1.0, [[0.1, 0.0, 0.0], [0.0, 0.000625, 0.0]]),     # per ball: only the first is cut
])
def test_step_cap(params, length, moved):
    F = np.array([[1000.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    run = fire(np.zeros((2, 3)), lambda x: (F, None), lambda *_: None, max_steps=1,
               params=params, length=length)
    assert run.x == pytest.approx(np.array(moved), rel=1e-12)


def test_presets_are_frozen_constants():
    assert (PACKING.dt0, PACKING.dt_max, PACKING.alpha0, PACKING.max_step) == (0.1, 0.5, 0.1, 0.05)
    assert (SOIL.dt0, SOIL.dt_max, SOIL.max_step, SOIL.backtrack) == (0.05, 0.3, 0.1, 0.5)
    assert (PACKING.f_inc, PACKING.f_dec, PACKING.f_alpha, PACKING.n_min) == (1.1, 0.5, 0.99, 5)
    assert PACKING == FireParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        PACKING.dt0 = 1.0  # type: ignore[misc]
