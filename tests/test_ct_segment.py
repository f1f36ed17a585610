"""CT building blocks against analytic shapes: median, watershed split, voids, meshes, container."""
import numpy as np
import pytest
from scipy import ndimage as ndi

from srmyade.ct import (
    block_voids,
    container_mask,
    make_phantom,
    mask_to_mesh,
    median_filter_3d,
    segment_blocks,
    split_touching,
)
from srmyade.errors import InputError


def _grid(shape, sp):
    return np.stack(np.meshgrid(*[np.arange(n) * s for n, s in zip(shape, sp)], indexing="ij"), -1)


def test_chunked_median_equals_scipy():
    a = np.random.default_rng(1).integers(0, 1000, (23, 17, 19)).astype(np.uint16)
    ref = ndi.median_filter(a, size=3, mode="reflect")
    assert np.array_equal(median_filter_3d(a, 3, chunk_slices=4, threads=2), ref)
    assert np.array_equal(median_filter_3d(a, 5, chunk_slices=5, threads=1), ndi.median_filter(a, 5))


@pytest.mark.parametrize("sp", [(0.5, 0.5, 0.5), (0.6, 0.45, 0.45)])
def test_two_pressed_spheres_are_split_at_the_neck(sp):
    shape = tuple(int(60 / s) for s in sp)
    g = _grid(shape, sp)
    c1, c2 = np.array([30, 30, 18.0]), np.array([30, 30, 18.0 + 19.0])  # radii 10: neck radius 4.4 mm
    m = (np.linalg.norm(g - c1, axis=-1) <= 10) | (np.linalg.norm(g - c2, axis=-1) <= 10)
    reg, n = split_touching(m, sp, min_distance_mm=5.0)
    assert n == 2
    x = g[..., 2]
    for r in (1, 2):
        xs = x[reg == r]
        assert xs.max() < 27.5 + 1.0 or xs.min() > 27.5 - 1.0  # each region on one side of the contact plane
    vols = sorted(np.bincount(reg.ravel())[1:] * np.prod(sp))
    assert vols[0] == pytest.approx(vols[1], rel=0.02)


@pytest.mark.parametrize("p", [2.0, 4.0])
def test_elongated_single_body_is_not_split(p):
    sp = (0.6, 0.45, 0.45)
    shape = (60, 70, 140)
    g = _grid(shape, sp) - np.array([18, 15.5, 31])
    m = (np.abs(g[..., 2] / 28) ** p + np.abs(g[..., 1] / 12) ** p + np.abs(g[..., 0] / 9) ** p) <= 1
    _reg, n = split_touching(m, sp, min_distance_mm=5.0)
    assert n == 1


def test_enclosed_voids_found_open_notch_ignored():
    blk = np.zeros((40, 40, 40), bool)
    blk[5:35, 5:35, 5:35] = True
    blk[15:19, 10:25, 12:20] = False     # enclosed crack 4 x 15 x 8 voxels
    blk[26:29, 26:29, 26:29] = False     # enclosed small pore 27 voxels
    blk[20:23, 30:36, 15:25] = False     # notch open to the outside: not a fracture
    blk[10, 30, 30] = False              # single-voxel pore: below min_voxels
    voids, info = block_voids(blk, (0.5, 0.5, 0.5), min_voxels=8, min_size_mm=0.8)
    assert voids.max() == 2
    assert [i["n_voxels"] for i in info] == [4 * 15 * 8, 27]
    assert info[0]["extents_mm"][0] == pytest.approx(15 * 0.5, abs=0.01)
    assert (voids[15:19, 10:25, 12:20] == 1).all()
    # a larger minimum size drops the pore (1.5 mm long)
    _v, info2 = block_voids(blk, (0.5, 0.5, 0.5), min_voxels=8, min_size_mm=2.0)
    assert len(info2) == 1


@pytest.mark.parametrize("sp", [(0.5, 0.5, 0.5), (0.6, 0.45, 0.3)])
def test_sphere_mesh_closed_outward_in_mm(sp):
    R, c = 8.0, np.array([12.0, 11.0, 10.0])  # z, y, x
    shape = tuple(int(24 / s) for s in sp)
    m = np.linalg.norm(_grid(shape, sp) - c, axis=-1) <= R
    origin = (3, 4, 5)
    mesh, info = mask_to_mesh(m, sp, origin_vox=origin)
    assert info["watertight"] and info["winding_consistent"] and mesh.volume > 0
    assert mesh.volume == pytest.approx(4 / 3 * np.pi * R ** 3, rel=0.02)
    expected_xyz = (c + np.array(origin) * sp)[::-1]
    assert np.allclose(mesh.center_mass, expected_xyz, atol=0.05)
    # outward normals: every face normal points away from the centre
    d = mesh.triangles_center - expected_xyz
    assert (np.einsum("ij,ij->i", d, mesh.face_normals) > 0).mean() > 0.99


def test_taubin_smoothing_keeps_volume():
    m = np.zeros((30, 30, 30), bool)
    m[5:25, 5:25, 5:25] = True
    raw, _ = mask_to_mesh(m, (1, 1, 1), presmooth_vox=0)
    smooth, info = mask_to_mesh(m, (1, 1, 1), presmooth_vox=0, smooth_iterations=10)
    assert info["smoothed"] == 10 and info["watertight"]
    assert smooth.volume == pytest.approx(raw.volume, rel=0.03)


def test_container_ring_found_and_absent():
    vol, sp, truth = make_phantom((40, 80, 80), (1, 1, 1), n_blocks=0, n_pressed_pairs=0, seed=2, noise_sigma=0)
    solid = vol > 1100
    fp = container_mask(solid)
    assert fp is not None
    rr = np.hypot(*np.meshgrid(np.arange(80) - 39.5, np.arange(80) - 39.5, indexing="ij"))
    assert fp[rr > truth["container"]["r_in_mm"] + 0.5].all()
    assert not fp[rr < truth["container"]["r_in_mm"] - 3.0].any()
    vol2, _, _ = make_phantom((40, 80, 80), (1, 1, 1), n_blocks=0, n_pressed_pairs=0, seed=2, container=False)
    assert container_mask(vol2 > 1100) is None


def test_empty_uniform_and_all_solid_are_clear_errors():
    with pytest.raises(InputError, match="uniform"):
        segment_blocks(np.zeros((10, 10, 10), np.uint16), (1, 1, 1))
    a = np.full((10, 10, 10), 3000, np.uint16)
    a[0, 0, 0] = 0
    with pytest.raises(InputError, match="all solid"):
        segment_blocks(a, (1, 1, 1), median_size=1)
    with pytest.raises(InputError, match="empty"):
        segment_blocks(np.full((10, 10, 10), 5, np.uint16), (1, 1, 1), threshold=100)
    with pytest.raises(InputError, match="3D"):
        segment_blocks(np.zeros((10, 10), np.uint16), (1, 1, 1))


def test_small_particles_are_matrix():
    sp = (0.5, 0.5, 0.5)
    g = _grid((80, 80, 80), sp)
    vol = np.full((80, 80, 80), 300, np.uint16)
    vol[np.linalg.norm(g - [20, 20, 20], axis=-1) <= 3.0] = 2600   # D = 6 mm < d_thr
    vol[np.linalg.norm(g - [20, 20, 5], axis=-1) <= 7.0] = 2600    # D = 14 mm
    seg = segment_blocks(vol, sp, min_block_size_mm=10.0, remove_container=False)
    assert seg.stats["n_blocks"] == 1 and seg.stats["n_too_small"] == 1
    assert seg.blocks[0]["lb_voxel_mm"] == pytest.approx(14.0, abs=1.0)
