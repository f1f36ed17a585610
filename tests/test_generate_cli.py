"""`srmyade generate` verb: a tiny run through the CLI, and one-line errors on bad input."""
from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from srmyade.cli import main


@pytest.fixture(scope="module")
def lib_path(tmp_path_factory):
    from srmyade.sh import build_library, fit_radius_grid
    from srmyade.sh.fit import dh_colatitudes

    L = 18
    th = dh_colatitudes(L)
    ph = np.pi * np.arange(2 * len(th)) / len(th)
    T, P = np.meshgrid(th, ph, indexing="ij")
    shapes = []
    for a, b, c in ((9.0, 12.0, 16.0), (8.0, 11.0, 17.0), (10.0, 12.5, 15.0)):
        d = np.stack([np.sin(T) * np.cos(P) / a, np.sin(T) * np.sin(P) / b, np.cos(T) / c], -1)
        r = 1.0 / np.linalg.norm(d, axis=-1)
        r *= 1 + 0.08 * np.cos(3 * P) * np.sin(T) ** 3   # a little less spherical than an ellipsoid
        shapes.append(fit_radius_grid(r, 6))
    lib = build_library(shapes, ["a", "b", "c"], degree=6, roundness=False, lmax_grid=8)
    out = tmp_path_factory.mktemp("lib")
    lib.save(out)
    return out


def _config(tmp_path, **bounds):
    cfg = {"base": "demo", "seed": 5, "sh": {"degree": 6},
           "box": {"diameter_mm": 80.0, "height_mm": 50.0, "split_height_mm": 25.0},
           "bounds": {"use_roundness": False, "use_sphericity": False, **bounds},
           "generation": {"grid_lmax": 8, "batch_size": 4, "pilot_candidates": 20,
                          "gradation": [{"d_min_mm": 15.0, "d_max_mm": 20.0, "vbp_pct": 2.0,
                                         "count": None},
                                        {"d_min_mm": 40.0, "d_max_mm": 42.0, "vbp_pct": 12.0,
                                         "count": None}]}}
    p = tmp_path / "cfg.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def test_cli_generate_writes_outputs(tmp_path, lib_path, capsys):
    out = tmp_path / "gen"
    rc = main(["-q", "generate", str(_config(tmp_path)), "--out", str(out), "--library",
               str(lib_path), "--jobs", "1"])
    assert rc == 0
    assert "blocks" in capsys.readouterr().out
    s = json.loads((out / "generation_summary.json").read_text())
    assert s["seed"] == 5 and s["n_blocks"] > 0 and s["config"]["sh"]["degree"] == 6
    assert s["skips"]["roundness_computed"] is False and s["skips"]["roundness_evaluations"] == 0
    assert s["fractures"]["blocks_in_range"] == sum(c["generated_count"] for c in s["classes"][1:])
    assert s["fractures"]["blocks_skipped_out_of_range"] == s["classes"][0]["generated_count"]
    from srmyade.generate import load_generated
    gs = load_generated(out)
    assert gs.n_fractures == s["n_fractures"] > 0


def test_cli_bad_library_is_a_one_line_error(tmp_path, capsys):
    rc = main(["generate", "demo", "--out", str(tmp_path / "x"), "--library", str(tmp_path / "nope")])
    assert rc == 1
    err = capsys.readouterr().err
    assert "error" in err and "nope" in err and len(err.strip().splitlines()) == 1


def test_cli_impossible_bounds_report_statistics(tmp_path, lib_path, capsys):
    cfg = _config(tmp_path, la_over_D=[5.0, 6.0])
    rc = main(["generate", str(cfg), "--out", str(tmp_path / "y"), "--library", str(lib_path),
               "--jobs", "1"])
    assert rc == 1
    err = capsys.readouterr().err
    assert "candidates in a row" in err and "precheck rejections: la" in err
