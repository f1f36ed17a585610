"""Benchmark 1 (issue 12) / Fig. 10: SH degree n vs descriptor error (EI, FI, Sp, R) and time per
block, on the three scanned stones of ../shared/data/eesd-stones (metres -> mm).

Runs the same function as ``srmyade sh degree-study`` and prints, per degree, the mean and max over
the stones of each error and the mean time per block (fit + reconstruct + descriptors).

Usage: python benchmarks/bench_sh_degree.py [--degrees 1:30] [--out DIR]
       python benchmarks/bench_sh_degree.py --csv DIR/degree_study.csv   (summarise a finished run)
"""
from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
STONES = ROOT.parent / "shared" / "data" / "eesd-stones"


def summarise(table: pd.DataFrame, limits: dict) -> None:
    from srmyade.sh import smallest_degree

    cols = [c for c in ("E_EI_pct", "E_FI_pct", "E_Sp_pct", "E_R_pct", "E_V_pct") if c in table]
    g = table.groupby("degree")
    out = pd.concat({"mean": g[cols].mean(), "max": g[cols].max()}, axis=1)
    out.columns = [f"{a}_{b.replace('_pct', '')}" for a, b in out.columns]
    out["time_s"] = g["total_s"].mean()
    out["fit_s"] = g["fit_s"].mean()
    print(f"{table['mesh'].nunique()} blocks: " + ", ".join(table["mesh"].unique()))
    print(out.to_string(float_format=lambda v: f"{v:7.2f}"))
    best = smallest_degree(table, {k: v for k, v in limits.items() if f"E_{k}_pct" in table})
    print("smallest degree meeting the limits " + str(limits) + ": " + str(best))
    per = {m: smallest_degree(t, {k: v for k, v in limits.items() if f"E_{k}_pct" in t})["all"]
           for m, t in table.groupby("mesh")}
    print("per block: " + str(per))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--degrees", default="1:30")
    ap.add_argument("--out", default="bench_sh_degree_out")
    ap.add_argument("--csv", default=None, help="summarise an existing degree_study.csv instead")
    args = ap.parse_args()

    from srmyade.sh import degree_study
    from srmyade.sh.commands import parse_degrees
    from srmyade.sh.degree_study import PAPER_LIMITS_PCT

    if args.csv:
        table = pd.read_csv(args.csv)
    else:
        table, _ = degree_study(sorted(STONES.glob("*.stl")), degrees=parse_degrees(args.degrees),
                                out_dir=args.out, mesh_scale=1000.0)
    summarise(table, PAPER_LIMITS_PCT)


if __name__ == "__main__":
    main()
