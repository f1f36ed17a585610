"""The YADE balancing's time step: ``pwave`` (the smallest ball's P-wave step, clump members
included) against ``stiffness`` (YADE's GlobalStiffnessTimeStepper: each body's mass and contact
stiffness, a rigid clump as one body), on one config and one set of generated blocks.

Builds the config once per rule (``sample.balance_timestep``), each in its own directory with
the same block models (``block_models.npz`` of the first build is copied into the others), and
prints per rule: time step, YADE steps (growth and rest check), YADE wall time, the porosity
reached (a jammed compaction: its lowest, from ``compaction.json``), the locked-in mean stress,
the largest overlaps, and the ratios to the first rule.

Usage::

    python benchmarks/bench_balance_timestep.py CONFIG --generated GEN --out DIR
        [--rules pwave stiffness] [--seed N] [--target-porosity P] [--reuse]

``--reuse`` reads builds already in ``DIR/<rule>`` instead of building them again (wall times
are those of the runs that made them).
"""
from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from srmyade.config import load_config
from srmyade.generate import load_generated
from srmyade.pack import build_sample
from srmyade.pack.build import CompactionJammed
from srmyade.run.balance import balance_sample

try:
    from bench_dst_common import table
except ImportError:  # run from another directory
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_dst_common import table


def _record(out: Path) -> dict:
    """What one build left: sample.json, or compaction.json of a jammed compaction."""
    if (out / "sample.json").is_file():
        meta = json.loads((out / "sample.json").read_text())
        bal = meta["balance"]
        return {"porosity": meta["porosity_paper"], "jammed": False, "balance": bal,
                "locked_kpa": meta.get("locked_in_mean_stress_kpa"),
                "max_overlap": max(meta["max_overlap"].values())}
    rec = json.loads((out / "compaction.json").read_text())
    return {"porosity": rec["porosity_lowest_reached"], "jammed": True, "balance": rec["balance"],
            "locked_kpa": None, "max_overlap": rec["balance"].get("max_overlap")}


def build_once(cfg_path: str, rule: str, generated, out: Path, seed, models: Path | None,
               target: float | None = None) -> None:
    """Build ``cfg_path`` with ``sample.balance_timestep = rule`` (and ``soil.target_porosity =
    target`` if given) into ``out``; a jam is a result."""
    cfg = load_config(cfg_path)
    cfg.sample.balance_timestep = rule
    if target is not None:
        cfg.soil.target_porosity = target
    cfg.sample.compaction_check_advice = False  # the jam's porosity is the result, not the advice
    out.mkdir(parents=True, exist_ok=True)
    if models is not None and models.is_file() and not (out / models.name).exists():
        shutil.copy(models, out / models.name)
    try:
        build_sample(cfg, generated, out, seed=seed, balance=balance_sample)
    except CompactionJammed:
        pass


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config")
    ap.add_argument("--generated", required=True, help="`srmyade generate` output directory")
    ap.add_argument("--out", required=True)
    ap.add_argument("--rules", nargs="+", default=["pwave", "stiffness"], choices=["pwave", "stiffness"])
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--target-porosity", type=float, default=None,
                    help="override soil.target_porosity (below reach: the jam's porosity is the result)")
    ap.add_argument("--reuse", action="store_true", help="read builds already in OUT/<rule>")
    a = ap.parse_args()
    root = Path(a.out)
    gen = load_generated(a.generated)
    models = None
    rows, first = [], None
    for rule in a.rules:
        out = root / rule
        if not (a.reuse and ((out / "sample.json").is_file() or (out / "compaction.json").is_file())):
            build_once(a.config, rule, gen, out, a.seed, models, a.target_porosity)
        models = models or out / "block_models.npz"
        r = _record(out)
        b = r["balance"]
        steps = int(b.get("iterations_run") or b.get("grow_iterations") or b.get("iterations") or 0)
        wall = float(b["wall_time_s"])
        first = first or (steps, wall)
        rows.append({"rule": rule, "dt end (s)": f"{b['dt']:.3g}", "growth steps": b.get("grow_iterations", "-"),
                     "YADE steps": steps, "YADE wall (s)": f"{wall:.0f}",
                     "porosity": f"{r['porosity']:.4f}" + (" (jam)" if r["jammed"] else ""),
                     "locked-in (kPa)": "-" if r["locked_kpa"] is None else f"{r['locked_kpa']:.2f}",
                     "max overlap": "-" if r["max_overlap"] is None else f"{r['max_overlap']:.4f}",
                     "steps ratio": f"{first[0] / max(steps, 1):.2f}",
                     "wall ratio": f"{first[1] / max(wall, 1e-9):.2f}"})
    print(table(rows, list(rows[0])))


if __name__ == "__main__":
    main()
