"""slice_sample: a coaxial sub-cylinder keeps whole blocks and the balls inside, nothing else."""
import json

import numpy as np
import pytest

from srmyade.errors import InputError
from srmyade.pack.sample_io import load_sample
from srmyade.pack.slice import main, slice_sample
from srmyade.run.synthetic import make_test_sample


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    d = tmp_path_factory.mktemp("slice_src")
    # a block on the axis (inside any slice of 60 mm) and one near the wall (cut by it)
    make_test_sample(d, diameter=0.12, height=0.08, soil_radius=(0.0024, 0.0025),
                     blocks=[((0.0, 0.0, 0.04), 0.012), ((0.042, 0.0, 0.04), 0.012)],
                     block_ball_radius=0.002, fracture=True, seed=4)
    a = load_sample(d)
    # one fracture in each block (the synthetic sample has none in its arrays)
    a["frac_block"] = np.array([0, 1], np.int64)
    a["frac_center_world"] = np.array([[0.0, 0.0, 0.04], [0.042, 0.0, 0.04]])
    a["frac_half_extents"] = np.full((2, 3), 0.002)
    a["frac_rotation_world"] = np.stack([np.eye(3)] * 2)
    K = len(a["block_size_mm"])
    a["block_pos"] = np.array([[0.0, 0.0, 0.04], [0.042, 0.0, 0.04]])
    a["block_rotation"] = np.stack([np.eye(3)] * K)
    a["block_generated_index"] = np.array([7, 3], np.int64)
    n_soil = int(np.count_nonzero(a["ball_owner"] < 0))
    a["soil_overlap_degree"] = np.linspace(0.0, 0.5, n_soil)  # a distinct value per soil ball
    return d, a


def test_full_size_slice_is_the_sample(sample):
    _, a = sample
    s = slice_sample(a, float(a["box_diameter"]), float(a["box_height"]), 0.0)
    for k in ("ball_pos", "ball_radius", "ball_owner", "ball_in_void", "bonds", "bonds_intact",
              "block_size_mm", "frac_block"):
        assert np.array_equal(s[k], a[k]), k


def test_slice_keeps_whole_blocks_and_inside_balls(sample):
    _, a = sample
    D, H = 0.06, 0.05
    s = slice_sample(a, D, H)
    z0 = 0.5 * (float(a["box_height"]) - H)
    pos, r, own = s["ball_pos"], s["ball_radius"], s["ball_owner"]
    assert np.all(np.hypot(pos[:, 0], pos[:, 1]) + r <= 0.5 * D + 1e-12)
    assert np.all(pos[:, 2] - r >= -1e-12) and np.all(pos[:, 2] + r <= H + 1e-12)
    n_orig = np.bincount(a["ball_owner"][a["ball_owner"] >= 0])
    assert len(s["block_size_mm"]) == 1 and np.count_nonzero(own == 0) == n_orig[0]  # axis block whole
    assert np.array_equal(s["block_size_mm"], a["block_size_mm"][:1])
    # soil: exactly the soil balls fully inside
    ao, ap, ar = a["ball_owner"], a["ball_pos"], a["ball_radius"]
    z = ap[:, 2] - z0
    inside = (np.hypot(ap[:, 0], ap[:, 1]) + ar <= 0.5 * D) & (z - ar >= 0) & (z + ar <= H)
    assert np.count_nonzero(own < 0) == np.count_nonzero(inside & (ao < 0))
    # bonds: all of the kept block's, re-indexed onto its balls
    for k in ("bonds", "bonds_intact"):
        b0 = a[k][(ao[a[k][:, 0]] == 0)]
        assert len(s[k]) == len(b0) > 0
        assert np.all(own[s[k]] == 0)
        d_new = np.linalg.norm(pos[s[k][:, 0]] - pos[s[k][:, 1]], axis=1)
        d_old = np.linalg.norm(ap[b0[:, 0]] - ap[b0[:, 1]], axis=1)
        assert np.allclose(np.sort(d_new), np.sort(d_old))
    assert np.array_equal(s["frac_block"], np.zeros(1, np.int64))
    assert np.allclose(s["frac_center_world"], [[0.0, 0.0, 0.04 - z0]])
    assert np.allclose(s["block_pos"], [[0.0, 0.0, 0.04 - z0]])
    assert s["block_generated_index"].tolist() == [7]
    assert np.array_equal(s["soil_overlap_degree"], a["soil_overlap_degree"][inside[ao < 0]])
    assert float(s["box_diameter"]) == D and float(s["box_split_z"]) == pytest.approx(0.5 * H)


def test_slice_cli_and_bad_sizes(sample, tmp_path):
    d, a = sample
    assert main([str(d), "--diameter-mm", "60", "--height-mm", "50", "--out", str(tmp_path)]) == 0
    meta = json.loads((tmp_path / "sample.json").read_text())
    s = load_sample(tmp_path)
    assert meta["counts"]["n_balls"] == len(s["ball_radius"]) and meta["counts"]["n_blocks"] == 1
    v_box = np.pi * 0.25 * 0.06 ** 2 * 0.05
    keep = ~s["ball_in_void"]
    assert meta["porosity_balls"] == pytest.approx(1 - np.sum(4 / 3 * np.pi * s["ball_radius"][keep] ** 3) / v_box)
    with pytest.raises(InputError, match="must fit"):
        slice_sample(a, 0.2, 0.05)
    with pytest.raises(InputError, match="leaves the box"):
        slice_sample(a, 0.06, 0.05, z0=0.05)


def test_cut_blocks_keep_every_ball_inside(sample):
    _, a = sample
    D, H = 0.07, 0.05  # its wall cuts the second block (x 0.030-0.054 m)
    s = slice_sample(a, D, H, whole_blocks=False)
    z0 = 0.5 * (float(a["box_height"]) - H)
    ap, ar, ao = a["ball_pos"], a["ball_radius"], a["ball_owner"]
    z = ap[:, 2] - z0
    inside = (np.hypot(ap[:, 0], ap[:, 1]) + ar <= 0.5 * D) & (z - ar >= 0) & (z + ar <= H)
    assert len(s["ball_radius"]) == int(inside.sum())
    assert len(s["block_size_mm"]) == 2  # the wall block keeps its inner part
    assert 0 < np.count_nonzero(s["ball_owner"] == 1) < np.count_nonzero(ao == 1)
    b = a["bonds"]
    assert len(s["bonds"]) == int(np.count_nonzero(inside[b[:, 0]] & inside[b[:, 1]]))


def test_max_soil_overlap_drops_the_soil_sunk_into_blocks(sample):
    _, a = sample
    D, H = float(a["box_diameter"]), float(a["box_height"])
    s = slice_sample(a, D, H, 0.0, max_soil_overlap=0.25)
    O = a["soil_overlap_degree"]
    assert np.count_nonzero(s["ball_owner"] < 0) == int(np.count_nonzero(O <= 0.25))
    assert s["soil_overlap_degree"].max() <= 0.25
    assert np.count_nonzero(s["ball_owner"] >= 0) == np.count_nonzero(a["ball_owner"] >= 0)
