"""CLI verbs ``srmyade pipeline CONFIG`` and ``srmyade demo``."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from srmyade.cli import add_common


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
                                   "the three variants at two normal stresses, and the report. "
                                   "About 10 minutes on 2 cores.")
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
    from srmyade.pipeline import run_pipeline, stage_table

    t0 = time.monotonic()
    res = run_pipeline(cfg, args.out, force=args.force, jobs=args.jobs, scheduler=args.scheduler,
                       scan=scan, phantom=phantom)
    print(stage_table(res))
    failed = [k for k, v in res["stages"].items() if isinstance(v, dict) and v.get("status") == "failed"]
    print(f"done in {time.monotonic() - t0:.0f} s; outputs in {Path(args.out).resolve()}")
    if Path(res["report"]).exists():
        print(f"report: {Path(res['report']).resolve()}")
    if failed:
        print(f"{len(failed)} stage(s) failed: {', '.join(failed)} (see pipeline.json and the run logs)",
              file=sys.stderr)
        return 1
    return 0


def _pipeline(args: argparse.Namespace) -> int:
    from srmyade.config import load_config

    cfg = load_config(args.config, overrides={"seed": args.seed} if args.seed is not None else None)
    return _run(cfg, args, phantom=False, scan=args.scan)


def _demo(args: argparse.Namespace) -> int:
    from srmyade.config import load_config

    cfg = load_config("demo", overrides={"seed": args.seed} if args.seed is not None else None)
    return _run(cfg, args, phantom=True)
