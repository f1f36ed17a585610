"""Morphology descriptors against analytic ground truth (issue 4)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from srmyade.errors import InputError
from srmyade.morphology import (
    check_mesh,
    describe_fracture,
    describe_mesh,
    form_class,
    fracture_axis,
    fracture_frequency,
    fracture_orientation,
    inscribed_radius,
    principal_axes,
    roundness,
    sphericity,
)


# ---------------------------------------------------------------- shapes
def superellipsoid(p: float, axes=(10.0, 10.0, 10.0), subdivisions: int = 4) -> trimesh.Trimesh:
    """|x/a|^p + |y/b|^p + |z/c|^p = 1 by radial projection of an icosphere."""
    m = trimesh.creation.icosphere(subdivisions, 1.0)
    v = m.vertices
    s = (np.abs(v) ** p).sum(axis=1) ** (1.0 / p)
    return trimesh.Trimesh(v / s[:, None] * np.asarray(axes), m.faces, process=False)


def ellipsoid(a, b, c, subdivisions: int = 5) -> trimesh.Trimesh:
    return superellipsoid(2.0, (a, b, c), subdivisions)


def ellipsoid_area(a, b, c, n: int = 120) -> float:
    """Numerical surface integral of the ellipsoid (Gauss–Legendre in θ, periodic in φ)."""
    x, w = np.polynomial.legendre.leggauss(n)
    th = 0.5 * math.pi * (x + 1)
    wt = 0.5 * math.pi * w
    ph = np.linspace(0, 2 * math.pi, 2 * n, endpoint=False)
    T, P = np.meshgrid(th, ph, indexing="ij")
    st, ct, sp, cp = np.sin(T), np.cos(T), np.sin(P), np.cos(P)
    # |r_θ × r_φ| for r = (a sθ cφ, b sθ sφ, c cθ)
    nx, ny, nz = b * c * st * st * cp, a * c * st * st * sp, a * b * st * ct
    integrand = np.sqrt(nx ** 2 + ny ** 2 + nz ** 2)
    return float(np.sum(integrand * wt[:, None]) * (2 * math.pi / (2 * n)))


def random_pose(mesh: trimesh.Trimesh, seed: int) -> trimesh.Trimesh:
    rng = np.random.default_rng(seed)
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=seed).as_matrix()
    T[:3, 3] = rng.uniform(-50, 50, 3)
    out = mesh.copy()
    out.apply_transform(T)
    return out


@pytest.fixture(scope="module")
def sphere():
    return trimesh.creation.icosphere(5, radius=10.0)


# ---------------------------------------------------------------- sphere
def test_sphere_descriptors(sphere):
    d = describe_mesh(sphere)
    assert d["sphericity"] == pytest.approx(1.0, abs=0.01)
    assert d["roundness"] == pytest.approx(1.0, abs=0.05)
    assert d["EI"] == pytest.approx(1.0, abs=0.02)
    assert d["FI"] == pytest.approx(1.0, abs=0.02)
    assert d["D_mm"] == pytest.approx(20.0, rel=0.01)
    assert d["r_ins_mm"] == pytest.approx(10.0, rel=0.005)
    assert d["form"] == "spheroid"
    assert all(math.isfinite(v) for v in d.values() if isinstance(v, float))


# ---------------------------------------------------------------- ellipsoids
@pytest.mark.parametrize("abc, form", [((10.0, 9.0, 8.0), "spheroid"), ((10.0, 9.0, 4.0), "oblate"),
                                       ((10.0, 5.0, 4.0), "prolate"), ((12.0, 6.0, 2.5), "blade")])
def test_ellipsoid_dimensions_volume_surface(abc, form):
    a, b, c = abc
    mesh = random_pose(ellipsoid(a, b, c, subdivisions=4), seed=int(10 * a + b))
    d = describe_mesh(mesh, roundness=False, inscribed=True)
    assert d["la_mm"] == pytest.approx(2 * a, rel=0.01)
    assert d["lb_mm"] == pytest.approx(2 * b, rel=0.01)
    assert d["lc_mm"] == pytest.approx(2 * c, rel=0.01)
    v_true = 4.0 / 3.0 * math.pi * a * b * c
    s_true = ellipsoid_area(a, b, c)
    assert d["volume_mm3"] == pytest.approx(v_true, rel=0.005)
    assert d["surface_mm2"] == pytest.approx(s_true, rel=0.01)
    assert d["sphericity"] == pytest.approx(sphericity(v_true, s_true), rel=0.01)
    assert d["form"] == form
    assert d["r_ins_mm"] == pytest.approx(c, rel=0.01)   # inscribed sphere of an ellipsoid: short semi-axis
    assert d["roundness"] is None
    fast = describe_mesh(mesh, roundness=False)               # the cheap path skips r_ins
    assert fast["r_ins_mm"] is None and fast["sphericity"] == d["sphericity"]


def test_ellipsoid_area_integral_reference():
    # the reference integral itself: sphere and Knud Thomsen-free check on a prolate spheroid
    assert ellipsoid_area(3, 3, 3) == pytest.approx(4 * math.pi * 9, rel=1e-9)
    a, c = 2.0, 5.0
    e = math.sqrt(1 - a * a / (c * c))
    assert ellipsoid_area(a, a, c) == pytest.approx(2 * math.pi * a * a * (1 + c / (a * e) * math.asin(e)),
                                                    rel=1e-9)


def test_principal_axes_recover_frame_and_are_right_handed():
    R = Rotation.from_euler("zyx", [30, 20, 10], degrees=True).as_matrix()
    mesh = ellipsoid(12.0, 8.0, 5.0, subdivisions=4)
    mesh.apply_transform(np.vstack([np.column_stack([R, [1.0, 2.0, 3.0]]), [0, 0, 0, 1]]))
    centroid, axes, ext = principal_axes(mesh)
    np.testing.assert_allclose(centroid, [1, 2, 3], atol=1e-6)
    for k in range(3):   # long, intermediate, short = world x, y, z columns of R (up to sign)
        assert abs(axes[k] @ R[:, k]) > 0.9999
    np.testing.assert_allclose(axes @ axes.T, np.eye(3), atol=1e-9)
    assert np.linalg.det(axes[::-1]) == pytest.approx(1.0)   # (short, inter, long) right-handed
    np.testing.assert_allclose(ext, [24, 16, 10], rtol=0.01)


def test_principal_axes_do_not_depend_on_triangulation():
    mesh = ellipsoid(12.0, 8.0, 5.0, subdivisions=3)
    # refine only the faces with x > 0: a vertex PCA would shift the axes/centroid
    sel = np.flatnonzero(mesh.triangles_center[:, 0] > 0)
    v, f = trimesh.remesh.subdivide(mesh.vertices, mesh.faces, face_index=sel)
    v, f = trimesh.remesh.subdivide(v, f, face_index=np.flatnonzero(v[f].mean(axis=1)[:, 0] > 0))
    fine = trimesh.Trimesh(v, f)
    assert len(fine.faces) > 4 * len(mesh.faces)
    c0, a0, e0 = principal_axes(mesh)
    c1, a1, e1 = principal_axes(fine)
    np.testing.assert_allclose(np.abs(np.sum(a0 * a1, axis=1)), 1.0, atol=1e-4)
    np.testing.assert_allclose(e0, e1, rtol=0.005)
    # the plain vertex covariance is biased by the refinement; ours is not
    assert abs(fine.vertices.mean(axis=0)[0]) > 0.5
    assert abs(c1[0]) < 1e-6


# ---------------------------------------------------------------- cube, superellipsoids
def test_cube_sphericity_and_inscribed_radius():
    a = 20.0
    cube = trimesh.creation.box((a, a, a))
    assert sphericity(cube.volume, cube.area) == pytest.approx(0.806, abs=0.01)
    assert sphericity(a ** 3, 6 * a * a) == pytest.approx((math.pi / 6) ** (1 / 3), rel=1e-12)
    assert inscribed_radius(cube) == pytest.approx(a / 2, rel=0.02)
    fine = random_pose(trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(cube.vertices, cube.faces, 2.0)), 3)
    d = describe_mesh(fine)
    assert d["sphericity"] == pytest.approx(0.806, abs=0.01)
    assert d["r_ins_mm"] == pytest.approx(a / 2, rel=0.02)


def test_inscribed_radius_of_non_convex_and_elongated_shapes():
    assert inscribed_radius(trimesh.creation.box((40, 10, 20))) == pytest.approx(5.0, rel=0.005)
    assert inscribed_radius(trimesh.creation.capsule(height=10, radius=2)) == pytest.approx(2.0, rel=0.005)
    # a torus-like annulus (not convex, centre outside): half its wall thickness and height
    ring = trimesh.creation.annulus(r_min=2.0, r_max=5.0, height=3.0, sections=128)
    assert inscribed_radius(ring) == pytest.approx(1.5, rel=0.01)


def test_roundness_falls_as_superellipsoid_sharpens():
    rs = [roundness(superellipsoid(p, (10.0, 8.0, 7.0))) for p in (2, 4, 8, 16)]
    assert all(r1 > r2 for r1, r2 in zip(rs, rs[1:])), rs
    assert rs[0] > 0.8 and rs[-1] < 0.4      # an ellipsoid's ends are corners: R < 1
    assert all(0 < r <= 1 for r in rs)


def test_roundness_neighbourhood_and_given_r_ins():
    m = superellipsoid(4, (10.0, 10.0, 10.0))
    r_ins = inscribed_radius(m)
    assert roundness(m, r_ins=r_ins) == pytest.approx(roundness(m), rel=1e-9)
    with pytest.raises(ValueError, match="neighbourhood"):
        roundness(m, neighbourhood=0.0)


# ---------------------------------------------------------------- invariance
def test_descriptors_invariant_under_pose_and_remeshing():
    axes = (12.0, 9.0, 5.0)
    ref = describe_mesh(superellipsoid(4, axes, subdivisions=5))
    moved = describe_mesh(random_pose(superellipsoid(4, axes, subdivisions=5), seed=7))
    coarse = describe_mesh(random_pose(superellipsoid(4, axes, subdivisions=4), seed=11))
    keys = ("la_mm", "lb_mm", "lc_mm", "volume_mm3", "surface_mm2", "sphericity", "roundness",
            "r_ins_mm", "EI", "FI")
    for other in (moved, coarse):
        for k in keys:
            assert other[k] == pytest.approx(ref[k], rel=0.01), k
        assert other["form"] == ref["form"]
    for k in keys:   # pure rigid motion: much tighter
        assert moved[k] == pytest.approx(ref[k], rel=1e-3), k


# ---------------------------------------------------------------- form class
def test_form_class_quadrants_and_checks():
    t = 2 / 3
    assert form_class(0.9, 0.9) == "spheroid"
    assert form_class(0.9, 0.5) == "oblate"
    assert form_class(0.5, 0.9) == "prolate"
    assert form_class(0.5, 0.5) == "blade"
    assert form_class(t, 0.9) == "prolate"          # exactly at the limit: not above it
    assert form_class(0.7, 0.7, threshold=0.75) == "blade"
    for bad in (float("nan"), 0.0, -0.1, 1.5):
        with pytest.raises(ValueError):
            form_class(bad, 0.8)
    with pytest.raises(ValueError):
        form_class(0.8, 0.8, threshold=1.0)


def test_sphericity_rejects_bad_input():
    assert sphericity(4 / 3 * math.pi, 4 * math.pi) == pytest.approx(1.0, rel=1e-12)
    for v, s in ((0.0, 1.0), (1.0, 0.0), (float("nan"), 1.0), (1.0, float("inf")), (-1.0, 1.0)):
        with pytest.raises(ValueError):
            sphericity(v, s)


# ---------------------------------------------------------------- fractures
def _box_along(long_axis, inter_hint, centre, dims):
    z = long_axis / np.linalg.norm(long_axis)
    y = inter_hint - (inter_hint @ z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([z, y, x])      # box x,y,z extents = dims (long, inter, short)
    T[:3, 3] = centre
    return trimesh.creation.box(extents=dims, transform=T)


@pytest.mark.parametrize("theta, gamma", [(20.0, 45.0), (135.0, 60.0), (90.0, 10.0), (60.0, 170.0),
                                          (160.0, 95.0)])
def test_fracture_angles_measured_back(theta, gamma):
    R = Rotation.from_euler("xyz", [25, -40, 70], degrees=True).as_matrix()
    true_axes = np.vstack([R[:, 2], R[:, 1], R[:, 0]])          # rows long=z, inter=y, short=x
    block = ellipsoid(6.0, 10.0, 20.0, subdivisions=4)          # semi-axes along x (short), y, z (long)
    block.apply_transform(np.vstack([np.column_stack([R, [5, -3, 2]]), [0, 0, 0, 1]]))
    f = fracture_axis(true_axes, theta, gamma)
    rng = np.random.default_rng(1)
    frac = _box_along(f, rng.normal(size=3), np.array([5, -3, 2]) + R @ [1, 2, -3], (8.0, 3.0, 1.0))
    d = describe_fracture(frac, true_axes)
    assert d["theta_deg"] == pytest.approx(theta, abs=2.0)
    assert d["gamma_deg"] == pytest.approx(gamma, abs=2.0)
    np.testing.assert_allclose([d["lfa_mm"], d["lfb_mm"], d["lfc_mm"]], [8, 3, 1], rtol=0.01)
    assert d["volume_mm3"] == pytest.approx(24.0, rel=1e-9)
    # with the block's own measured axes (signs from principal_axes) the angles are consistent
    _, meas, _ = principal_axes(block)
    assert np.all(np.abs(np.sum(meas * true_axes, axis=1)) > 0.999)
    th2, ga2 = fracture_orientation(meas, f)
    d2 = describe_fracture(frac, meas)
    assert d2["theta_deg"] == pytest.approx(th2, abs=2.0)
    assert d2["gamma_deg"] == pytest.approx(ga2, abs=2.0)


def test_fracture_orientation_conventions():
    ax = np.array([[0, 0, 1.0], [0, 1.0, 0], [1.0, 0, 0]])      # long=z, inter=y, short=x
    assert fracture_orientation(ax, [0, 0, 1]) == pytest.approx((0.0, 0.0))
    assert fracture_orientation(ax, [0, 0, -1]) == pytest.approx((0.0, 0.0))
    assert fracture_orientation(ax, [0, 1, 0]) == pytest.approx((90.0, 0.0))
    assert fracture_orientation(ax, [1, 0, 0]) == pytest.approx((90.0, 90.0))
    assert fracture_orientation(ax, [-1, 1, 0]) == pytest.approx((90.0, 135.0))
    s = math.sqrt(0.5)
    assert fracture_orientation(ax, [s, 0, -s]) == pytest.approx((135.0, 90.0))
    for th, ga in ((30.0, 120.0), (150.0, 20.0), (100.0, 179.0)):
        f = fracture_axis(ax, th, ga)
        assert fracture_orientation(ax, f) == pytest.approx((th, ga))
        assert fracture_orientation(ax, -3 * f) == pytest.approx((th, ga))   # a line: sign-free
    with pytest.raises(ValueError):
        fracture_orientation(ax, [0, 0, 0])
    with pytest.raises(ValueError):
        fracture_orientation(2 * ax, [0, 0, 1])


def test_fracture_frequency_per_cm3():
    assert fracture_frequency(3, 30000.0) == pytest.approx(0.1)
    with pytest.raises(InputError):
        fracture_frequency(2, 0.0)


# ---------------------------------------------------------------- bad meshes
def test_open_mesh_raises_without_repair_and_small_hole_is_repaired(sphere):
    holed = sphere.copy()
    holed.update_faces(np.arange(1, len(holed.faces)))       # drop one triangle
    assert not holed.is_watertight
    with pytest.raises(InputError, match="not watertight"):
        describe_mesh(holed, repair=False)
    d = describe_mesh(holed, roundness=False)                # documented repair: fill_holes
    ref = describe_mesh(sphere, roundness=False)
    assert d["volume_mm3"] == pytest.approx(ref["volume_mm3"], rel=1e-4)
    assert not holed.is_watertight                           # input left untouched


def test_unrepairable_meshes_raise_clear_errors(sphere):
    half = sphere.copy()
    half.update_faces(np.flatnonzero(half.triangles_center[:, 2] > 0))   # a hemisphere shell
    with pytest.raises(InputError, match="watertight"):
        describe_mesh(half)
    flat = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]],
                           [[0, 1, 2], [1, 3, 2], [0, 2, 1], [1, 2, 3]], process=False)
    with pytest.raises(InputError):
        describe_mesh(flat)
    nan = sphere.copy()
    nan.vertices[0] = np.nan
    with pytest.raises(InputError, match="non-finite"):
        describe_mesh(nan)
    with pytest.raises(InputError, match="trimesh"):
        describe_mesh(np.zeros((4, 3)))


def test_inverted_mesh_is_repaired(sphere):
    inv = sphere.copy()
    inv.invert()
    assert inv.volume < 0
    fixed = check_mesh(inv)
    assert fixed.volume > 0 and inv.volume < 0
    d = describe_mesh(inv)
    assert d["volume_mm3"] > 0
    assert d["roundness"] == pytest.approx(1.0, abs=0.05)
