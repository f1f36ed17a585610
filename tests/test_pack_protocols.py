"""The soil protocols ``paper`` and ``compacted`` (soil.protocol, issue 17) on small boxes:
what each reaches, what it leaves (locked-in stress against an independent contact-force sum,
overlaps), and the compaction's failure message and advice."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
from scipy.spatial import cKDTree
from test_pack_assembly import _blocks_for, _cfg, _sphere_set

from srmyade.pack import build_sample, load_sample
from srmyade.pack.build import CompactionJammed
from srmyade.pack.threshold import PorosityUnreachable
from srmyade.run.balance import balance_sample
from srmyade.run.materials import young_from_pfc

pytestmark = pytest.mark.yade


def _small(protocol: str, porosity: float):
    cfg = _cfg(100, 60, 15.0, (3.8, 4.0), porosity, 0.2)
    cfg.soil.protocol = protocol
    cfg.sample.balance_max_iter = 3000
    return cfg, _sphere_set(_blocks_for(cfg, 12, 16))


def _love_weber_mean_stress(pos, r, young, box_volume):
    """p = sum_c kn delta |l| / (3 V) of the ball-ball contacts (YADE's FrictPhys kn =
    2 E1 R1 E2 R2 / (E1 R1 + E2 R2), CundallStrack Fn = kn delta), written independently."""
    t = cKDTree(pos)
    p = t.query_pairs(2 * r.max(), output_type="ndarray")
    a, b = p[:, 0], p[:, 1]
    d = np.linalg.norm(pos[a] - pos[b], axis=1)
    delta = r[a] + r[b] - d
    m = delta > 0
    a, b, d, delta = a[m], b[m], d[m], delta[m]
    ka, kb = young[a] * r[a], young[b] * r[b]
    kn = 2 * ka * kb / (ka + kb)
    return float(np.sum(kn * delta * d) / (3 * box_volume))


def test_paper_protocol_reaches_the_target_on_ball_volumes_and_reports_the_locked_in_stress(tmp_path):
    cfg, gs = _small("paper", 0.40)  # the relaxed protocol cannot go below ~0.50 in this box
    build_sample(cfg, gs, tmp_path, seed=2, balance=balance_sample)
    meta = json.loads((tmp_path / "sample.json").read_text())
    s = load_sample(tmp_path)
    keep = ~s["ball_in_void"]
    v_box = np.pi / 4 * float(s["box_diameter"]) ** 2 * float(s["box_height"])
    one_ball = 4 / 3 * np.pi * (4.0e-3) ** 3 / v_box
    por = 1 - np.sum(4 / 3 * np.pi * s["ball_radius"][keep] ** 3) / v_box
    assert meta["soil_protocol"] == "paper"
    assert meta["porosity_paper"] == pytest.approx(por, abs=1e-12)
    assert abs(meta["porosity_paper"] - 0.40) <= one_ball + 1e-12
    assert 0 < meta["soil_threshold_pct"] < 100
    # overlaps left by Eq. 20 deletion: the union porosity is above the ball-volume one
    assert meta["porosity"] > meta["porosity_paper"] + 0.005
    assert meta["overlap"]["soil_block"]["p90"] > cfg.sample.max_overlap
    # the locked-in stress YADE reports is the contact-force sum of the final positions
    young = np.where(s["ball_owner"] < 0, young_from_pfc(cfg.materials.soil.young_mpa * 1e6),
                     meta["balance"]["young"])
    p = _love_weber_mean_stress(s["ball_pos"][keep], s["ball_radius"][keep], young[keep], v_box)
    assert meta["locked_in_mean_stress_kpa"] > 10.0  # far above a DST's confinement-free state
    assert meta["locked_in_mean_stress_kpa"] == pytest.approx(1e-3 * p, rel=0.02)
    assert meta["balance"]["mode"] == "paper"


def test_compacted_protocol_is_denser_than_relaxed_and_overlap_free(tmp_path):
    # relaxed: lowest overlap-free porosity 0.465 in this box (measured); compaction jams at 0.443
    cfg, gs = _small("compacted", 0.45)
    build_sample(cfg, gs, tmp_path, seed=2, balance=balance_sample)
    meta = json.loads((tmp_path / "sample.json").read_text())
    s = load_sample(tmp_path)
    assert meta["soil_protocol"] == "compacted"
    assert abs(meta["porosity_paper"] - 0.45) <= 0.002
    assert meta["porosity"] == pytest.approx(meta["porosity_paper"], abs=1e-3)  # no overlaps left
    for kind, v in meta["max_overlap"].items():
        assert v <= cfg.sample.max_overlap, kind
    assert meta["balance"]["alpha_reached"] == 1.0 and not meta["balance"]["jammed"]
    # the soil has its configured radii again
    soil = s["ball_owner"] < 0
    assert s["ball_radius"][soil].min() >= 3.8e-3 - 1e-12 and s["ball_radius"][soil].max() <= 4.0e-3 + 1e-12
    assert meta["locked_in_mean_stress_kpa"] <= 2 * cfg.sample.compaction_stress_kpa
    # the relaxed protocol cannot build this target in the same box
    cfg.soil.protocol = "relaxed"
    with pytest.raises(PorosityUnreachable, match=r"cannot be reached without overlaps"):
        build_sample(cfg, gs, tmp_path / "relaxed", seed=2, balance=False)


def test_compaction_below_reach_names_the_lowest_porosity_and_advice_builds(tmp_path,
                                                                            monkeypatch):
    cfg, gs = _small("compacted", 0.36)
    cfg.sample.compaction_patience = 15  # jammed sooner (the test's cost)
    import srmyade.pack.build as build_mod

    seen_before_advice = []
    original_advice = build_mod.advise_compaction

    def advice_spy(*args, **kwargs):  # the lowest porosity must be on disk before this runs
        seen_before_advice.append(json.loads((tmp_path / "a" / "compaction.json").read_text()))
        return original_advice(*args, **kwargs)

    monkeypatch.setattr(build_mod, "advise_compaction", advice_spy)
    with pytest.raises(CompactionJammed, match=r"0.360 cannot be reached by compaction") as e:
        build_sample(cfg, gs, tmp_path / "a", seed=2, balance=balance_sample)
    msg = str(e.value)
    lowest = float(re.search(r"porosity (0\.\d+)\. ", msg).group(1))
    advice = float(re.search(r"soil.target_porosity >= (0\.\d+)", msg).group(1))
    assert 0.36 < lowest < advice <= lowest + 0.005 * 5 + 1e-9
    rec = json.loads((tmp_path / "a" / "compaction.json").read_text())
    assert rec["porosity_lowest_reached"] == pytest.approx(e.value.lowest)
    assert rec["advice_status"] == "checked" and rec["porosity_advised"] == pytest.approx(advice)
    assert [r["advice_status"] for r in seen_before_advice] == ["checking"]
    assert seen_before_advice[0]["porosity_lowest_reached"] == pytest.approx(e.value.lowest)
    assert seen_before_advice[0]["porosity_advised"] is None
    assert [s["stage"] for s in rec["stages"]][-1] == "compaction_advice"
    assert not (tmp_path / "a" / "sample.npz").exists()
    cfg.soil.target_porosity = advice
    build_sample(cfg, gs, tmp_path / "b", seed=2, balance=balance_sample)
    meta = json.loads((tmp_path / "b" / "sample.json").read_text())
    assert abs(meta["porosity_paper"] - advice) <= 0.002


def test_compaction_below_reach_without_the_advice_check_reports_the_lowest_only(tmp_path):
    # a paper-scale box: each advice check is another compaction of hours (compaction_check_advice)
    cfg, gs = _small("compacted", 0.36)
    cfg.sample.compaction_patience = 15
    cfg.sample.compaction_check_advice = False
    with pytest.raises(CompactionJammed, match=r"not checked: sample.compaction_check_advice is false") as e:
        build_sample(cfg, gs, tmp_path, seed=2, balance=balance_sample)
    lowest = float(re.search(r"porosity (0\.\d+)\. ", str(e.value)).group(1))
    first = float(re.search(r"soil.target_porosity >= (0\.\d+)", str(e.value)).group(1))
    assert 0.36 < lowest < first <= lowest + 2 * 0.005 + 1e-9  # the 0.005 grid step above lowest + 0.005
    rec = json.loads((tmp_path / "compaction.json").read_text())
    assert rec["advice_status"] == "not checked" and rec["porosity_advised"] is None
    assert rec["porosity_lowest_reached"] == pytest.approx(e.value.lowest)
    assert not (tmp_path / "balance_advice").exists()
