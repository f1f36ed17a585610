"""CT readers: formats, voxel-size metadata, and clear errors on bad input."""
import json

import numpy as np
import pytest
import tifffile

from srmyade.ct import read_scan, write_labels, write_scan
from srmyade.errors import InputError


@pytest.fixture
def vol():
    return np.random.default_rng(0).integers(0, 4000, (6, 7, 8)).astype(np.uint16)


def test_tiff_roundtrip_keeps_voxel_size(tmp_path, vol):
    p = write_scan(tmp_path / "s.tif", vol, (0.6, 0.45, 0.4))
    v, sp = read_scan(p)
    assert np.array_equal(v, vol)
    assert sp == pytest.approx((0.6, 0.45, 0.4), rel=1e-6)
    # an explicit voxel size overrides the metadata
    assert read_scan(p, voxel_size_mm=(1, 2, 3))[1] == (1.0, 2.0, 3.0)


def test_labels_use_smallest_type(tmp_path):
    lab = np.zeros((3, 4, 5), np.int32)
    lab[1, 1, 1] = 300
    v, sp = read_scan(write_labels(tmp_path / "l.tif", lab, (1, 1, 1)))
    assert v.dtype == np.uint16 and v[1, 1, 1] == 300


def test_folder_of_slices_natural_order_and_sidecar(tmp_path, vol):
    d = tmp_path / "slices"
    d.mkdir()
    for i, sl in enumerate(vol):
        tifffile.imwrite(d / f"slice_{i}.tif", sl)  # slice_10 after slice_9 would matter with >10
    (d / "scan.json").write_text(json.dumps({"voxel_size_mm": [0.6, 0.45, 0.45]}))
    v, sp = read_scan(d)
    assert np.array_equal(v, vol) and sp == (0.6, 0.45, 0.45)


def test_folder_sorted_numerically(tmp_path):
    d = tmp_path / "s"
    d.mkdir()
    for i in (1, 2, 10):
        tifffile.imwrite(d / f"im{i}.tif", np.full((3, 3), i, np.uint8))
    v, _ = read_scan(d, voxel_size_mm=(1, 1, 1))
    assert list(v[:, 0, 0]) == [1, 2, 10]


def test_npy_needs_voxel_size(tmp_path, vol):
    p = tmp_path / "s.npy"
    np.save(p, vol)
    with pytest.raises(InputError, match="--voxel-size"):
        read_scan(p)
    (tmp_path / "s.npy.json").write_text(json.dumps({"voxel_size_mm": [1, 1, 2]}))
    assert read_scan(p)[1] == (1.0, 1.0, 2.0)


@pytest.mark.parametrize("order", ["little", "big"])
def test_raw_with_header(tmp_path, vol, order):
    p = tmp_path / "s.raw"
    vol.astype("<u2" if order == "little" else ">u2").tofile(p)
    (tmp_path / "s.raw.json").write_text(json.dumps({"shape": list(vol.shape), "dtype": "uint16",
                                                     "voxel_size_mm": [0.6, 0.45, 0.45], "byte_order": order}))
    v, sp = read_scan(p)
    assert np.array_equal(v, vol) and sp == (0.6, 0.45, 0.45)


def test_raw_size_mismatch_is_clear(tmp_path, vol):
    p = tmp_path / "s.raw"
    vol[:-1].tofile(p)
    (tmp_path / "s.raw.json").write_text(json.dumps({"shape": list(vol.shape), "dtype": "uint16"}))
    with pytest.raises(InputError, match="bytes"):
        read_scan(p, voxel_size_mm=(1, 1, 1))


def test_2d_image_rejected(tmp_path):
    p = tmp_path / "one.tif"
    tifffile.imwrite(p, np.zeros((10, 10), np.uint16))
    with pytest.raises(InputError, match="3D"):
        read_scan(p, voxel_size_mm=(1, 1, 1))


def test_corrupt_tiff_rejected(tmp_path, vol):
    p = write_scan(tmp_path / "s.tif", vol, (1, 1, 1))
    data = p.read_bytes()
    bad = tmp_path / "bad.tif"
    bad.write_bytes(data[:40])
    with pytest.raises(InputError, match="TIFF"):
        read_scan(bad, voxel_size_mm=(1, 1, 1))


def test_missing_and_unknown(tmp_path):
    with pytest.raises(InputError, match="no such"):
        read_scan(tmp_path / "nope.tif")
    q = tmp_path / "s.xyz"
    q.write_text("x")
    with pytest.raises(InputError, match="unknown scan format"):
        read_scan(q)


@pytest.mark.parametrize("bad", [(1, 1), (0, 1, 1), (-1, 1, 1), ("a", 1, 1)])
def test_bad_voxel_size(tmp_path, vol, bad):
    p = tmp_path / "s.npy"
    np.save(p, vol)
    with pytest.raises(InputError, match="voxel_size_mm"):
        read_scan(p, voxel_size_mm=bad)
