"""``srmyade morph`` and describe_files: files in, morphology.csv out."""
from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pandas as pd
import pytest
import trimesh

from srmyade.errors import InputError
from srmyade.morphology.files import describe_files


def _parser():
    from srmyade.morphology import commands

    p = argparse.ArgumentParser()
    commands.register(p.add_subparsers(dest="command"))
    return p


def test_morph_verb_writes_csv_with_blocks_columns(tmp_path):
    src = tmp_path / "meshes"
    src.mkdir()
    # one box in metres (scaled ×1000 on load) and one sphere in PLY
    trimesh.creation.box((0.04, 0.02, 0.01)).export(src / "box.stl")
    trimesh.creation.icosphere(3, radius=0.01).export(src / "ball.ply")
    args = _parser().parse_args(["morph", str(src), "--scale", "1000", "--out", str(tmp_path / "out")])
    assert args.func(args) == 0
    df = pd.read_csv(tmp_path / "out" / "morphology.csv")
    for col in ("block_id", "D_mm", "la_mm", "lb_mm", "lc_mm", "EI", "FI", "form", "volume_mm3",
                "surface_mm2", "sphericity", "roundness", "n_fractures", "source", "r_ins_mm"):
        assert col in df.columns, col
    box = df[df.source.str.endswith("box.stl")].iloc[0]
    assert box.la_mm == pytest.approx(40.0, rel=1e-6)
    assert box.D_mm == pytest.approx(20.0, rel=1e-6)
    assert box.volume_mm3 == pytest.approx(8000.0, rel=1e-6)   # STL stores float32
    assert box.r_ins_mm == pytest.approx(5.0, rel=0.01)
    assert box.form == "blade"         # EI = 20/40 = 0.5, FI = 10/20 = 0.5
    ball = df[df.source.str.endswith("ball.ply")].iloc[0]
    assert ball.sphericity == pytest.approx(1.0, abs=0.02)
    assert df.notna().all().all()
    prov = json.loads((tmp_path / "out" / "morphology.json").read_text())
    assert prov["n_meshes"] == 2 and prov["scale"] == 1000


def test_describe_files_skips_roundness_and_names_bad_file(tmp_path):
    good = tmp_path / "good.obj"
    trimesh.creation.icosphere(2, radius=5.0).export(good)
    df = describe_files([good], tmp_path / "o", roundness=False)
    assert df.roundness.isna().all() and math.isfinite(df.sphericity[0])
    bad = tmp_path / "open.stl"
    m = trimesh.creation.icosphere(2, radius=5.0)
    m.update_faces(np.flatnonzero(m.triangles_center[:, 2] > 0))
    m.export(bad)
    with pytest.raises(InputError, match="open.stl"):
        describe_files([bad], tmp_path / "o2")
    with pytest.raises(InputError, match="no such file"):
        describe_files([tmp_path / "missing.stl"], tmp_path / "o3")
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(InputError, match="unsupported"):
        describe_files([tmp_path / "notes.txt"], tmp_path / "o4")
