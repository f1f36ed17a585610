"""CLI verbs ``srmyade build CONFIG``, ``srmyade pipeline CONFIG`` and ``srmyade demo``: the
verbs that chain stages (build = generate if needed -> pack -> YADE balancing)."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from srmyade.cli import add_common


def register_build(sub: argparse._SubParsersAction) -> None:
    """Add the ``build`` verb (``srmyade build CONFIG --out DIR [--generated DIR] [--no-balance]``)."""
    p = sub.add_parser(
        "build", help="ball models and the S-RM sample in the shear box",
        description="Block ball models (template packing cut by each block, fracture voids, "
                    "bonds), random placement in the cylindrical box to the target VBP, soil "
                    "balls with the Eq. 20 overlap threshold chosen for the target porosity, and "
                    "an optional YADE balancing. Writes sample.npz, sample.json, sample.png, "
                    "porosity_curve.png. Runs `generate` first into OUT/generate when no "
                    "--generated directory is given.")
    p.add_argument("config", metavar="CONFIG", help="config YAML, or a preset name (paper, demo)")
    add_common(p, out=True, seed=True, out_default="sample")
    p.add_argument("--generated", default=None, metavar="DIR",
                   help="directory (or generated.npz) written by `srmyade generate`")
    p.add_argument("--no-balance", action="store_true", help="skip the YADE relaxation")
    p.set_defaults(func=_build)


def _build(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.generate import generate, load_generated
    from srmyade.pack import build_sample
    from srmyade.run.balance import balance_sample

    cfg = load_config(args.config)
    out = Path(args.out)
    if cfg.sample.kind == "soil":  # a soil-only box (docs/pack.md): no blocks to generate
        gs = None
    elif args.generated:
        gs = load_generated(args.generated)
    else:
        from srmyade.sh import load_library

        gs = generate(cfg, load_library(cfg.sh.library), out / "generate", seed=args.seed)
    path = build_sample(cfg, gs, out, seed=args.seed,
                        balance=None if args.no_balance else balance_sample)
    print(f"srmyade build: sample -> {path} (sample.json, sample.png, porosity_curve.png in {out}/)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``pipeline`` and ``demo`` verbs."""
    p = sub.add_parser("pipeline", help="every stage of a config, skipping unchanged ones",
                       description="CT (if a scan is given) -> SH library -> generation -> sample -> "
                                   "DST runs for every (variant, normal stress) -> analysis and report. "
                                   "Stages whose inputs are unchanged are skipped (pipeline.json).")
    p.add_argument("config", help="config YAML, or a preset name (paper, demo)")
    add_common(p, out_default="srmyade-out")
    _shared(p)
    p.add_argument("--scan", default=None, help="CT scan (overrides ct.scan of the config)")
    p.set_defaults(func=_pipeline)
    d = sub.add_parser("demo", help="the whole pipeline on the embedded demo",
                       description="The embedded demo: a CT phantom with a few blocks and fractures, "
                                   "its SH library, generated blocks and fractures, a small shear box, "
                                   "the three variants at three normal stresses, and the report. "
                                   "A few minutes on 2 cores (docs/demo.md).")
    add_common(d, out_default="demo-out")
    _shared(d)
    d.set_defaults(func=_demo)


def _shared(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=None, help="random seed (default: from the config)")
    p.add_argument("--force", action="append", default=[], metavar="STAGE",
                   help="redo this stage even if unchanged (ct, library, generate, sample, runs, "
                        "report, or one run such as fractured_100kpa); repeatable")
    p.add_argument("--jobs", type=int, default=None, help="DST runs at once (default: dst.jobs)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run the DST runs on a Dask distributed scheduler")


def _run(cfg, args, *, phantom: bool, scan=None) -> int:
    from srmyade.config import materials_profile_label
    from srmyade.pipeline import run_pipeline, stage_table

    t0 = time.monotonic()
    res = run_pipeline(cfg, args.out, force=args.force, jobs=args.jobs, scheduler=args.scheduler,
                       scan=scan, phantom=phantom)
    print(stage_table(res))
    failed = [k for k, v in res["stages"].items() if isinstance(v, dict) and v.get("status") == "failed"]
    print(f"done in {time.monotonic() - t0:.0f} s; outputs in {Path(args.out).resolve()}")
    table = strength_summary(Path(res["report"]).parent / "strength.csv")
    if table:
        print(table)
        print(f"materials profile: {materials_profile_label(cfg.materials)}"
              + (" (Table 3/4 numbers mapped to YADE, not calibrated)" if cfg.materials.profile == "table3" else ""))
    if Path(res["report"]).exists():
        print(f"report: {Path(res['report']).resolve()}")
    if failed:
        print(f"{len(failed)} stage(s) failed: {', '.join(failed)} (see pipeline.json and the run logs)",
              file=sys.stderr)
        return 1
    return 0


def strength_summary(path: Path) -> str:
    """The c and φ table of ``strength.csv`` for the terminal ('' if there is none).

    One row per variant: c and φ with their confidence intervals, r², tests, and how many of
    them were end values (τ still rising when the test ended).
    """
    import pandas as pd

    if not Path(path).is_file():
        return ""
    df = pd.read_csv(path)
    if df.empty:
        return ""

    def ci(lo, hi):
        return "" if pd.isna(lo) else f"[{lo:.1f}, {hi:.1f}]"

    rows = [("variant", "c (kPa)", "c CI", "φ (°)", "φ CI", "r²", "tests", "end values")]
    for r in df.itertuples():
        rows.append((str(r.variant), f"{r.cohesion_kpa:.1f}",
                     ci(r.cohesion_ci_low_kpa, r.cohesion_ci_high_kpa), f"{r.friction_angle_deg:.1f}",
                     ci(r.friction_angle_ci_low_deg, r.friction_angle_ci_high_deg), f"{r.r2:.3f}",
                     str(r.n_tests), str(getattr(r, "n_peak_at_end", 0))))
    w = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(f"{c:>{w[i]}}" if i else f"{c:<{w[i]}}" for i, c in enumerate(row)) for row in rows]
    return "Mohr-Coulomb strength (peak τ = c + σ tan φ):\n" + "\n".join(lines)


def _pipeline(args: argparse.Namespace) -> int:
    from srmyade.config import load_config

    cfg = load_config(args.config, overrides={"seed": args.seed} if args.seed is not None else None)
    return _run(cfg, args, phantom=False, scan=args.scan)


def _demo(args: argparse.Namespace) -> int:
    from srmyade.config import load_config

    cfg = load_config("demo", overrides={"seed": args.seed} if args.seed is not None else None)
    return _run(cfg, args, phantom=True)
