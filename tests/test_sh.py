"""SH core: convention, evaluation, fit, reconstruction, volume, star-shape detection."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.special import sph_harm_y

from srmyade.errors import InputError
from srmyade.sh import (
    contains,
    evaluate_radius,
    fit_mesh,
    make_real_symmetric,
    reconstruct_mesh,
    series_volume,
    symmetry_error,
    truncate,
)


def random_shape(degree: int, seed: int, mean_radius: float = 10.0, rough: float = 0.15) -> np.ndarray:
    """Real-radius coefficients from a power-law spectrum (pyshtools), a_0^0 = 2 sqrt(pi) r."""
    import pyshtools

    power = np.zeros(degree + 1)
    power[1:] = (np.arange(1, degree + 1) + 1.0) ** -3.0
    real = pyshtools.SHCoeffs.from_random(power, lmax=degree, kind="real", normalization="ortho",
                                          csphase=-1, seed=seed)
    c = real.convert(kind="complex").to_array()
    c *= rough * mean_radius * 2 * np.sqrt(np.pi) / np.sqrt(np.sum(np.abs(c) ** 2))
    c[0, 0, 0] = 2 * np.sqrt(np.pi) * mean_radius
    return make_real_symmetric(c)


def test_evaluate_matches_scipy_sph_harm_y():
    c = random_shape(12, seed=1)
    rng = np.random.default_rng(0)
    th, ph = rng.uniform(0, np.pi, 300), rng.uniform(0, 2 * np.pi, 300)
    ref = np.zeros(300, complex)
    for n in range(13):
        for m in range(-n, n + 1):
            ref += (c[0, n, m] if m >= 0 else c[1, n, -m]) * sph_harm_y(n, m, th, ph)
    assert np.max(np.abs(ref.imag)) < 1e-12
    assert np.max(np.abs(evaluate_radius(c, th, ph) - ref.real)) < 1e-11
    assert symmetry_error(c) < 1e-14


def test_evaluate_broadcasts_and_rejects_nan():
    c = random_shape(4, seed=2)
    r = evaluate_radius(c, np.full((3, 1), 0.4), np.linspace(0, 6, 5)[None, :])
    assert r.shape == (3, 5)
    assert np.allclose(r[0], r[2])
    with pytest.raises(InputError):
        evaluate_radius(c, np.nan, 0.0)
    with pytest.raises(InputError):
        evaluate_radius(np.zeros((3, 3)), 0.1, 0.1)


def test_round_trip_coefficients_and_volume():
    c = random_shape(15, seed=7)
    c25 = truncate(c, 25)
    mesh = reconstruct_mesh(c25, lmax_grid=100)          # fine mesh: rays hit triangle interiors
    fit = fit_mesh(mesh, 25, centre=np.zeros(3), grid_lmax=64)
    assert fit.star_fraction == 1.0
    rel = np.linalg.norm(fit.coeffs - c25) / np.linalg.norm(c25)
    assert rel < 1e-3
    assert abs(series_volume(fit.coeffs) / series_volume(c25) - 1) < 5e-3
    assert abs(mesh.volume / series_volume(c25) - 1) < 5e-3


def test_sphere_has_only_a00():
    r0 = 7.5
    mesh = trimesh.creation.icosphere(subdivisions=6, radius=r0)
    fit = fit_mesh(mesh, 10)
    a00 = fit.coeffs[0, 0, 0]
    assert abs(a00.real / (2 * np.sqrt(np.pi) * r0) - 1) < 1e-3   # polyhedral sphere: r in [0.9998 r0, r0]
    rest = np.abs(fit.coeffs).copy()
    rest[0, 0, 0] = 0
    assert rest.max() < 1e-3 * abs(a00)
    assert np.allclose(fit.centre, 0, atol=1e-9)


def test_ellipsoid_volume_and_axes_at_degree_25():
    from srmyade.morphology import principal_axes

    a, b, c = 30.0, 20.0, 12.0
    mesh = trimesh.creation.icosphere(subdivisions=6)
    mesh.apply_scale([a, b, c])
    mesh.apply_translation([5.0, -3.0, 2.0])
    rec = reconstruct_mesh(fit_mesh(mesh, 25).coeffs)
    assert rec.is_watertight and rec.is_winding_consistent and rec.volume > 0
    assert abs(rec.volume / (4 / 3 * np.pi * a * b * c) - 1) < 5e-3
    _, axes, ext = principal_axes(rec)
    assert np.allclose(ext, [2 * a, 2 * b, 2 * c], rtol=1e-2)
    assert np.allclose(np.abs(axes), np.eye(3)[[0, 1, 2]], atol=1e-3)


def test_reconstruct_is_closed_and_cached_grid():
    from srmyade.sh import sphere_grid

    c = random_shape(8, seed=3)
    m1 = reconstruct_mesh(c, lmax_grid=20)
    m2 = reconstruct_mesh(2 * c, lmax_grid=20)
    assert m1.is_watertight and m1.is_winding_consistent and m1.volume > 0
    assert np.array_equal(m1.faces, m2.faces)
    assert abs(m2.volume / m1.volume - 8) < 1e-9
    n = 2 * 20 + 2
    dirs, faces = sphere_grid(20)
    assert len(dirs) == 2 + 2 * n * (n - 1) and len(faces) == 4 * n * (n - 1)
    # every vertex lies on the SH surface
    from srmyade.sh.evaluate import cartesian_to_spherical

    rho, th, ph = cartesian_to_spherical(m1.vertices)
    assert np.allclose(rho, evaluate_radius(c, th, ph), rtol=1e-10)


def test_reconstruct_rejects_negative_radius():
    c = np.zeros((2, 3, 3), complex)
    c[0, 0, 0] = 1.0
    c[0, 2, 0] = 5.0
    with pytest.raises(InputError, match="non-positive radius"):
        reconstruct_mesh(c)


def test_contains_matches_radius():
    c = random_shape(10, seed=4)
    rng = np.random.default_rng(5)
    d = rng.normal(size=(5000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    from srmyade.sh.evaluate import cartesian_to_spherical

    _, th, ph = cartesian_to_spherical(d)
    r = evaluate_radius(c, th, ph)
    f = rng.uniform(0.5, 1.5, 5000)
    f[:10] = [0.999, 1.001] * 5
    inside = contains(c, d * (r * f)[:, None])
    assert np.array_equal(inside, f <= 1)
    assert contains(c, np.zeros((1, 3)))[0]
    # the volume fraction of a bounding box agrees with the series volume (Monte Carlo, 3 sigma)
    box = 2.2 * 10
    pts = rng.uniform(-box, box, size=(40000, 3))
    frac = contains(c, pts).mean()
    vol = frac * (2 * box) ** 3
    sigma = np.sqrt(frac * (1 - frac) / len(pts)) * (2 * box) ** 3
    assert abs(vol - series_volume(c)) < 3 * sigma


def test_c_shape_is_reported_not_star_shaped():
    from skimage.measure import marching_cubes

    vol = np.zeros((44, 34, 24), bool)
    vol[2:42, 2:32, 2:22] = True          # 40 x 30 x 20 voxel block
    vol[22:42, 12:22, :] = False          # notch from the +x side: a C (bar 20 thick)
    verts, faces, _, _ = marching_cubes(vol.astype(float), 0.5)
    mesh = trimesh.Trimesh(verts, faces)
    assert mesh.is_watertight
    fit = fit_mesh(mesh, 12)
    assert 0.01 < fit.non_star_fraction < 0.5
    star = trimesh.creation.icosphere(4)
    assert fit_mesh(star, 6).star_fraction == 1.0


def test_fit_rejects_centre_outside_and_open_mesh():
    mesh = trimesh.creation.icosphere(3, radius=2.0)
    with pytest.raises(InputError, match="outside|miss"):
        fit_mesh(mesh, 4, centre=[5.0, 0, 0])
    ring = trimesh.creation.annulus(r_min=2.0, r_max=3.0, height=1.0)
    with pytest.raises(InputError, match="outside"):
        fit_mesh(ring, 4)
    with pytest.raises(InputError):
        fit_mesh(mesh, 10, grid_lmax=5)
