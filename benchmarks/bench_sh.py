"""Benchmark: SH fit + reconstruct + descriptors per block at n = 25 (time and error), and the
throughput of the calls the generation and packing stages make (evaluate_radius, contains,
reconstruct_mesh, normalise).

Blocks: the three scanned stones of ../shared/data/eesd-stones (metres -> mm) and 4 NIST/VCCTL
aggregates (their own degree-25 series reconstructed finely, then fitted back).

Usage: python benchmarks/bench_sh.py [--degree 25] [--repeat 3]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"


def _best(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--degree", type=int, default=25)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    from srmyade.morphology import describe_mesh
    from srmyade.sh import (
        contains,
        evaluate_radius,
        fit_mesh,
        load_mesh,
        normalise,
        read_anm,
        reconstruct_mesh,
        series_volume,
    )

    n = args.degree
    blocks = [(p.stem, load_mesh(p, scale=1000.0)) for p in sorted((DATA / "eesd-stones").glob("*.stl"))]
    for f in sorted((DATA / "vcctl-aggregates" / "MA118AB-3-coarse").glob("*.dat"))[:4]:
        blocks.append((f.stem[-9:], reconstruct_mesh(read_anm(f, degree=n), lmax_grid=4 * n)))

    print(f"SH pipeline per block at n = {n} (best of {args.repeat}; reconstruction grid 2n)")
    hdr = ("block", "faces", "star %", "fit s", "recon s", "descr s", "total s",
           "E_EI %", "E_FI %", "E_Sp %", "E_R %", "E_V %")
    print(" | ".join(f"{h:>9}" for h in hdr))
    rows = []
    for name, mesh in blocks:
        ref = describe_mesh(mesh)
        t_fit, fit = _best(lambda mesh=mesh: fit_mesh(mesh, n), args.repeat)
        t_rec, rec = _best(lambda fit=fit: reconstruct_mesh(fit.coeffs), args.repeat)
        t_desc, d = _best(lambda rec=rec: describe_mesh(rec), 1)
        e = [abs(d[k] - ref[k]) / abs(ref[k]) * 100 for k in ("EI", "FI", "sphericity", "roundness", "volume_mm3")]
        row = (name, len(mesh.faces), 100 * fit.star_fraction, t_fit, t_rec, t_desc, t_fit + t_rec + t_desc, *e)
        rows.append(row)
        print(" | ".join(f"{v:>9}" if isinstance(v, str) else f"{v:9.0f}" if i == 1 else f"{v:9.3g}"
                         for i, v in enumerate(row)))
    tot = np.array([r[6] for r in rows])
    print(f"mean total per block {tot.mean():.2f} s (fit {np.mean([r[3] for r in rows]):.3f}, "
          f"reconstruct {np.mean([r[4] for r in rows]):.4f}, descriptors {np.mean([r[5] for r in rows]):.2f})")

    print("\nThroughput of the calls used downstream")
    c = read_anm(sorted((DATA / "vcctl-aggregates" / "MA118AB-3-coarse").glob("*.dat"))[0], degree=n)
    rng = np.random.default_rng(0)
    pts = rng.uniform(-25, 25, size=(100_000, 3))
    th, ph = rng.uniform(0, np.pi, 100_000), rng.uniform(0, 2 * np.pi, 100_000)
    t_ev, _ = _best(lambda: evaluate_radius(c, th, ph), args.repeat)
    t_in, inside = _best(lambda: contains(c, pts), args.repeat)
    print(f"evaluate_radius 1e5 directions: {t_ev:.3f} s ({1e5 / t_ev:.3g} /s)")
    print(f"contains 1e5 points (box 2x extent, {100 * inside.mean():.1f} % inside): {t_in:.3f} s "
          f"({1e5 / t_in:.3g} /s); Monte-Carlo volume / series volume = "
          f"{inside.mean() * 50 ** 3 / series_volume(c):.4f}")
    for L in (2 * n, 4 * n):
        reconstruct_mesh(c, lmax_grid=L)
        t_r, m = _best(lambda L=L: reconstruct_mesh(c, lmax_grid=L), args.repeat)
        print(f"reconstruct_mesh lmax_grid={L}: {t_r * 1e3:.1f} ms, {len(m.faces)} faces, watertight "
              f"{m.is_watertight}, volume / series volume - 1 = {m.volume / series_volume(c) - 1:+.2e}")
    t_n, _ = _best(lambda: normalise(c), 1)
    t_n2, _ = _best(lambda: normalise(c, recentre=False), 1)
    t_v, _ = _best(lambda: series_volume(c), args.repeat)
    print(f"normalise (recentre by re-sampling): {t_n:.2f} s; recentre=False: {t_n2:.2f} s; "
          f"series_volume: {t_v * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
