"""Shared helpers of the DST benchmarks (issue 12, benchmarks 3-6): a small soil sample, one run."""
from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

from srmyade.config import load_config
from srmyade.run import export_dst
from srmyade.run.synthetic import make_test_sample
from srmyade.run.yade_runner import run_yade

THREADS = int(os.environ.get("SRMYADE_BENCH_THREADS", "1"))


def workdir(name: str) -> Path:
    """A fresh directory under $SRMYADE_BENCH_DIR (default: a temp dir)."""
    base = Path(os.environ.get("SRMYADE_BENCH_DIR", tempfile.gettempdir())) / "srmyade_bench" / name
    base.mkdir(parents=True, exist_ok=True)
    return base


def sample(out: Path, *, diameter=0.06, height=0.04, soil_radius=(0.0024, 0.0025), blocks=None,
           seed=1) -> Path:
    """Write (once) a synthetic sample and return its directory."""
    d = out / f"sample_{diameter * 1e3:.0f}x{height * 1e3:.0f}_{len(blocks or [])}b"
    if not (d / "sample.npz").exists():
        make_test_sample(d, diameter=diameter, height=height, soil_radius=soil_radius,
                         blocks=blocks, block_ball_radius=0.002, seed=seed)
    return d


def run(sample_dir: Path, run_dir: Path, *, variant="soil", stress=100.0, dst=None, numerics=None,
        threads=THREADS) -> dict:
    """Export + run one DST; return the summary with ``wall_s`` (runner wall time) added."""
    over = {"record_interval_mm": 0.1, "shear_strain": 0.04}
    over.update(dst or {})
    rd = export_dst(sample_dir, run_dir, variant=variant, normal_stress_kpa=stress,
                    cfg=load_config("paper", overrides={"dst": over}))
    if numerics:
        spec = json.loads((rd / "spec.json").read_text())
        spec["numerics"].update(numerics)
        (rd / "spec.json").write_text(json.dumps(spec))
    t0 = time.time()
    s = run_yade(rd, "run_dst.py", threads=threads, show_progress=False)
    s["wall_s"] = time.time() - t0
    return s


def table(rows: list[dict], cols: list[str]) -> str:
    """A plain-text (Markdown) table."""
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |")
    return "\n".join(out)


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
