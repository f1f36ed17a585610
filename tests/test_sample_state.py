"""The sample's state (soil protocol, porosity under both definitions, locked-in stress; issue 17)
travels from sample.json into every run's spec.json and into the report."""
from __future__ import annotations

import json

import pytest

from srmyade.config import load_config
from srmyade.post import analyze, write_synthetic_run
from srmyade.run.export import export_dst
from srmyade.run.synthetic import make_test_sample

STATE = {"soil_protocol": "compacted", "porosity": 0.4512, "porosity_paper": 0.4498,
         "locked_in_mean_stress_kpa": 4.66}


def test_export_copies_the_sample_state(tmp_path):
    sample = make_test_sample(tmp_path / "s")
    (sample.parent if sample.suffix == ".npz" else sample).joinpath("sample.json").write_text(
        json.dumps(dict(STATE, porosity_balls=0.4498, counts={})))
    run = export_dst(sample, tmp_path / "r", variant="soil", normal_stress_kpa=100,
                     cfg=load_config("demo"))
    spec = json.loads((run / "spec.json").read_text())
    assert spec["sample_stats"]["sample_state"] == STATE


def test_older_or_hand_made_samples_say_so(tmp_path):
    sample = make_test_sample(tmp_path / "s")  # no sample.json
    run = export_dst(sample, tmp_path / "r", variant="soil", normal_stress_kpa=100,
                     cfg=load_config("demo"))
    assert json.loads((run / "spec.json").read_text())["sample_stats"]["sample_state"] is None
    d = sample.parent if sample.suffix == ".npz" else sample
    d.joinpath("sample.json").write_text(json.dumps({"porosity": 0.48, "porosity_balls": 0.47}))
    run = export_dst(sample, tmp_path / "r2", variant="soil", normal_stress_kpa=100,
                     cfg=load_config("demo"))
    st = json.loads((run / "spec.json").read_text())["sample_stats"]["sample_state"]
    assert st == {"soil_protocol": None, "porosity": 0.48, "porosity_paper": 0.47,
                  "locked_in_mean_stress_kpa": None}


@pytest.mark.parametrize("with_state", [True, False])
def test_report_names_the_sample_state(tmp_path, with_state):
    runs = []
    for s in (100.0, 200.0, 300.0):
        d = write_synthetic_run(tmp_path / "runs", variant="fractured", normal_stress_kpa=s,
                                total_disp_mm=8.0, record_mm=0.2)
        if with_state:
            spec = json.loads((d / "spec.json").read_text())
            spec.setdefault("sample_stats", {})["sample_state"] = STATE
            (d / "spec.json").write_text(json.dumps(spec))
        runs.append(d)
    analyze(runs, tmp_path / "rep", cfg=load_config("paper", overrides={"post": {"dpi": 60}}))
    html = (tmp_path / "rep" / "report.html").read_text(encoding="utf-8")
    if with_state:
        assert "protocol <b>compacted</b>" in html
        assert "0.451" in html and "0.450" in html and "4.7 kPa" in html
    else:
        assert "<b>Sample</b>" not in html
