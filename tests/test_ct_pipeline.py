"""CT pipeline end to end on a phantom with known truth, anisotropic voxels, the CLI and a real scan."""
import csv
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from srmyade.config import load_config
from srmyade.ct import make_phantom, read_scan, segment_to_dir
from srmyade.errors import InputError


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _match_blocks(rows, truth):
    """Nearest segmented block (by mesh centroid) for every truth block; must be a bijection."""
    cents = np.array([[float(r[f"centroid_{a}_mm"]) for a in "xyz"] for r in rows])
    out = []
    for b in truth["blocks"]:
        c = b["center_mm"][::-1]  # truth (z, y, x) -> mesh (x, y, z)
        d = np.linalg.norm(cents - c, axis=1)
        k = int(np.argmin(d))
        assert d[k] < 0.25 * b["D_mm"], f"truth block at {c} not found (nearest {d[k]:.1f} mm)"
        out.append(k)
    assert len(set(out)) == len(out), "two truth blocks matched the same segmented block"
    return out


@pytest.fixture(scope="module")
def phantom_run(tmp_path_factory):
    vol, sp, truth = make_phantom(seed=1)
    cfg = load_config("paper").ct
    out = tmp_path_factory.mktemp("ct")
    summary = segment_to_dir((vol, sp), out, cfg=cfg)
    return out, summary, truth


def test_every_block_found_once_with_volume_within_3pct(phantom_run):
    out, summary, truth = phantom_run
    rows = _rows(out / "blocks.csv")
    assert summary["n_blocks"] == len(truth["blocks"]) == len(rows)
    assert any(b["partner"] >= 0 for b in truth["blocks"]), "phantom must hold a pressed pair"
    match = _match_blocks(rows, truth)
    for b, k in zip(truth["blocks"], match):
        v = float(rows[k]["volume_mm3"])
        assert abs(v / b["volume_voxel_mm3"] - 1) < 0.03, (b["D_mm"], v, b["volume_voxel_mm3"])
        # the phantom's own discretisation agrees with the analytic volume
        assert abs(b["volume_voxel_mm3"] / b["volume_mm3"] - 1) < 0.02
        assert float(rows[k]["D_mm"]) == pytest.approx(2 * b["semi_axes_mm"][1], rel=0.08)


def test_every_fracture_found_in_its_block(phantom_run):
    out, summary, truth = phantom_run
    rows, frows = _rows(out / "blocks.csv"), _rows(out / "fractures.csv")
    match = _match_blocks(rows, truth)
    truth_fr = [(i, f) for i, b in enumerate(truth["blocks"]) for f in b["fractures"]]
    assert len(truth_fr) >= 1 and len(frows) == len(truth_fr) == summary["n_fractures"]
    fc = np.array([[float(r[f"centroid_{a}_mm"]) for a in "xyz"] for r in frows])
    for i, f in truth_fr:
        d = np.linalg.norm(fc - f["center_mm"][::-1], axis=1)
        j = int(np.argmin(d))
        assert d[j] < 1.5
        assert int(frows[j]["block_id"]) == int(rows[match[i]]["block_id"])
        assert float(frows[j]["lfa_mm"]) == pytest.approx(2 * f["half_extents_mm"][0], rel=0.2)
        assert 0 <= float(frows[j]["theta_deg"]) <= 180 and 0 <= float(frows[j]["gamma_deg"]) <= 180
    for r in rows:
        assert int(r["n_fractures"]) == sum(int(f["block_id"]) == int(r["block_id"]) for f in frows)


def test_outputs_follow_the_contract(phantom_run):
    out, summary, truth = phantom_run
    labels, sp = read_scan(out / "labels.tif")
    assert sp == pytest.approx(truth["spacing_mm"]) and labels.max() == summary["n_blocks"]
    stls = sorted((out / "blocks").glob("block_*.stl"))
    assert [p.name for p in stls] == [f"block_{k:04d}.stl" for k in range(1, summary["n_blocks"] + 1)]
    assert len(list((out / "fractures").glob("block_*_frac_*.stl"))) == summary["n_fractures"]
    for p in stls:
        m = trimesh.load(p)
        assert m.is_watertight and m.is_winding_consistent and m.volume > 0
    header = _rows(out / "blocks.csv")[0].keys()
    for col in ("block_id", "D_mm", "la_mm", "lb_mm", "lc_mm", "EI", "FI", "form", "volume_mm3",
                "surface_mm2", "sphericity", "roundness", "n_fractures"):
        assert col in header
    assert list(_rows(out / "fractures.csv")[0].keys())[:8] == [
        "block_id", "fracture_id", "lfa_mm", "lfb_mm", "lfc_mm", "theta_deg", "gamma_deg", "volume_mm3"]
    js = json.loads((out / "ct_summary.json").read_text())
    assert js["container_found"] and js["voxel_size_mm"] == list(truth["spacing_mm"])
    assert {"median_s", "label_s", "split_s", "mesh_s", "describe_s", "total_s"} <= set(js["timings_s"])
    assert "versions" in js and "config" in js


def test_anisotropic_voxels_give_the_same_physical_volumes(tmp_path):
    cfg = load_config("paper").ct
    cfg.roundness = False
    vols = []
    for shape, sp in (((121, 161, 161), (0.6, 0.45, 0.45)), ((145, 145, 145), (0.5, 0.5, 0.5))):
        vol, sp_, truth = make_phantom(shape, sp, n_blocks=4, seed=4, size_range_mm=(14.0, 22.0))
        segment_to_dir((vol, sp_), tmp_path / str(sp[0]), cfg=cfg)
        rows = _rows(tmp_path / str(sp[0]) / "blocks.csv")
        vols.append([float(rows[k]["volume_mm3"]) for k in _match_blocks(rows, truth)])
    assert len(vols[0]) == len(vols[1]) == 4
    assert np.allclose(vols[0], vols[1], rtol=0.03), vols


def test_cli_segment_and_errors(tmp_path, capsys):
    from srmyade.cli import main

    vol, sp, _truth = make_phantom((64, 64, 64), (1.0, 1.0, 1.0), n_blocks=2, n_pressed_pairs=0, seed=5,
                                   size_range_mm=(12.0, 16.0), fracture_min_block_mm=100)
    np.save(tmp_path / "scan.npy", vol)
    rc = main(["-q", "ct", "segment", str(tmp_path / "scan.npy"), "--voxel-size", "1", "1", "1",
               "--out", str(tmp_path / "o")])
    assert rc == 0 and (tmp_path / "o" / "ct_summary.json").is_file()
    assert json.loads((tmp_path / "o" / "ct_summary.json").read_text())["n_blocks"] == 2
    rc = main(["-q", "ct", "segment", str(tmp_path / "scan.npy"), "--out", str(tmp_path / "o2")])
    assert rc == 1 and "--voxel-size" in capsys.readouterr().err


def test_array_without_voxel_size_is_rejected(tmp_path):
    with pytest.raises(InputError, match="voxel"):
        segment_to_dir((np.zeros((8, 8, 8)), None), tmp_path, cfg=load_config("paper").ct)


# ----------------------------------------------------------------------------- real scan (spam, GPL)
def _spam_data_dir() -> Path:
    """Fetch the spam 0.9.1 wheel (GPL; never vendored) into a cache and unpack its data folder."""
    cache = Path(os.environ.get("SRMYADE_CACHE", Path.home() / ".cache" / "srmyade")) / "spam-0.9.1"
    data = cache / "spam" / "data"
    if (data / "snow" / "snow.tif").is_file():
        return data
    cache.mkdir(parents=True, exist_ok=True)
    wheels = list(cache.glob("spam-0.9.1-*.whl"))
    if not wheels:
        try:
            r = subprocess.run([sys.executable, "-m", "pip", "download", "spam==0.9.1", "--no-deps",
                                "-d", str(cache), "-q"], capture_output=True, text=True, timeout=180)
        except (OSError, subprocess.TimeoutExpired) as exc:
            pytest.skip(f"cannot download spam==0.9.1 ({exc})")
        wheels = list(cache.glob("spam-0.9.1-*.whl"))
        if r.returncode != 0 or not wheels:
            pytest.skip(f"cannot download spam==0.9.1 (pip: {r.stderr.strip()[-200:]})")
    with zipfile.ZipFile(wheels[0]) as z:
        for name in z.namelist():
            if name.startswith("spam/data/") and name.endswith(".tif"):
                z.extract(name, cache)
    return data


def test_real_snow_scan(tmp_path):
    data = _spam_data_dir()
    # snow.tif carries no voxel size; 1 mm is assumed so that d_thr = 10 voxels (grains of ~10-30 voxels)
    vol, sp = read_scan(data / "snow" / "snow.tif", voxel_size_mm=(1.0, 1.0, 1.0))
    assert vol.shape == (100, 100, 100)
    cfg = load_config("paper").ct
    cfg.roundness = False
    s = segment_to_dir((vol[:48, :48, :48], sp), tmp_path, cfg=cfg)
    assert 0.3 < s["solid_fraction"] < 0.8                     # ice fraction of a snow sample
    assert 5 <= s["n_blocks"] <= 400
    assert s["block_voxel_fraction"] > 0.5 * s["solid_fraction"]  # most of the ice is in blocks
    assert s["block_voxel_fraction"] <= s["solid_fraction"] * 1.1
    assert s["mesh"]["all_watertight"]
    assert not s["container_found"]
