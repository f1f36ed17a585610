"""Post-processing benchmark: band-thickness error, Mohr-Coulomb interval coverage, analyze time.

Run: ``python benchmarks/bench_post.py``. Prints three tables (see docs/benchmarks.md).
"""
from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from srmyade.post import analyze, band_thickness, fit_mohr_coulomb, write_synthetic_run


def band_error_table(seeds: int = 10) -> None:
    print("\n## band thickness: |measured - true| over", seeds, "random fields (30 000 balls, 400 mm high)")
    print(f"{'diameter mm':>11} {'true mm':>8} {'mean err mm':>11} {'max err mm':>10} {'max err / d':>11}")
    for dia in (2.0, 5.0, 10.0):
        for thick in (9.8, 13.2, 30.0):
            errs = []
            for s in range(seeds):
                rng = np.random.default_rng(s)
                z = rng.uniform(0, 400, 30000)
                rot = rng.normal(0, 0.01, z.size)
                inside = np.abs(z - 200) < thick / 2
                rot[inside] = np.abs(rng.normal(0.25, 0.08, inside.sum()))
                b = band_thickness(z, rot, radius_mm=np.full(z.size, dia / 2), shear_plane_z_mm=200)
                errs.append(abs(b["thickness_mm"] - thick))
            print(f"{dia:11.1f} {thick:8.1f} {np.mean(errs):11.2f} {np.max(errs):10.2f} {np.max(errs) / dia:11.2f}")


def coverage_table(reps: int = 2000) -> None:
    print(f"\n## Mohr-Coulomb 95 % interval coverage ({reps} noisy replicates, c=20 kPa, phi=30 deg)")
    print(f"{'n stresses':>10} {'noise kPa':>9} {'cover c':>8} {'cover phi':>9} {'mean |c err|':>12}")
    rng = np.random.default_rng(0)
    for n in (3, 5, 10):
        sig = np.linspace(100, 500, n)
        for noise in (2.0, 10.0):
            hc = hp = 0
            err = []
            for _ in range(reps):
                f = fit_mohr_coulomb(sig, 20 + sig * math.tan(math.radians(30)) + rng.normal(0, noise, n))
                hc += f["cohesion_ci_low_kpa"] <= 20 <= f["cohesion_ci_high_kpa"]
                hp += f["friction_angle_ci_low_deg"] <= 30 <= f["friction_angle_ci_high_deg"]
                err.append(abs(f["cohesion_kpa"] - 20))
            print(f"{n:10d} {noise:9.1f} {hc / reps:8.3f} {hp / reps:9.3f} {np.mean(err):12.2f}")


def analyze_time_table() -> None:
    print("\n## analyze wall time (synthetic runs, 0.05 mm records over 15 mm, figures + report)")
    print(f"{'runs':>5} {'snapshot runs':>13} {'time s':>7} {'report MB':>9}")
    for n_var, snaps in ((1, 0), (3, 0), (3, 3)):
        with tempfile.TemporaryDirectory() as tmp:
            dirs = []
            for v in ("fractured", "intact", "unbreakable")[:n_var]:
                for k, s in enumerate((100, 200, 300, 400, 500)):
                    kw = {"band_mm": {1.5: 4.0, 4.0: 9.8, 15.0: 13.2}} if (snaps and s == 500) else {}
                    dirs.append(write_synthetic_run(tmp, variant=v, normal_stress_kpa=s, noise_kpa=2,
                                                    seed=k, **kw))
            t0 = time.perf_counter()
            res = analyze(dirs, Path(tmp) / "report")
            dt = time.perf_counter() - t0
            mb = res["files"]["report_html"].stat().st_size / 1e6
            print(f"{len(dirs):5d} {snaps:13d} {dt:7.2f} {mb:9.2f}")


if __name__ == "__main__":
    import os

    os.environ.setdefault("SRMYADE_NO_PROGRESS", "1")
    analyze_time_table()
    band_error_table()
    coverage_table()
