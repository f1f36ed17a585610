"""``srmyade analyze RUN_DIR... --out DIR [--lab-csv FILE] [--config CONFIG]``."""
from __future__ import annotations

import argparse


def register(subparsers) -> None:
    """Add the ``analyze`` verb."""
    from srmyade.cli import add_common

    p = subparsers.add_parser(
        "analyze", help="curves, Mohr-Coulomb, cracks, band, report",
        description="Analyse direct shear run directories: peak/residual/dilation/stages per run, "
                    "Mohr-Coulomb c and phi per variant (strength.csv), localisation band from "
                    "rotation snapshots, PNG figures (Figs. 16-19) and a self-contained report.html.")
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="run directories (srmyade run dst)")
    add_common(p, out_default="report")
    p.add_argument("--lab-csv", default=None, metavar="FILE",
                   help="lab curves to overlay: columns normal_stress_kpa, shear_disp_mm, "
                        "shear_stress_kpa (optional vertical_disp_mm)")
    p.add_argument("--config", default=None, metavar="CONFIG",
                   help="config YAML or preset for the post section (default: paper)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.post.analyze import analyze

    cfg = load_config(args.config) if args.config else load_config("paper")
    res = analyze(args.run_dirs, args.out, lab_csv=args.lab_csv, cfg=cfg)
    n_bad = sum(1 for m in res["runs"] if not m["complete"])
    print(f"analysed {len(res['runs'])} run(s)" + (f" ({n_bad} incomplete)" if n_bad else "")
          + (f", skipped {len(res['skipped'])}" if res["skipped"] else ""))
    for s in res["strength"]:
        print(f"  {s['variant']}: c = {s['cohesion_kpa']:.1f} kPa, phi = {s['friction_angle_deg']:.1f} deg, "
              f"r2 = {s['r2']:.3f} ({s['n_tests']} tests)")
    print(f"report: {res['files']['report_html']}")
    print(f"tables: {res['files']['strength_csv']}, {res['files']['runs_csv']}, {res['files']['bands_csv']}")
    return 0
