"""Issue 21: thin fractures, close fracture pairs, pressed pairs of unequal blocks, layout warning."""
import functools
import hashlib

import numpy as np
import pytest
from scipy import ndimage as ndi

from srmyade.ct import make_phantom, split_touching
from srmyade.ct.evaluate import match_fractures
from srmyade.ct.fractures import block_fractures
from srmyade.ct.segment import layout_warning, segment_blocks

ROCK, AIR = 2600.0, 200.0


def _grid(shape, sp):
    return np.stack(np.meshgrid(*[np.arange(n) * s for n, s in zip(shape, sp)], indexing="ij"), -1)


def _slab_block(sp, plates, *, shape=(50, 60, 60), noise=40.0, seed=0):
    """A rock cube (grey ROCK) with plate voids of given (offset_mm, thickness_mm) along a tilted normal.

    Exact partial volumes (occupancy of each voxel by the slab, from the signed distance),
    a Gaussian PSF of 0.6 voxel and seeded noise, like the phantom.
    """
    g = _grid(shape, sp)
    c = (np.array(shape) - 1) * sp / 2
    n = np.array([0.3, 0.2, 0.93])
    n /= np.linalg.norm(n)
    h = float(np.cbrt(np.prod(sp)))
    s = (g - c) @ n
    in_plane = np.linalg.norm((g - c) - s[..., None] * n, axis=-1) < 7.0   # disc of radius 7 mm
    void = np.zeros(shape, np.float32)
    for off, t in plates:
        occ = np.clip(0.5 - (np.abs(s - off) - t / 2) / h, 0, 1) * in_plane
        void = np.maximum(void, occ)
    cube = np.zeros(shape, bool)
    cube[4:-4, 4:-4, 4:-4] = True
    img = np.where(cube, ROCK - (ROCK - AIR) * void, 500.0).astype(np.float32)
    img = ndi.gaussian_filter(img, 0.6)
    img += np.random.default_rng(seed).normal(0, noise, shape).astype(np.float32)
    return img, cube, n


@pytest.mark.parametrize("t_vox", [1.5, 2.0, 3.0])
def test_thin_fracture_found_with_aperture_within_one_voxel(t_vox):
    sp = (0.6, 0.45, 0.45)
    step = float(np.sqrt(np.sum((np.array([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93]) * sp) ** 2)))
    t = t_vox * step
    img, cube, n = _slab_block(sp, [(0.0, t)])
    lab, info = block_fractures(img, cube, sp, void_level=AIR, min_voxels=8, min_size_mm=0.8)
    assert lab.max() == 1 and len(info) == 1
    f = info[0]
    assert abs(f["lfc_mm"] - t) < step                      # aperture within one voxel
    assert abs(abs(np.dot(f["normal_zyx"], n)) - 1) < 0.02   # orientation of the plane
    assert f["lfa_mm"] == pytest.approx(14.0, abs=1.5)       # disc of 14 mm
    assert f["volume_mm3"] == pytest.approx(np.pi * 49 * t, rel=0.15)


def test_two_fractures_two_voxels_apart_are_two():
    sp = (0.5, 0.5, 0.5)
    t = 1.0                                  # two voxels thick each, bridge of two voxels (1 mm)
    img, cube, _n = _slab_block(sp, [(-1.0, t), (1.0, t)])
    lab, info = block_fractures(img, cube, sp, void_level=AIR, min_voxels=8, min_size_mm=0.8)
    assert len(info) == 2
    assert all(abs(f["lfc_mm"] - t) < 0.5 for f in info)


def test_block_without_fracture_gives_none():
    sp = (0.5, 0.5, 0.5)
    img, cube, _n = _slab_block(sp, [])
    _lab, info = block_fractures(img, cube, sp, void_level=AIR, min_voxels=8, min_size_mm=0.8)
    assert info == []


def _flat_pair(sp):
    g = _grid((70, 70, 90), sp)
    big = np.sum(((g - [17.5, 17.5, 18.0]) / [12.0, 14.0, 14.0]) ** 2, axis=-1) <= 1
    small = np.sum(((g - [17.5, 17.5, 33.5]) / [6.0, 6.0, 3.5]) ** 2, axis=-1) <= 1   # 2 mm pressed in
    info = []
    reg, nb = split_touching(big | small, sp, min_distance_mm=5.0, min_peak_mm=1.0, info=info)
    return g, big, small, reg, nb, info


def test_flat_block_pressed_on_big_one_is_split():
    # no distance-map maximum of its own: the small block is split at its crease
    sp = (0.5, 0.5, 0.5)
    _g, big, small, reg, nb, info = _flat_pair(sp)
    assert nb == 2 and len(info) == 1 and info[0]["method"] == "crease"
    vols = sorted(np.bincount(reg.ravel())[1:] * 0.125)
    assert vols[0] == pytest.approx(np.count_nonzero(small) * 0.125, rel=0.1)
    assert vols[1] > np.count_nonzero(big & ~small) * 0.125


def test_flat_block_pressed_on_big_one_volume_within_3pct():
    # truth as in make_phantom: the overlap goes to the side of the best-fit plane of the rim
    # where the two surfaces cross (here the plane x = 31.15 mm, normal +x)
    sp = (0.5, 0.5, 0.5)
    g, big, small, reg, _nb, _info = _flat_pair(sp)
    t, p = np.meshgrid(np.linspace(0, 2 * np.pi, 721), np.linspace(0, np.pi, 721))
    on_small = np.stack([17.5 + 6 * np.sin(p) * np.cos(t), 17.5 + 6 * np.sin(p) * np.sin(t),
                         33.5 + 3.5 * np.cos(p)], -1).reshape(-1, 3)
    on_big = np.abs(np.sum(((on_small - [17.5, 17.5, 18.0]) / [12.0, 14.0, 14.0]) ** 2, axis=-1) - 1) < 0.01
    x_rim = on_small[on_big, 2].mean()
    assert x_rim == pytest.approx(31.15, abs=0.05)
    v_small_true = np.count_nonzero(small & ((g[..., 2] > x_rim) | ~big)) * 0.125
    vols = sorted(np.bincount(reg.ravel())[1:] * 0.125)
    assert vols[0] == pytest.approx(v_small_true, rel=0.03)
    assert vols[1] == pytest.approx(np.count_nonzero(big | small) * 0.125 - v_small_true, rel=0.03)


def test_split_quality_of_equal_spheres_reported():
    sp = (0.5, 0.5, 0.5)
    g = _grid((120, 120, 120), sp)
    m = (np.linalg.norm(g - [30, 30, 18.0], axis=-1) <= 10) | (np.linalg.norm(g - [30, 30, 37.0], axis=-1) <= 10)
    info = []
    _reg, nb = split_touching(m, sp, min_distance_mm=5.0, info=info)
    assert nb == 2 and len(info) == 1
    a = np.pi * (100 - 9.5 ** 2)              # contact disc of radius 3.1 mm
    assert info[0]["plane_area_mm2"] == pytest.approx(a, rel=0.3)
    v = info[0]["volumes_mm3"]
    assert v[0] == pytest.approx(v[1], rel=0.02)


def test_sheet_test_on_candidate_voxels_equals_whole_crop():
    # the Hessian filtered in the candidates' padded box only gives the whole crop's values there
    from srmyade.ct.fractures import _hessian_dark_sheet

    sp = (0.6, 0.45, 0.45)
    img, _cube, _n = _slab_block(sp, [(0.0, 1.0)], shape=(40, 44, 48))
    where = np.zeros(img.shape, bool)
    where[12:20, 15:30, 20:26] = img[12:20, 15:30, 20:26] < 2000.0
    assert 0 < where.sum() < where.size // 20
    full = _hessian_dark_sheet(img, sp, 0.42)
    part = _hessian_dark_sheet(img, sp, 0.42, where=where)
    np.testing.assert_array_equal(part, full[where])
    assert _hessian_dark_sheet(img, sp, 0.42, where=np.zeros(img.shape, bool)).size == 0


def test_coarse_h_maxima_are_full_resolution_ones():
    # a 3 mm sphere pressed on a 9 mm one: its EDT peak (dynamic ~2.6 mm) is found on the 2x grid,
    # at the same voxels as by the full-resolution h-maxima; the big one's peak too, nothing else
    from skimage.morphology import reconstruction

    from srmyade.ct.segment import _dynamic_maxima

    sp = np.array([0.5, 0.5, 0.5])
    g = _grid((60, 60, 70), sp)
    body = (np.linalg.norm(g - [15, 15, 13.0], axis=-1) <= 9) | (np.linalg.norm(g - [15, 15, 24.5], axis=-1) <= 3)
    edt = ndi.distance_transform_edt(body, sampling=sp).astype(np.float32)
    coarse = _dynamic_maxima(edt, 1.0)
    rec = reconstruction(np.maximum(edt - 1.0, 0).astype(np.float32), edt, method="dilation")
    fine = (edt - rec) >= 0.999
    lab, n = ndi.label(coarse, structure=np.ones((3, 3, 3), bool))
    assert n == 2 and not (coarse & ~fine).any()
    peaks = sorted(float(edt[lab == k].max()) for k in (1, 2))
    assert peaks == pytest.approx([3.0, 9.0], abs=0.3)


def test_convex_block_skips_pair_tests_with_same_result():
    # a tilted long box gives several distance-map seeds; it is convex (hull excess < 0), so the
    # pressed-pair tests are skipped, and running them anyway changes nothing
    from srmyade.ct.segment import _FULL, _box_size, hull_excess

    sp = (0.5, 0.5, 0.5)
    g = _grid((40, 60, 110), sp)
    a = 0.3
    rot = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    box = np.all(np.abs((g - [10.0, 15.0, 27.5]) @ rot) <= [6.0, 6.0, 22.0], axis=-1)
    edt = ndi.distance_transform_edt(box, sampling=sp)
    peak = ndi.maximum_filter(edt, size=_box_size(5.0, np.asarray(sp)), mode="constant")
    assert ndi.label((edt >= peak) & box, structure=_FULL)[1] > 3
    assert hull_excess(box, sp) < 0
    reg, nb = split_touching(box, sp, min_distance_mm=5.0)
    reg_all, nb_all = split_touching(box, sp, min_distance_mm=5.0, pair_excess=None)
    assert nb == nb_all == 1
    np.testing.assert_array_equal(reg, reg_all)
    assert np.count_nonzero(reg) == np.count_nonzero(box)


def test_phantom_thin_options_and_default_unchanged():
    # default phantom: same bytes as before issue 21 (the demo's CT input must not change)
    vol, _sp, truth = make_phantom((48, 64, 64), (1.0, 1.0, 1.0), n_blocks=3, seed=11, size_range_mm=(12, 18),
                                   fracture_min_block_mm=12)
    assert hashlib.sha1(vol.tobytes()).hexdigest() == "d3d381eedabff494773470921261180c16a9442a"
    vol, sp, truth = make_phantom((150, 200, 200), (0.6, 0.45, 0.45), n_blocks=8, seed=100, size_range_mm=(20, 30),
                                  n_pressed_pairs=2, press=0.08, pair_size_ratio=(0.5, 0.85),
                                  fracture_min_block_mm=20, fractures_per_block=(2, 3),
                                  fracture_thickness_mm=(0.8, 3.0), fracture_pair_fraction=0.5,
                                  fracture_clearance_mm=2.0, fracture_length_frac=(0.3, 0.55))
    blocks = truth["blocks"]
    for b in blocks:
        if b["partner"] >= 0 and b["partner"] > blocks.index(b):
            r = blocks[b["partner"]]["D_mm"] / b["D_mm"]
            assert 0.5 <= r <= 0.85
    fr = [f for b in blocks for f in b["fractures"]]
    lfc = np.array([2 * f["half_extents_mm"][2] for f in fr])
    assert len(fr) >= 10 and lfc.min() >= 0.8 and lfc.max() <= 3.0
    pairs = [f for f in fr if "pair" in f]
    assert pairs and all(1.0 <= f["gap_vox"] <= 4.0 for f in pairs)
    tf, match = match_fractures([], truth)
    assert len(tf) == len(fr) and match == [-1] * len(fr)


def test_scan_not_blocks_in_foam_warns():
    sp = (0.5, 0.5, 0.5)
    g = _grid((40, 40, 40), sp)
    vol = np.full((40, 40, 40), 2600, np.uint16)            # a rock mass with pores, touching every face
    for c in ([5, 5, 5], [12, 8, 14], [6, 15, 9]):
        vol[np.linalg.norm(g - c, axis=-1) < 3.0] = 300
    seg = segment_blocks(vol, sp, remove_container=False)
    assert "does not look like blocks" in seg.stats["layout_warning"]
    ok, _sp, _t = make_phantom((64, 64, 64), (1.0, 1.0, 1.0), n_blocks=2, n_pressed_pairs=0, seed=5,
                               size_range_mm=(12.0, 16.0), fracture_min_block_mm=100)
    comp, n = ndi.label(ok > 1500, structure=np.ones((3, 3, 3), bool))
    assert layout_warning(comp, n) is None


@functools.lru_cache(maxsize=1)
def _boxy_pair_on_ellipsoid():
    """A boxy block (superellipsoid p = 4.9, D = 17 mm) pressed by a face on a 25 mm ellipsoid.

    The geometry of the phantom seed 102's merged pair (issue 21), at 0.5 mm, 8 % pressed in;
    truth as in make_phantom (the overlap split by the best-fit plane of the rim where the two
    surfaces cross). Returns the union mask and the truth volumes (small, big) in mm^3.
    """
    from srmyade.ct import phantom as ph

    sp = np.array([0.5, 0.5, 0.5])
    big = {"semi_axes_mm": np.array([15.7, 12.6, 11.1]), "exponent": 2.0, "rotation": np.eye(3),
           "center_mm": np.array([17.0, 17.0, 17.0])}
    rot, r = np.linalg.qr(np.array([[-0.2703, 0.4485, 0.8519], [-0.876, -0.4817, -0.0243],
                                    [0.3995, -0.7528, 0.5231]]))
    small = {"semi_axes_mm": np.array([11.9, 8.5, 4.8]), "exponent": 4.9, "rotation": rot * np.sign(np.diag(r))}
    d = np.array([0.5986, 0.7593, 0.2554]) / np.linalg.norm([0.5986, 0.7593, 0.2554])
    small["center_mm"] = big["center_mm"] + 0.92 * (ph._radius_along(big, d) + ph._radius_along(small, -d)) * d
    g = _grid((80, 100, 90), sp)
    in_big, in_small = (ph._radial_distance(g, b)[0] <= 0 for b in (big, small))
    p0, n = ph._contact_plane(big, small, np.random.default_rng(0))
    v_small = np.count_nonzero(in_small & (((g - p0) @ n > 0) | ~in_big)) * 0.125
    return in_big | in_small, sp, v_small, np.count_nonzero(in_big | in_small) * 0.125 - v_small


def test_boxy_block_pressed_by_a_face_is_split_within_3pct():
    # the deepest surface voxels (crease and face corners) are not planar; the gap plane, iterated
    # from their rough plane, converges on the contact
    union, sp, v_small, v_big = _boxy_pair_on_ellipsoid()
    info = []
    reg, nb = split_touching(union, sp, min_distance_mm=5.0, min_peak_mm=1.0, info=info)
    assert nb == 2 and info[0]["method"] == "crease"
    vols = sorted(np.bincount(reg.ravel())[1:] * 0.125)
    assert vols[0] == pytest.approx(v_small, rel=0.03)
    assert vols[1] == pytest.approx(v_big, rel=0.03)


def test_crease_plane_iteration_needed_for_boxy_face():
    # without the iteration (first ring plane, refined once: the previous method) the pair stays merged
    from srmyade.ct.segment import _crease_plane, _SurfaceHull

    union, sp, v_small, _v_big = _boxy_pair_on_ellipsoid()
    hull = _SurfaceHull(union, sp)
    eq = hull.hull.equations
    depth = -(hull.points @ eq[:, :3].T + eq[:, 3]).max(axis=1)
    assert _crease_plane(union, sp, hull.points, depth, fractions=(0.6,), iterations=0) is None
    c, n = _crease_plane(union, sp, hull.points, depth)
    side = (np.argwhere(union) * sp - c) @ n > 0
    assert min(side.sum(), (~side).sum()) * 0.125 == pytest.approx(v_small, rel=0.03)


def _scan_pair(big: dict, small: dict, d, shape, *, noise_seed: int = 3):
    """Scan of ``small`` pressed 8 % into ``big`` along the direction ``d`` (from big to small).

    Rendered as make_phantom does (0.6 x 0.45 x 0.45 mm voxels, partial volumes, 0.6-voxel PSF,
    noise 60, in foam), with its truth: each block's partial-volume sum, the overlap split by the
    best-fit plane of the rim where the two surfaces cross. ``big`` holds its ``center_mm`` in the
    box; the small block's centre is set as make_phantom sets a pair's. Returns the scan, the
    spacing and (centre, truth volume mm^3) of the small and the big block.
    """
    from srmyade.ct import phantom as ph

    sp = np.array([0.6, 0.45, 0.45])
    d = np.asarray(d, float) / np.linalg.norm(d)
    reach = ph._radius_along(big, d) + ph._radius_along(small, -d)
    small = dict(small, center_mm=big["center_mm"] + 0.92 * reach * d)
    g = _grid(shape, sp)
    h = float(np.cbrt(np.prod(sp)))
    occ = {k: np.clip(0.5 - ph._radial_distance(g, b)[0] / h, 0.0, 1.0) for k, b in (("big", big), ("small", small))}
    img = np.full(shape, 520.0, np.float32)
    for k in ("big", "small"):
        img = img * (1 - occ[k]) + 2600.0 * occ[k]
    img = ndi.gaussian_filter(img, 0.6) + np.random.default_rng(noise_seed).normal(0, 60, shape).astype(np.float32)
    p0, n = ph._contact_plane(small, big, np.random.default_rng(0))     # normal from small to big
    v_small = float(np.where((occ["big"] > 0) & ((g - p0) @ n > 0), 0.0, occ["small"]).sum() * np.prod(sp))
    v_big = float(np.maximum(occ["big"], occ["small"]).sum() * np.prod(sp)) - v_small
    vol = np.clip(np.rint(img), 0, 65535).astype(np.uint16)
    return vol, sp, (small["center_mm"], v_small), (big["center_mm"], v_big)


@functools.lru_cache(maxsize=1)
def _scanned_boxy_face_pair():
    """Phantom seed 100's 12 mm boxy block (p = 4.7) pressed 8 % into a 21 mm boxy one (p = 4.4), scanned."""
    big = {"semi_axes_mm": np.array([11.59, 10.59, 7.77]), "exponent": 4.39,
           "rotation": _orthonormal([[-0.1115, -0.076, -0.9909], [0.3824, 0.917, -0.1133],
                                     [0.9173, -0.3915, -0.0732]]), "center_mm": np.array([13.0, 16.0, 24.0])}
    small = {"semi_axes_mm": np.array([6.84, 6.04, 3.68]), "exponent": 4.74,
             "rotation": _orthonormal([[-0.9462, 0.0331, -0.322], [-0.1717, -0.8945, 0.4128],
                                       [-0.2744, 0.4459, 0.852]])}
    return _scan_pair(big, small, [0.1078, -0.1197, -0.9869], (45, 72, 90))


@functools.lru_cache(maxsize=1)
def _scanned_boxy_edge_pair():
    """Phantom seed 106's 12 mm boxy block (p = 4.9) pressed by an edge 8 % into a 20 mm ellipsoid, scanned."""
    big = {"semi_axes_mm": np.array([13.95, 10.14, 5.92]), "exponent": 2.0,
           "rotation": _orthonormal([[-0.9591, 0.2305, 0.1643], [-0.271, -0.9153, -0.2981],
                                     [0.0817, -0.3304, 0.9403]]), "center_mm": np.array([16.0, 16.0, 16.0])}
    small = {"semi_axes_mm": np.array([7.42, 6.06, 3.65]), "exponent": 4.89,
             "rotation": _orthonormal([[0.4865, -0.707, -0.5133], [-0.5335, 0.2249, -0.8154],
                                       [0.6919, 0.6705, -0.2677]])}
    return _scan_pair(big, small, [0.6452, 0.4053, 0.6476], (55, 71, 74))


@functools.lru_cache(maxsize=1)
def _scanned_ellipsoid_on_boxy_pair():
    """The full-scan phantom's 19 mm ellipsoid pressed 8 % into a 25 mm boxy block (p = 4.4), scanned."""
    big = {"semi_axes_mm": np.array([13.7, 12.28, 7.02]), "exponent": 4.36,
           "rotation": _orthonormal([[0.0126, -0.9965, -0.0829], [-0.1644, 0.0797, -0.9832],
                                     [0.9863, 0.026, -0.1629]]), "center_mm": np.array([24.0, 30.0, 20.0])}
    small = {"semi_axes_mm": np.array([11.7, 9.65, 5.58]), "exponent": 2.0,
             "rotation": _orthonormal([[0.3788, 0.5955, 0.7084], [0.8064, -0.588, 0.0631],
                                       [0.4541, 0.5473, -0.703]])}
    return _scan_pair(big, small, [-0.5073, 0.8502, 0.1406], (70, 130, 90))


def _orthonormal(m) -> np.ndarray:
    q, r = np.linalg.qr(np.array(m, float))
    return q * np.sign(np.diag(r))


def _pair_volume_errors(vol, sp, small, big):
    """Segment a scanned pair; return the segmentation and dV/V of the (small, big) block (filled voxels)."""
    seg = segment_blocks(vol, sp, remove_container=False)
    errs = []
    for centre, v_true in (small, big):
        k = int(seg.labels[tuple(np.rint(centre / sp).astype(int))])
        assert k > 0
        errs.append(seg.blocks[k - 1]["n_voxels_filled"] * float(np.prod(sp)) / v_true - 1.0)
    return seg, errs


def test_boxy_face_pair_scanned_is_split_within_3pct():
    # the gap plane of this pair sits on the steep small block's side (its crease's wedge leans
    # out of the contact plane): -3.6 % in voxels; moved onto the crossing of the two surfaces
    # fitted beside the crease, the small block is within 3 % (docs/ct.md, Pressed pairs)
    seg, errs = _pair_volume_errors(*_scanned_boxy_face_pair())
    assert len(seg.blocks) == 2 and seg.stats["splits"][0]["method"] == "crease"
    assert np.abs(errs).max() < 0.03


def test_boxy_block_pressed_by_an_edge_is_cut_at_its_crease():
    # the gap a closing fills in this crease is a thin wedge on one side of the ring only (the
    # block's face meets the ellipsoid at a small angle there, steeply elsewhere): the iterated gap
    # plane converged 18 deg off and the small block came out -12.4 % (big +2.2 %); the plane of the
    # concave surface vertices, which ring the contact all round, is 3 deg off: -3.6 % (big +0.3 %).
    # The rest is the plane's offset (+0.1-0.2 mm into the small block) on a 12 mm block.
    seg, (e_small, e_big) = _pair_volume_errors(*_scanned_boxy_edge_pair())
    assert len(seg.blocks) == 2 and seg.stats["splits"][0]["method"] == "crease"
    assert abs(e_small) < 0.05
    assert abs(e_big) < 0.03


def test_a_tilted_crossing_rim_does_not_move_the_contact_plane():
    # beside the crease, the boxy block's patches curve round its edge: the surfaces' crossings
    # drift along the ring, their own plane is 11 deg off the crease's (1-2 deg on the other pairs)
    # and their centroid sat 0.3 mm into the ellipsoid: -3.0 % here, -4.2 % in the full scan. Such a
    # rim is not used (_surface_crossing_point, max_tilt_deg); the concave-vertex plane is kept
    seg, (e_small, e_big) = _pair_volume_errors(*_scanned_ellipsoid_on_boxy_pair())
    assert len(seg.blocks) == 2
    assert abs(e_small) < 0.025 and abs(e_big) < 0.01


def _pair_truth(gap_vox: float, t_vox: float = 2.0) -> dict:
    """Truth dict (as make_phantom's) of one block holding a parallel pair of plate fractures."""
    normal = np.array([0.0, 0.0, 1.0])
    rot = np.eye(3)                       # columns: long, intermediate, normal (z, y, x)
    sp = 0.5
    fr = []
    for k, off in enumerate((-(t_vox + gap_vox) / 2, (t_vox + gap_vox) / 2)):
        fr.append({"center_mm": (np.array([10.0, 10.0, 10.0]) + off * sp * normal).tolist(), "rotation": rot,
                   "half_extents_mm": np.array([7.0, 5.0, t_vox * sp / 2]), "volume_mm3": 14 * 10 * t_vox * sp,
                   "thickness_vox": t_vox, "pair": 1 - k, "gap_vox": gap_vox})
    return {"blocks": [{"fractures": fr}, {"fractures": []}]}


def _row(centre_zyx, lfc=1.0):
    return {"centroid_x_mm": str(centre_zyx[2]), "centroid_y_mm": str(centre_zyx[1]),
            "centroid_z_mm": str(centre_zyx[0]), "lfa_mm": "14", "lfb_mm": "10", "lfc_mm": str(lfc)}


def test_resolvable_scoring_merges_only_pairs_closer_than_two_voxels():
    from srmyade.ct.evaluate import resolvable_fracture_truth, score_fractures

    close, far = _pair_truth(1.5), _pair_truth(2.5)
    rc, rf = resolvable_fracture_truth(close), resolvable_fracture_truth(far)
    assert len(rc) == 1 and rc[0]["members"] == [0, 1] and len(rf) == 2
    assert rc[0]["lfc_mm"] == pytest.approx(2.0)           # summed apertures 1 + 1 mm
    assert rc[0]["span_mm"] == pytest.approx(2.75)         # 1 + 0.75 (1.5 voxels of 0.5 mm) + 1
    assert rc[0]["center_mm"] == pytest.approx([10.0, 10.0, 10.0])
    merged = [_row([10.0, 10.0, 10.0], 2.0)]
    s = score_fractures(merged, close)
    assert s["match"] == [0] and s["n_true"] == 1
    s = score_fractures(merged, far)                       # 2.5 voxels apart: a merged detection is one miss
    assert sorted(s["match"]) == [-1, 0] and s["n_true"] == 1
    both = [_row(f["center_mm"]) for f in close["blocks"][0]["fractures"]]
    s = score_fractures(both, close)                       # a resolved close pair is no false positive
    assert s["match"] != [-1] and s["n_true"] == 2 and s["n_resolved_extra"] == 1
    assert score_fractures([_row([30.0, 10.0, 10.0])], close)["n_true"] == 0


def test_close_pair_merged_detection_measures_the_union():
    # two 2-voxel cracks with a 1-voxel bridge: one detection, whose aperture is the summed one and
    # whose centroid is the union's, so the resolvable scoring matches it
    from srmyade.ct.evaluate import resolvable_fracture_truth

    sp = (0.5, 0.5, 0.5)
    img, cube, n = _slab_block(sp, [(-0.75, 1.0), (0.75, 1.0)])
    _lab, info = block_fractures(img, cube, sp, void_level=AIR, min_voxels=8, min_size_mm=0.8)
    assert len(info) == 1
    f = info[0]
    assert f["lfc_mm"] == pytest.approx(2.0, abs=0.5)
    union = resolvable_fracture_truth(_pair_truth(1.0))[0]
    assert union["lfc_mm"] == pytest.approx(2.0)
    centre = (np.array(img.shape) - 1) * np.array(sp) / 2
    assert np.linalg.norm(np.asarray(f["centroid_zyx_mm"]) - centre) < 0.5


def test_block_keeps_descriptors_when_roundness_fails(monkeypatch):
    # a block whose inscribed sphere cannot be found (full-scan phantom, issue 21) lost its whole
    # blocks.csv row (volume, sizes, centroid) and so its match; now only roundness is left empty
    import srmyade.morphology as morph
    from srmyade.ct.mesh import mask_to_mesh
    from srmyade.ct.pipeline import _describe_block

    sp = (0.5, 0.5, 0.5)
    ball = np.linalg.norm(_grid((40, 40, 40), sp) - 9.75, axis=-1) <= 8.0
    mesh, _info = mask_to_mesh(ball, sp)
    real = morph.describe_mesh

    def no_inscribed_sphere(m, *, roundness=True, **kw):
        if roundness:
            raise ValueError("no interior point found for the inscribed sphere")
        return real(m, roundness=False, **kw)

    monkeypatch.setattr(morph, "describe_mesh", no_inscribed_sphere)
    row, warnings = {}, []
    axes = _describe_block(row, mesh, 7, True, warnings)
    assert row["volume_mm3"] == pytest.approx(4 / 3 * np.pi * 8.0 ** 3, rel=0.03)
    assert row["D_mm"] == pytest.approx(16.0, abs=1.0)
    assert [row[f"centroid_{a}_mm"] for a in "xyz"] == pytest.approx([9.75] * 3, abs=0.1)
    assert row["roundness"] is None and axes is not None
    assert len(warnings) == 1 and "block 7: roundness failed" in warnings[0]


def test_flat_block_cut_by_the_watershed_along_its_ridge_stays_one_block():
    # phantom seed 111's flat 11 mm boxy block (p = 4.8) pressed on a 22 mm ellipsoid, cropped from
    # the benchmark's phantom: noise breaks the flat ridge of its distance map into two seeds, and
    # the union of its two watershed pieces has a concave bowl where their cut towards the big
    # block bends into it (hull excess 0.07 against -0.06 and -0.00), so the concavity veto refused
    # the merge and the block came out as its larger piece (-38 %). The block's own surface has no
    # crease in that union (0.65 mm inside its hull, as in the piece; a pressed pair's crease rises
    # by 1-3 mm): the pieces are merged, then split from the big block at their crease.
    from srmyade.ct import phantom as ph

    vol, sp, truth = make_phantom((150, 200, 200), (0.6, 0.45, 0.45), seed=111, n_blocks=8,
                                  size_range_mm=(20.0, 30.0), n_pressed_pairs=2, press=0.08,
                                  pair_size_ratio=(0.5, 0.85), fracture_min_block_mm=20.0,
                                  fractures_per_block=(2, 3), fracture_thickness_mm=(0.8, 3.0),
                                  fracture_pair_fraction=0.5, fracture_pair_gap_vox=(1.0, 4.0),
                                  fracture_clearance_mm=2.0, fracture_length_frac=(0.3, 0.55))
    big, small = truth["blocks"][2], truth["blocks"][3]
    assert small["partner"] == 2 and small["D_mm"] < 12 and small["exponent"] > 4.5
    box = np.array([big["bbox_vox"], small["bbox_vox"]])
    lo = np.maximum(box[:, ::2].min(axis=0) - 4, 0)
    hi = np.minimum(box[:, 1::2].max(axis=0) + 4, vol.shape)
    seg = segment_blocks(vol[tuple(slice(a, b) for a, b in zip(lo, hi))], sp, remove_container=False)
    g = _grid(hi - lo, sp) + lo * np.asarray(sp)
    for blk in (small, big):
        votes = np.bincount(seg.labels[ph._radial_distance(g, blk)[0] <= 0], minlength=len(seg.blocks) + 1)
        k = int(np.argmax(votes[1:])) + 1
        v = seg.blocks[k - 1]["n_voxels_filled"] * float(np.prod(sp))
        assert v == pytest.approx(blk["volume_voxel_mm3"], rel=0.03)
