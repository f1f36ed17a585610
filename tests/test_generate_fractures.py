"""Fracture laws (Eqs. 7-11, 18-19): exact sampling, bands, counts, placement."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, stats

from srmyade.config import load_config
from srmyade.generate.distributions import amplitude_gaussian_law
from srmyade.generate.fractures import (
    PlacementError,
    cuboid_probe_points,
    fracture_count,
    fracture_rotation,
    orientation_axes,
    place_fractures,
    sample_fracture_sizes,
    sample_orientations,
)

ALPHA = 0.01
N = 4000


@pytest.fixture(scope="module")
def fcfg():
    return load_config("paper").fractures


def _law(g):
    return amplitude_gaussian_law(g.y0, g.A, g.mu, g.sigma, g.lo, g.hi)


@pytest.mark.parametrize("name", ["lfa", "theta", "gamma"])
def test_density_normalised_and_cdf_consistent(fcfg, name):
    law = _law(getattr(fcfg, name))
    area, _ = integrate.quad(law.pdf, law.lo, law.hi, points=[law.mu], limit=200)
    assert area == pytest.approx(1.0, abs=1e-8)
    x = np.linspace(law.lo, law.hi, 7)[1:-1]
    num = [integrate.quad(law.pdf, law.lo, xi, limit=200)[0] for xi in x]
    np.testing.assert_allclose(law.cdf(x), num, atol=1e-8)
    q = np.linspace(0, 1, 101)
    np.testing.assert_allclose(law.cdf(law.ppf(q)), q, atol=1e-10)


def test_theta_density_positive_with_sqrt2pi_sigma_and_negative_as_printed(fcfg):
    g = fcfg.theta
    law = _law(g)
    xs = np.linspace(0, 180, 18001)
    assert law.frequency(xs).min() == pytest.approx(26.8 - 1441.5 / (np.sqrt(2 * np.pi) * 22.7), rel=1e-6)
    assert law.frequency(xs).min() > 0
    # the printed sqrt(2 pi sigma) reading is not a density: our constructor refuses it
    with pytest.raises(ValueError, match="not a density"):
        amplitude_gaussian_law(g.y0, g.A * np.sqrt(g.sigma), g.mu, g.sigma, g.lo, g.hi)


def test_orientations_follow_eqs_10_11_ks(fcfg):
    th = sample_orientations(N, fcfg, np.random.default_rng(1))
    assert th.shape == (N, 2)
    for col, name in ((0, "theta"), (1, "gamma")):
        law = _law(getattr(fcfg, name))
        assert stats.kstest(th[:, col], law.cdf).pvalue > ALPHA
        # and the test has power: the untruncated Gaussian of the same mu, sigma is rejected
        assert stats.kstest(th[:, col], stats.norm(law.mu, law.sigma).cdf).pvalue < ALPHA


def test_sizes_follow_eq7_and_obey_eqs_8_9(fcfg):
    s, st = sample_fracture_sizes(N, fcfg, np.random.default_rng(2))
    a, b, c = s.T
    law = _law(fcfg.lfa)
    assert stats.kstest(a, law.cdf).pvalue > ALPHA
    assert stats.kstest(a, stats.uniform(2, 14).cdf).pvalue < ALPHA
    assert st["redrawn"] == 0
    assert np.all((a >= 2) & (a <= 16))
    assert np.all((b >= 1.5) & (b <= 12) & (b >= 0.74 * a - 4.88) & (b <= 0.66 * a + 2.98))
    assert np.all((c >= 0.7) & (c <= 8) & (c >= 0.19 * a - 0.44) & (c <= 0.56 * a + 0.74))
    assert np.all((c <= b) & (b <= a))
    # l_fb given l_fa is uniform on its admissible interval (= the paper's rejection law)
    lo = np.maximum(1.5, 0.74 * a - 4.88)
    hi = np.minimum.reduce([np.full_like(a, 12.0), 0.66 * a + 2.98, a])
    u = (b - lo) / (hi - lo)
    assert stats.kstest(u, "uniform").pvalue > ALPHA


def test_eq18_counts():
    v = np.array([0.0, 4999.0, 5000.0, 32000.0, 115848.0, 250000.0])
    np.testing.assert_array_equal(fracture_count(v, 1e-4), [0, 0, 1, 3, 12, 25])
    with pytest.raises(ValueError):
        fracture_count([-1.0], 1e-4)


def test_orientation_axes_roundtrip_angles():
    rng = np.random.default_rng(3)
    th, ga = rng.uniform(0, 180, 500), rng.uniform(0, 180, 500)
    u = orientation_axes(th, ga)
    from srmyade.morphology import fracture_orientation
    back = np.array([fracture_orientation(np.array([[0, 0, 1.0], [0, 1.0, 0], [1.0, 0, 0]]), v) for v in u])
    np.testing.assert_allclose(back, np.column_stack([th, ga]), atol=1e-7)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0)
    np.testing.assert_allclose(np.degrees(np.arccos(u[:, 2])), th, atol=1e-9)
    proj = u[:, :2] / np.linalg.norm(u[:, :2], axis=1, keepdims=True)
    np.testing.assert_allclose(np.degrees(np.arccos(np.clip(proj[:, 1], -1, 1))), ga, atol=1e-7)
    R = fracture_rotation(u, rng.uniform(0, 2 * np.pi, 500))
    np.testing.assert_allclose(np.einsum("nji,njk->nik", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0)
    np.testing.assert_allclose(R[:, :, 0], u, atol=1e-12)


def test_place_fractures_inside_sphere_and_uniform():
    rng = np.random.default_rng(4)
    radius = 1.0
    inside = lambda p: np.einsum("ij,ij->i", p, p) < radius ** 2  # noqa: E731
    n = 2000
    half = np.tile([0.2, 0.1, 0.05], (n, 1))
    R = fracture_rotation(orientation_axes(rng.uniform(0, 180, n), rng.uniform(0, 180, n)),
                          rng.uniform(0, 2 * np.pi, n))
    c, tries = place_fractures(half, R, inside, (-np.ones(3), np.ones(3)), rng)
    corners = cuboid_probe_points(c, half, R)
    assert np.all(np.linalg.norm(corners, axis=2) < radius)
    assert tries.min() >= 1
    # a centre is uniform in the ball of admissible centres: |c| <= 1 - max corner distance
    rmax = 1.0 - np.linalg.norm([0.2, 0.1, 0.05])  # admissible for every orientation
    r = np.linalg.norm(c, axis=1)
    inner = r[r <= rmax]
    assert stats.kstest((inner / rmax) ** 3, "uniform").pvalue > ALPHA


def test_place_fractures_impossible_stops():
    inside = lambda p: np.einsum("ij,ij->i", p, p) < 1.0  # noqa: E731
    with pytest.raises(PlacementError, match="no position"):
        place_fractures(np.array([[1.5, 0.1, 0.1]]), np.eye(3)[None], inside,
                        (-np.ones(3), np.ones(3)), np.random.default_rng(0), max_tries=50)
