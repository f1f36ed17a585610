"""touching_pairs: the radius-class search finds exactly the pairs a brute-force search finds."""
import numpy as np
import pytest

from srmyade.pack.pairs import radius_classes, touching_pairs, touching_pairs_between
from srmyade.pack.relax import overlap_stats
from srmyade.pack.soil import lens_volume, union_porosity


def _brute(pos, r, gap=0.0):
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    i, j = np.nonzero(np.triu(d < r[:, None] + r[None, :] + gap, k=1))
    return i, j, d[i, j]


def _mixture(n=1500, seed=3):
    """Balls of 0.2-5 (a 25x range, like the paper's block balls beside its soil) in a cube."""
    rng = np.random.default_rng(seed)
    r = np.exp(rng.uniform(np.log(0.2), np.log(5.0), n))
    return rng.uniform(0, 60.0, (n, 3)), r


@pytest.mark.parametrize("gap", [0.0, 0.3])
def test_touching_pairs_equal_brute_force(gap):
    pos, r = _mixture()
    i, j, d = touching_pairs(pos, r, gap=gap)
    bi, bj, bd = _brute(pos, r, gap)
    assert len(bi) > 500  # the set really has contacts across the radius classes
    assert np.array_equal(i, bi) and np.array_equal(j, bj)
    assert np.allclose(d, bd, rtol=0, atol=1e-12)
    cls = radius_classes(r)
    assert np.any(cls[i] != cls[j])  # pairs across classes are among them


def test_radius_classes_span_a_factor_two():
    r = np.array([5.0, 2.6, 2.5, 1.3, 1.25, 0.2])
    assert radius_classes(r).tolist() == [0, 0, 1, 1, 2, 4]
    with pytest.raises(ValueError):
        radius_classes(np.array([1.0, 0.0]))


def test_union_porosity_and_overlap_stats_unchanged_by_the_search():
    pos, r = _mixture(800, seed=5)
    bi, bj, bd = _brute(pos, r)
    v_box = 60.0 ** 3
    want = 1 - (4 / 3 * np.pi * np.sum(r ** 3) - lens_volume(r[bi], r[bj], bd).sum()) / v_box
    assert union_porosity(pos, r, v_box) == pytest.approx(want, rel=1e-12)
    owner = np.where(r > 2.0, -1, np.arange(len(r)) % 7)  # large balls soil, the rest 7 blocks
    st = overlap_stats(pos, r, owner, diameter=1e3, height=1e3, floor_z=-500.0)
    ratio = (r[bi] + r[bj] - bd) / np.minimum(r[bi], r[bj])
    soil_soil = (owner[bi] < 0) & (owner[bj] < 0)
    assert st["soil_soil"]["n_overlapping"] == int(np.count_nonzero(soil_soil & (ratio > 0)))
    assert st["soil_soil"]["max"] == pytest.approx(ratio[soil_soil].max())


@pytest.mark.parametrize("gap", [0.0, 0.5])
def test_touching_pairs_between_equal_brute_force(gap):
    pos, r = _mixture(1200, seed=8)
    a = r > 1.5  # "soil": the large balls; "blocks": the small ones
    pa, ra, pb, rb = pos[a], r[a], pos[~a], r[~a]
    i, j, d = touching_pairs_between(pa, ra, pb, rb, gap=gap)
    dd = np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2)
    bi, bj = np.nonzero(dd < ra[:, None] + rb[None, :] + gap)
    assert len(bi) > 200
    assert np.array_equal(i, bi) and np.array_equal(j, bj)
    assert np.allclose(d, dd[bi, bj], rtol=0, atol=1e-12)
    e = touching_pairs_between(pa[:0], ra[:0], pb, rb)
    assert all(len(x) == 0 for x in e)


def test_exactly_touching_equal_balls_are_not_pairs_until_a_gap():
    g = np.arange(5.0)
    pos = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T  # spacing 1 = 2 r
    r = np.full(len(pos), 0.5)
    assert len(touching_pairs(pos, r)[0]) == 0  # d == r_i + r_j: touching, not overlapping
    i, j, d = touching_pairs(pos, r, gap=1e-9)
    assert len(i) == 3 * 4 * 25 and np.allclose(d, 1.0)  # the lattice's nearest neighbours
