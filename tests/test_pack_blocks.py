"""Block ball models: analytic shapes, voids, bonds, clumps, template (srmyade.pack)."""
from __future__ import annotations

import numpy as np
import pytest

from srmyade.config import load_config
from srmyade.generate.io import GeneratedSet
from srmyade.pack import (
    RadialShape,
    block_balls,
    bond_components,
    build_block_models,
    clump_mass_properties,
    ellipsoid_shape,
    lens_volume,
    max_overlap_ratio,
    segments_cross_voids,
    shape_volume,
    sphere_directions,
    sphere_shape,
    template_packing,
)

D = 0.06  # 60 mm block, metres
BB = load_config("paper").block_balls  # the default resolution: r_max = D/20
RHO = BB.rmin_over_rmax
R_MAX = BB.rmax_over_D * D


@pytest.fixture(scope="module")
def sphere_model():
    R = D / 2
    return block_balls(sphere_shape(R), -np.full(3, R), np.full(3, R), r_max=R_MAX,
                       r_min=RHO * R_MAX, porosity=BB.porosity, seed=3,
                       volume=4 / 3 * np.pi * R ** 3, surface_tol=0.01 * D)


@pytest.fixture(scope="module")
def ellipsoid_model():
    a, b, c = 0.6 * D, 0.45 * D, 0.3 * D
    return block_balls(ellipsoid_shape(a, b, c), -np.array([a, b, c]), np.array([a, b, c]),
                       r_max=R_MAX, r_min=RHO * R_MAX, porosity=BB.porosity, seed=4,
                       surface_tol=0.01 * D), (a, b, c)


def test_template_is_dense_and_nearly_overlap_free():
    t = template_packing(RHO)
    assert 0.62 < t.solid_fraction < 0.67
    assert t.max_overlap <= 0.0051
    assert t.radius.min() >= RHO * t.radius.max() * 0.999


def test_sphere_block_fill(sphere_model):
    m = sphere_model
    R = D / 2
    # every ball inside the surface within 1 % of D (exact for a sphere)
    assert np.max(np.linalg.norm(m.pos, axis=1) + m.radius) <= R + 0.01 * D + 1e-12
    # solid fraction 0.65 +- 0.03 (porosity 0.35, Section 3.3)
    sf = m.radius.__pow__(3).sum() * 4 / 3 * np.pi / (4 / 3 * np.pi * R ** 3)
    assert sf == pytest.approx(m.stats["solid_fraction"])
    assert 0.62 <= sf <= 0.68
    assert max_overlap_ratio(m.pos, m.radius) <= 0.01 + 1e-9
    assert m.radius.min() >= RHO * R_MAX * 0.999 and m.radius.max() <= R_MAX * (1 + 1e-9)
    surf = sphere_directions(400) * R
    assert np.max(_surface_coverage(m.pos, m.radius, surf)) <= 2 * R_MAX


def _surface_coverage(pos, radius, surf):
    d = np.linalg.norm(surf[:, None, :] - pos[None, :, :], axis=2) - radius[None, :]
    return d.min(axis=1)


def test_ellipsoid_inside_and_covered(ellipsoid_model):
    m, (a, b, c) = ellipsoid_model
    tol = 0.01 * D
    u = sphere_directions(200)
    pts = (m.pos[:, None, :] + (m.radius - tol)[:, None, None] * u[None]).reshape(-1, 3)
    assert np.all((pts ** 2) @ (1 / np.array([a, b, c]) ** 2) <= 1 + 1e-9)
    vol = 4 / 3 * np.pi * a * b * c
    assert m.volume == pytest.approx(vol, rel=0.02)  # grid-counted volume
    sf = 4 / 3 * np.pi * np.sum(m.radius ** 3) / vol  # against the exact volume
    assert 0.62 <= sf <= 0.68
    surf = sphere_directions(400) * np.array([a, b, c])  # points on the ellipsoid
    assert np.max(_surface_coverage(m.pos, m.radius, surf)) <= 2 * R_MAX
    assert max_overlap_ratio(m.pos, m.radius) <= 0.01 + 1e-9


@pytest.fixture(scope="module")
def sh_model():
    """A generated-style SH block (first builtin library shape, unit volume, scaled so that its
    intermediate extent is 60 mm) through the build's own path and the default config."""
    from srmyade.sh import load_library, normalise

    unit, _, _ = normalise(load_library("builtin:vcctl").coeffs[0])
    probe = RadialShape.from_sh(unit, 1.0)
    u = sphere_directions(4000)
    th, ph = np.arccos(u[:, 2]), np.arctan2(u[:, 1], u[:, 0])
    pts = u * probe.radius(th, ph)[:, None]
    scale = D / np.ptp(pts[:, 1])  # normalised frame: long z, intermediate y, short x
    shape = RadialShape.from_sh(unit, scale)
    b = shape.r_max * 1.02
    vol = shape_volume(shape.contains, -np.full(3, b), np.full(3, b), n=128)
    gs = GeneratedSet(block_coeffs=unit[None], block_scale=np.array([scale]),
                      block_D_mm=np.array([D * 1e3]), block_volume_mm3=np.array([vol * 1e9]),
                      block_class=np.zeros(1, int), frac_block=np.zeros(0, int),
                      frac_center=np.zeros((0, 3)), frac_half_extents=np.zeros((0, 3)),
                      frac_rotation=np.zeros((0, 3, 3)), frac_theta_deg=np.zeros(0),
                      frac_gamma_deg=np.zeros(0), degree=unit.shape[-1] - 1)
    m = build_block_models(gs, BB, seed=7, jobs=1).models[0]
    return m, shape, vol, pts * scale


def test_sh_block_fill(sh_model):
    m, shape, vol, surf = sh_model
    assert m.volume == pytest.approx(vol)
    sf = 4 / 3 * np.pi * np.sum(m.radius ** 3) / vol
    assert 0.62 <= sf <= 0.68
    tol = 0.01 * D
    u = sphere_directions(200)
    probes = (m.pos[:, None, :] + (m.radius - tol)[:, None, None] * u[None]).reshape(-1, 3)
    assert np.all(shape.contains(probes))
    assert np.max(_surface_coverage(m.pos, m.radius, surf[::4])) <= 2 * R_MAX
    assert max_overlap_ratio(m.pos, m.radius) <= 0.01 + 1e-9


def test_intact_bond_graph_connected(sphere_model, ellipsoid_model, sh_model):
    for m in (sphere_model, ellipsoid_model[0], sh_model[0]):
        n, _ = bond_components(m.n, m.bonds_intact)
        assert n == 1
        assert m.stats["coordination_intact"] > 3.0
        i, j = m.bonds_intact.T
        gap = np.linalg.norm(m.pos[i] - m.pos[j], axis=1) - m.radius[i] - m.radius[j]
        # every bond is a near contact (or one of the few rattler links, < r_max)
        assert np.mean(gap < 0.05 * np.minimum(m.radius[i], m.radius[j])) > 0.95
        assert gap.max() < D / 20


def test_fracture_void_and_bonds():
    R = D / 2
    rot = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0]
    frac = (np.array([0.003, -0.002, 0.001]), np.array([0.012, 0.008, 0.0015]), rot)
    m = block_balls(sphere_shape(R), -np.full(3, R), np.full(3, R), r_max=R_MAX, r_min=RHO * R_MAX,
                    seed=5, volume=4 / 3 * np.pi * R ** 3, surface_tol=0.01 * D, fractures=[frac])
    c, h, Q = frac
    # independent check: dense points on every kept ball's surface and inside it stay out of the box
    u = sphere_directions(300)
    kept = ~m.in_void
    for s in (1.0, 0.5):
        pts = (m.pos[kept, None, :] + s * m.radius[kept, None, None] * u[None]).reshape(-1, 3)
        q = (pts - c) @ Q
        assert not np.any(np.all(np.abs(q) < h, axis=1))
    assert m.in_void.sum() > 0
    assert not np.any(m.in_void[m.bonds.ravel()])
    # no fractured bond crosses the void (points along each bond)
    a, b = m.pos[m.bonds[:, 0]], m.pos[m.bonds[:, 1]]
    for t in np.linspace(0, 1, 41):
        q = (a + t * (b - a) - c) @ Q
        assert not np.any(np.all(np.abs(q) < h, axis=1))
    # intact bonds do cross there: removing the fracture restores them
    ai, bi = m.pos[m.bonds_intact[:, 0]], m.pos[m.bonds_intact[:, 1]]
    assert np.count_nonzero(segments_cross_voids(ai, bi, [frac])) > 5
    assert len(m.bonds_intact) > len(m.bonds)


def test_segments_cross_voids_simple():
    box = (np.zeros(3), np.array([1.0, 1.0, 0.1]), np.eye(3))
    a = np.array([[0, 0, -1.0], [2, 0, -1.0], [0, 0, 0.5]])
    b = np.array([[0, 0, 1.0], [2, 0, 1.0], [0, 0, 0.2]])
    assert segments_cross_voids(a, b, [box]).tolist() == [True, False, False]


def test_clump_mass_properties_parallel_axis():
    rho, r, a = 2500.0, 0.01, 0.03
    m, c, I = clump_mass_properties([[a, 0, 0], [-a, 0, 0]], [r, r], rho)
    mb = rho * 4 / 3 * np.pi * r ** 3
    assert m == pytest.approx(2 * mb, rel=1e-3)
    assert np.allclose(c, 0, atol=1e-15)
    assert I[0, 0] == pytest.approx(2 * 0.4 * mb * r ** 2, rel=1e-3)
    assert I[1, 1] == pytest.approx(2 * (0.4 * mb * r ** 2 + mb * a ** 2), rel=1e-3)
    assert I[2, 2] == pytest.approx(I[1, 1], rel=1e-3)


def test_clump_of_block_matches_sum(sphere_model):
    m = sphere_model
    mass, c, I = clump_mass_properties(m.pos, m.radius, 2500.0)
    mi = 2500.0 * 4 / 3 * np.pi * m.radius ** 3
    Itr = np.sum(0.4 * mi * m.radius ** 2 * 3 + 2 * mi * np.sum((m.pos - c) ** 2, axis=1))
    assert np.trace(I) == pytest.approx(Itr, rel=1e-3)  # trace = sum of 3 axis moments
    assert mass == pytest.approx(mi.sum(), rel=1e-3)


def test_lens_volume_against_monte_carlo():
    rng = np.random.default_rng(1)
    r1, r2, d = 1.0, 0.7, 1.2
    p = rng.uniform(-1, 1, (400000, 3)) * np.array([1.0, 1.0, 1.0])
    inside = (np.sum(p ** 2, 1) <= r1 ** 2) & (np.sum((p - [d, 0, 0]) ** 2, 1) <= r2 ** 2)
    mc = inside.mean() * 8.0
    assert float(lens_volume(r1, r2, d)) == pytest.approx(mc, rel=0.03)
    assert float(lens_volume(1.0, 0.2, 0.5)) == pytest.approx(4 / 3 * np.pi * 0.008)
    assert float(lens_volume(1.0, 1.0, 2.5)) == 0.0
