"""Shared helpers of the DST benchmarks (issue 12, benchmarks 3-6): a small soil sample, one run,
and a sweep of one DST setting over a real sample's variants and stresses (benchmarks 7-8)."""
from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

import pandas as pd

from srmyade.config import load_config
from srmyade.pipeline import run_dst_batch, run_key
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


def metrics(run_dir: Path) -> dict:
    """Peak, displacement at peak, dilation, cracks, steps, wall time and the nominal and
    shear-band inertial numbers of a finished run (``summary.json`` + ``timeseries.csv``)."""
    s = json.loads((run_dir / "summary.json").read_text())
    ts = pd.read_csv(run_dir / "timeseries.csv") if (run_dir / "timeseries.csv").is_file() else None
    if s["status"] != "ok" or ts is None or ts.empty:
        return {"status": s["status"], "steps": s["steps"], "wall_s": s["wall_time_s"],
                "dt_s": s["timestep_s"], "peak_kpa": float("nan")}
    dv = ts["vertical_disp_mm"].to_numpy()
    return {"peak_kpa": s["peak_shear_stress_kpa"], "disp_peak_mm": s["shear_disp_at_peak_mm"],
            "peak_at_end": s.get("peak_at_end"), "contraction_mm": float(max(0.0, dv[0] - dv.min())),
            "dv_end_mm": float(dv[-1]), "cracks": s["cracks_tensile"] + s["cracks_shear"],
            "steps": s["steps"], "dt_s": s["timestep_s"], "wall_s": s["wall_time_s"],
            "v_m_s": s.get("shear_velocity_m_s"), "I_max": s.get("inertial_number_max"),
            "I_band_max": s.get("inertial_number_band_max"),
            "I_band_median": s.get("inertial_number_band_median"), "status": s["status"]}


def sweep(sample: Path, config: str, settings: dict, variants: list[str], stresses: list[float],
          out: Path, *, jobs: int = 2, reference: tuple | None = None) -> dict:
    """Export and run every (setting, variant, stress) DST of ``sample`` not already finished.

    Parameters
    ----------
    sample : Path
        A built sample directory (``sample.npz``).
    config : str
        Preset or config file the runs start from.
    settings : dict
        Setting key (a number or a label) -> ``dst`` overrides; each key's runs go to
        ``out / f"{key:g}"`` (or ``out / key``) ``/ <variant>_<stress>kpa``, one thread each.
    variants, stresses : list
        The DSTs of each setting.
    out : Path
        Where the run directories go; finished ones (``summary.json``) are not run again.
    jobs : int
        Runs at once.
    reference : (key, Path), optional
        Finished run directories named ``<variant>_<stress>kpa`` under Path that stand for the
        runs of setting ``key`` (e.g. a demo's ``runs/`` for the demo's own setting).

    Returns
    -------
    dict
        ``(key, variant, stress) -> run directory`` of every finished run.
    """
    todo, where = [], {}
    for key, over in settings.items():
        for v in variants:
            for s in stresses:
                ref = reference[1] / run_key(v, s) if reference and reference[0] == key else None
                if ref is not None and (ref / "summary.json").is_file():
                    where[(key, v, s)] = ref
                    continue
                cfg = load_config(config, overrides={"dst": dict(over, threads=1)})
                label = f"{key:g}" if isinstance(key, float) else str(key)
                d = out / label / run_key(v, s)
                if not (d / "summary.json").is_file():
                    export_dst(sample, d, variant=v, normal_stress_kpa=s, cfg=cfg, threads=1)
                    todo.append(d)
                where[(key, v, s)] = d
    if todo:
        for k, r in run_dst_batch(todo, jobs=jobs, threads=1).items():
            if r.get("status") != "ok":
                print(f"{k}: {r.get('status')} {str(r.get('error', ''))[:200]}")
    return {k: d for k, d in where.items() if (d / "summary.json").is_file()}
