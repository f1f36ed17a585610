"""The whole pipeline on a tiny config: every stage runs, a re-run skips all, a DST change re-runs
only the runs and the report."""
from __future__ import annotations

import json

import pandas as pd
import pytest

from srmyade import __version__
from srmyade.config import load_config
from srmyade.pipeline import run_pipeline

TINY = {
    "base": "demo",
    "name": "tiny",
    "seed": 3,
    "box": {"diameter_mm": 80.0, "height_mm": 60.0, "split_height_mm": 30.0},
    "sh": {"degree": 8, "library": "builtin:vcctl"},
    "generation": {"gradation": [{"d_min_mm": 16.0, "d_max_mm": 24.0, "vbp_pct": 12.0}],
                   "grid_lmax": 12},
    "fractures": {"block_size_range_mm": [20.0, 24.0]},
    "soil": {"radius_mm": [3.0, 3.2]},
    "sample": {"vbp_pct": 12.0},
    "dst": {"normal_stresses_kpa": [100.0, 200.0], "variants": ["intact"], "shear_strain": 0.02,
            "record_interval_mm": 0.2, "rotation_snapshots_mm": [], "threads": 1, "jobs": 2},
}


def _installed_yade_version() -> str:
    """The version ``yade --version`` prints (e.g. 2023.02a), independently of the run scripts."""
    import re
    import subprocess

    out = subprocess.run(["yade", "--version"], capture_output=True, text=True, timeout=120)
    m = re.search(r"(\d{4}\.\d{2}[a-z]?)", out.stdout + out.stderr)
    assert m, out.stdout + out.stderr
    return m.group(1)


def _stages(out):
    return json.loads((out / "pipeline.json").read_text())["stages"]


@pytest.mark.yade
@pytest.mark.slow
def test_pipeline_end_to_end_and_skipping(tmp_path):
    out = tmp_path / "out"
    cfg = load_config(TINY)
    quiet = lambda msg: None  # noqa: E731
    run_pipeline(cfg, out, echo=quiet)
    st = _stages(out)
    runs = ["runs/intact_100kpa", "runs/intact_200kpa"]
    assert all(st[k]["status"] == "run" for k in ["library", "generate", "sample", *runs, "report"])
    # CPU time per stage (the sample stage's includes its YADE balancing, a finished child)
    assert all(0 < st[k]["cpu_time_s"] for k in ["generate", "sample"])
    assert st["generate"]["cpu_time_s"] <= 2 * st["generate"]["wall_time_s"] + 1.0
    assert all("cpu_time_s" not in st[k] for k in runs)  # parallel YADE runs: not split per run
    for k in runs:
        summ = json.loads((out / k / "summary.json").read_text())
        assert summ["status"] == "ok", summ
        ts = pd.read_csv(out / k / "timeseries.csv")
        assert ts["shear_disp_mm"].max() == pytest.approx(0.02 * 80.0, rel=0.05)
    strength = pd.read_csv(out / "report" / "strength.csv")
    assert list(strength["variant"]) == ["intact"] and int(strength["n_tests"][0]) == 2
    assert (out / "report" / "report.html").stat().st_size > 10_000
    # the report sets each run's wall time against the estimate made at export
    page = (out / "report" / "report.html").read_text(encoding="utf-8")
    assert "wall / estimate" in page
    for k in runs:
        summ = json.loads((out / k / "summary.json").read_text())
        est = json.loads((out / k / "estimate.json").read_text())
        assert f"<td>{summ['wall_time_s'] / est['wall_time_s']:.2f}</td>" in page
        # the versions and seed that made the run: YADE's own version string, the config's seed
        assert summ["yade_version"] == _installed_yade_version()
        # provenance row: ... created, seed, srmyade, yade, steps ...
        assert (f"<td>{TINY['seed']}</td><td>{__version__}</td><td>{summ['yade_version']}</td>"
                f"<td>{summ['steps']}</td>") in page

    # same config again: nothing re-done
    run_pipeline(cfg, out, echo=quiet)
    st2 = _stages(out)
    assert all(v["status"] == "skipped" for k, v in st2.items() if isinstance(v, dict)), st2
    assert st2["sample"]["cpu_time_s"] == 0.0

    # a DST parameter changed: only the runs and the report re-run
    cfg3 = load_config(dict(TINY, dst=dict(TINY["dst"], record_interval_mm=0.4)))
    run_pipeline(cfg3, out, echo=quiet)
    st3 = _stages(out)
    assert [st3[k]["status"] for k in ("library", "generate", "sample")] == ["skipped"] * 3
    assert all(st3[k]["status"] == "run" for k in [*runs, "report"])
    ts = pd.read_csv(out / runs[0] / "timeseries.csv")
    assert ts["shear_disp_mm"].diff().dropna().median() == pytest.approx(0.4, rel=0.1)


def test_soil_only_pipeline_skips_library_and_generate(tmp_path, monkeypatch):
    """sample.kind soil: no blocks, so neither the SH library nor the block generation runs;
    the sample stage builds the soil-only box (the DST batch is stubbed: its runs are not the
    point here)."""
    import srmyade.pipeline as pl

    ran = []
    monkeypatch.setattr(pl, "run_dst_batch", lambda dirs, **kw: ran.extend(dirs) or {})
    cfg = load_config(dict(TINY, sample={"kind": "soil", "vbp_pct": 12.0},
                           soil={"radius_mm": [2.88, 3.0]},  # r_min/r_max 0.96: the cached template
                           dst=dict(TINY["dst"], variants=["soil"])))
    out = tmp_path / "soil"
    lines = []
    run_pipeline(cfg, out, echo=lines.append)
    st = _stages(out)
    assert "library" not in st and "generate" not in st
    assert not (out / "library").exists() and not (out / "generate").exists()
    assert any("skipped: sample.kind soil" in ln for ln in lines)
    meta = json.loads((out / "sample" / "sample.json").read_text())
    assert meta["counts"]["n_block_balls"] == 0 and meta["counts"]["n_soil_balls"] > 0
    assert [d.name for d in ran] == ["soil_100kpa", "soil_200kpa"]
    # every run's cost estimate is written at export and printed before the batch starts
    from srmyade.run.estimate import estimate_run

    for d in ran:
        est = json.loads((d / "estimate.json").read_text())
        assert est == pytest.approx(estimate_run(d, threads=cfg.dst.threads))
        assert est["n_balls"] == meta["counts"]["n_soil_balls"]
        assert any(ln.startswith(f"[runs] {d.name} estimate: {est['n_balls']} balls, dt ")
                   for ln in lines), lines
