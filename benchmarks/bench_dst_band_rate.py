"""Benchmark 8: shear rate against the shear band's inertial number and the peak (issue 18, item 4).

The nominal inertial number ``dst.inertial_number`` sets the shear velocity from v/H, the rate if
the whole height sheared. The band that actually shears is much thinner, so its own inertial
number (``inertial_number_band`` in ``timeseries.csv``: the steepest slab-to-slab velocity
gradient, its balls' mean diameter and the normal stress) is several times the nominal one.
This runs the same sample at several nominal I and prints, for each, the band's I (max and
median over the shear records), the peak and its error against the slowest rate, dilation,
cracks, steps and wall time. It then names

- the fastest nominal I whose peaks are all within ``--peak-tol-pct`` (2 %) of the slowest, and
  the band I that rate leaves,
- the fastest nominal I whose band I stays at or below ``--band-limit`` (1e-3) at every record,
  if any tested rate does, and the measured band/nominal ratio, from which the nominal I that
  would keep the band at the limit follows.

Run::

    python benchmarks/bench_dst_band_rate.py SAMPLE_DIR [--config demo]
        [--inertial-numbers 4e-3 2e-3 1e-3 5e-4] [--variants fractured] [--stresses 100 500]
        [--jobs 2] [--out DIR] [--reference-runs DIR]

``--reference-runs`` reuses finished run directories named ``<variant>_<stress>kpa`` (a demo's
``runs/``) for the config's own ``dst.inertial_number``.
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from bench_dst_common import metrics, sweep, table

from srmyade.config import load_config


def choose(rows: list[dict], *, peak_tol_pct: float, band_limit: float) -> dict:
    """The rate choices of the module docstring from the benchmark's rows.

    Parameters
    ----------
    rows : list of dict
        One per run: ``I_nominal``, ``peak_err_pct`` (against the slowest rate of its variant and
        stress), ``I_band_max``, ``I_max``.
    peak_tol_pct, band_limit : float
        The peak tolerance and the band inertial-number limit.

    Returns
    -------
    dict
        ``fastest_within_tol`` (nominal I, or None), ``band_max_there``, ``fastest_band_ok``
        (nominal I, or None), ``band_over_nominal`` (median over the runs of band I max /
        nominal I max), ``nominal_for_band_limit`` (band_limit / that ratio).
    """
    by_rate: dict[float, list[dict]] = {}
    for r in rows:
        by_rate.setdefault(r["I_nominal"], []).append(r)
    ok_peak = [i for i, rs in by_rate.items()
               if all(r.get("peak_err_pct") is not None and abs(r["peak_err_pct"]) <= peak_tol_pct
                      for r in rs)]
    ok_band = [i for i, rs in by_rate.items()
               if all(r.get("I_band_max") is not None and r["I_band_max"] <= band_limit for r in rs)]
    ratios = [r["I_band_max"] / r["I_max"] for r in rows if r.get("I_band_max") and r.get("I_max")]
    ratio = float(np.median(ratios)) if ratios else None
    best = max(ok_peak) if ok_peak else None
    there = [r["I_band_max"] for r in by_rate.get(best, []) if r.get("I_band_max") is not None]
    return {"fastest_within_tol": best,
            "band_max_there": max(there) if there else None,
            "fastest_band_ok": max(ok_band) if ok_band else None,
            "band_over_nominal": ratio,
            "nominal_for_band_limit": band_limit / ratio if ratio else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sample", type=Path)
    ap.add_argument("--config", default="demo")
    ap.add_argument("--inertial-numbers", type=float, nargs="+", default=[4e-3, 2e-3, 1e-3, 5e-4])
    ap.add_argument("--variants", nargs="+", default=["fractured"])
    ap.add_argument("--stresses", type=float, nargs="+", default=[100.0, 500.0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--peak-tol-pct", type=float, default=2.0)
    ap.add_argument("--band-limit", type=float, default=1e-3)
    ap.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()) / "srmyade_bench" / "band_rate")
    ap.add_argument("--reference-runs", type=Path, default=None)
    args = ap.parse_args()
    own = load_config(args.config).dst.inertial_number
    settings = {i: {"inertial_number": i} for i in args.inertial_numbers}
    ref = (own, args.reference_runs) if args.reference_runs and own in settings else None
    if args.reference_runs and ref is None:
        print(f"--reference-runs ignored: the {args.config} config's own I = {own:g} is not among "
              "the tested inertial numbers")
    where = sweep(args.sample, args.config, settings, args.variants, args.stresses, args.out,
                  jobs=args.jobs, reference=ref)
    slowest = min(args.inertial_numbers)
    rows = []
    for (i, v, s), d in sorted(where.items(), key=lambda kv: (kv[0][1], kv[0][2], -kv[0][0])):
        m = dict(metrics(d), I_nominal=i, variant=v, stress_kpa=s)
        base = where.get((slowest, v, s))
        b = metrics(base) if base is not None else {}
        if m["status"] == "ok" and b.get("status") == "ok":
            m["peak_err_pct"] = 100 * (m["peak_kpa"] / b["peak_kpa"] - 1)
            m["cracks_slowest"] = b.get("cracks")
            m["step_ratio"] = m["steps"] / b["steps"]
        if m.get("I_band_max") and m.get("I_max"):
            m["band_over_nominal"] = m["I_band_max"] / m["I_max"]
        rows.append(m)
    print(f"shear rate vs band inertial number on {args.sample} ({args.config} preset), "
          f"1 thread per run, {args.jobs} at a time")
    print(table(rows, ["variant", "stress_kpa", "I_nominal", "v_m_s", "I_max", "I_band_median",
                       "I_band_max", "band_over_nominal", "peak_kpa", "peak_err_pct", "disp_peak_mm",
                       "contraction_mm", "dv_end_mm", "cracks", "cracks_slowest", "steps",
                       "step_ratio", "wall_s", "status"]))
    c = choose(rows, peak_tol_pct=args.peak_tol_pct, band_limit=args.band_limit)
    print(f"fastest nominal I with every peak within {args.peak_tol_pct:g} % of I = {slowest:g}: "
          f"{c['fastest_within_tol']} (band I max there {c['band_max_there']})")
    print(f"fastest nominal I with band I <= {args.band_limit:g} at every record: {c['fastest_band_ok']}")
    if c["band_over_nominal"]:
        print(f"band I / nominal I (median of the runs' maxima): {c['band_over_nominal']:.2f}; "
              f"a band I of {args.band_limit:g} needs a nominal I of {c['nominal_for_band_limit']:.2g}")


if __name__ == "__main__":
    main()
