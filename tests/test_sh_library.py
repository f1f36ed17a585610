"""SH normalisation, rotation, libraries (save/load, built-in) and .anm import."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from srmyade.errors import InputError
from srmyade.morphology import principal_axes
from srmyade.sh import (
    Library,
    evaluate_radius,
    fit_mesh,
    import_anm,
    load_library,
    normalise,
    read_anm,
    reconstruct_mesh,
    rotate_coeffs,
    series_volume,
    symmetry_error,
)
from srmyade.sh.evaluate import cartesian_to_spherical

ROOT = Path(__file__).resolve().parents[1]
VCCTL = ROOT.parent / "shared" / "data" / "vcctl-aggregates" / "MA118AB-3-coarse"
needs_vcctl = pytest.mark.skipif(not VCCTL.is_dir(), reason="shared VCCTL data not available")


def _rotation(seed: int) -> np.ndarray:
    return trimesh.transformations.random_rotation_matrix(np.random.default_rng(seed).random(3))[:3, :3]


def _egg(degree: int = 12):
    """A non-symmetric 'egg' ellipsoid: semi-axes 3, 2, 1 and a bulge on +x (third moment > 0)."""
    m = trimesh.creation.icosphere(5)
    v = m.vertices.copy()
    v[:, 0] *= 1 + 0.25 * (v[:, 0] > 0) * v[:, 0] ** 2
    m = trimesh.Trimesh(v * [3.0, 2.0, 1.0], m.faces)
    return m, fit_mesh(m, degree, centre=np.zeros(3)).coeffs


def test_rotate_coeffs_is_exact():
    _, c = _egg(10)
    R = _rotation(1)
    cr = rotate_coeffs(c, R)
    rng = np.random.default_rng(2)
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    _, th, ph = cartesian_to_spherical(d)
    _, th0, ph0 = cartesian_to_spherical(d @ R)       # R^T d
    assert np.allclose(evaluate_radius(cr, th, ph), evaluate_radius(c, th0, ph0), rtol=1e-10)
    with pytest.raises(InputError):
        rotate_coeffs(c, np.diag([1.0, 1.0, -1.0]))


def test_normalise_rotated_translated_shape():
    mesh, _ = _egg(16)
    R0 = _rotation(3)
    moved = mesh.copy()
    moved.apply_transform(np.block([[R0, np.array([[4.0], [-2.0], [1.0]])], [np.zeros((1, 3)), 1]]))
    fit = fit_mesh(moved, 16)
    unit, scale, R, centre = normalise(fit.coeffs, return_centre=True)
    assert abs(series_volume(unit) - 1) < 1e-9
    assert abs(scale ** 3 / mesh.volume - 1) < 1e-2
    rec = reconstruct_mesh(unit)
    assert abs(rec.volume - 1) < 5e-3
    c, axes, ext = principal_axes(rec)
    assert np.linalg.norm(c) < 1e-2
    # long (x of the egg) -> z, intermediate (y) -> y, short (z) -> x, bulge towards +z
    assert abs(axes[0] @ [0, 0, 1]) > 0.999 and abs(axes[1] @ [0, 1, 0]) > 0.999
    assert abs(axes[2] @ [1, 0, 0]) > 0.999
    top = rec.vertices[:, 2].max()
    assert top > -rec.vertices[:, 2].min()            # the bulge points to +z
    # R maps the input's long axis (R0 @ e_x) to z
    assert abs((R @ R0 @ [1, 0, 0]) @ [0, 0, 1]) > 0.999 and np.linalg.det(R) > 0
    # deterministic and idempotent
    unit2, scale2, R2 = normalise(unit)
    assert abs(scale2 - 1) < 1e-3
    assert np.allclose(R2, np.eye(3), atol=2e-3)
    assert np.linalg.norm(unit2 - unit) < 1e-2 * np.linalg.norm(unit)


@needs_vcctl
def test_anm_import_symmetry_and_volume():
    f = sorted(VCCTL.glob("*.dat"))[0]
    c = read_anm(f, voxel_mm=0.5, degree=20)
    assert c.shape == (2, 21, 21)
    m = np.arange(21)
    assert np.array_equal(c[1][:, 1:], ((-1.0) ** m * np.conj(c[0]))[:, 1:])   # a_n^-m, m >= 1
    assert np.all(c[0][:, 0].imag == 0) and np.all(c[1][:, 0] == 0)             # m = 0 real
    assert symmetry_error(c) == 0
    full = read_anm(f)
    assert full.shape == (2, 31, 31)
    assert np.allclose(c, 0.5 * full[:, :21, :21])
    # the first line of the file is a_0^0 in voxels
    a00 = float(f.read_text().split()[2])
    assert c[0, 0, 0].real == pytest.approx(0.5 * a00)
    rec = reconstruct_mesh(c, lmax_grid=80)
    assert rec.is_watertight
    assert abs(rec.volume / series_volume(c) - 1) < 2e-3


def test_anm_errors(tmp_path):
    good = tmp_path / "a.anm"
    good.write_text("0 0 3.5449077018 0.0\n1 1 0.1 0.2\n1 0 0.3 0.0\n1 -1 -0.1 0.2\n")
    c = read_anm(good, voxel_mm=2.0)
    assert c[0, 0, 0] == pytest.approx(2 * 3.5449077018)
    assert c[1, 1, 1] == pytest.approx(2 * (-0.1 + 0.2j))
    bad = tmp_path / "b.anm"
    bad.write_text("0 0 3.5 0.0\n1 1 0.1 0.2\n1 0 0.3 0.0\n1 -1 0.1 0.2\n")   # violates symmetry
    with pytest.raises(InputError, match="real radius"):
        read_anm(bad)
    missing = tmp_path / "c.anm"
    missing.write_text("0 0 3.5 0.0\n1 1 0.1 0.2\n1 0 0.3 0.0\n")
    with pytest.raises(InputError, match="missing"):
        read_anm(missing)
    junk = tmp_path / "d.anm"
    junk.write_text("0 0 abc 0\n")
    with pytest.raises(InputError, match="expected"):
        read_anm(junk)
    with pytest.raises(InputError, match="voxel_mm"):
        read_anm(good, voxel_mm=0)


@needs_vcctl
def test_import_save_load_round_trip(tmp_path):
    files = sorted(VCCTL.glob("*.dat"))[:2]
    lib = import_anm(files, voxel_mm=1.0, degree=10, out_dir=tmp_path, roundness=False)
    assert (tmp_path / "library.npz").is_file() and (tmp_path / "library.csv").is_file()
    back = load_library(tmp_path)
    assert back.degree == 10 and back.names == lib.names
    assert np.array_equal(back.coeffs, lib.coeffs)
    assert np.allclose(back.D_mm, lib.D_mm)
    assert list(back.descriptors.columns) == list(lib.descriptors.columns)
    assert back.descriptors["form"].tolist() == lib.descriptors["form"].tolist()
    # real size: scale^3 is the volume of the series (the shapes are in mm)
    for k, f in enumerate(files):
        v = series_volume(read_anm(f, degree=10))
        assert lib.scale_mm[k] ** 3 == pytest.approx(v, rel=5e-3)
    with pytest.raises(InputError):
        load_library(tmp_path / "nothing.npz")
    with pytest.raises(InputError, match="built-in"):
        load_library("builtin:nope")


def test_builtin_library_is_normalised():
    lib = load_library("builtin:vcctl")
    assert isinstance(lib, Library)
    assert len(lib) == 24 and lib.degree == 25 and lib.coeffs.shape == (24, 2, 26, 26)
    assert np.all(np.isfinite(lib.D_mm)) and np.all(lib.D_mm > 0)
    d = lib.descriptors
    assert {"D_mm", "EI", "FI", "form", "sphericity", "roundness", "volume_mm3"} <= set(d.columns)
    assert np.allclose(d["volume_mm3"], lib.scale_mm ** 3, rtol=1e-2)
    for k in (0, 7, 23):
        rec = lib.mesh(k, real_size=False)
        assert abs(rec.volume - 1) < 5e-3
        c, axes, _ = principal_axes(rec)
        assert np.linalg.norm(c) < 2e-2
        assert np.allclose(np.abs(np.diag(axes[::-1])), 1, atol=5e-3)
    assert (ROOT / "srmyade" / "data" / "VCCTL-SOURCE.md").read_text().count("MIT") >= 1


def test_merge_libraries_truncates_and_renumbers():
    from srmyade.sh import merge_libraries, truncate

    base = load_library("builtin:vcctl")
    small = Library(base.coeffs[:2], base.degree, base.D_mm[:2], base.names[:2],
                    base.descriptors.iloc[:2].reset_index(drop=True), base.scale_mm[:2], {})
    low = merge_libraries([small], degree=4, roundness=False)
    assert low.degree == 4 and low.coeffs.shape == (2, 2, 5, 5)
    assert np.array_equal(low.coeffs, truncate(small.coeffs, 4))
    # descriptors recomputed at degree 4: EI differs from the degree-25 value, volume is the series'
    for k in range(2):
        v4 = series_volume(low.coeffs[k] * low.scale_mm[k])
        assert low.descriptors.loc[k, "volume_mm3"] == pytest.approx(v4, rel=5e-3)
    both = merge_libraries([small, small])
    assert len(both) == 4 and both.degree == 25
    assert both.descriptors["block_id"].tolist() == [0, 1, 2, 3]
    assert len(set(both.names)) == 4 and both.names[2] == small.names[0] + "#1"
    assert np.allclose(both.D_mm, np.tile(small.D_mm, 2))
    with pytest.raises(InputError):
        merge_libraries([])
