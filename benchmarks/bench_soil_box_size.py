"""Box-size study (issue 16): soil-only DST c and phi against the box width in soil-ball diameters.

Same soil radii (paper 4.8-5.0 mm), same normal stresses (paper 100-500 kPa), same soil
micro-parameters (default: materials.soil of the config, i.e. Table 3 friction 0.5, rolling 0.05;
or --friction/--rolling), boxes of about 10, 15, 20, 30 diameters (height/diameter 0.714 as the
paper's 560 x 400 mm box), >= 2 seeds each. Prints one row per (box, seed), the per-box means and
the trend extrapolated linearly in d/D to the paper's box (57 diameters), and writes
box_size.png and box_size.json in the work directory. Resumable: the DSTs are cached in
<work>/evaluations.csv (srmyade.calibrate.soil.evaluate_envelope), so a killed study continues
and a wider study reuses the boxes already run.

Run: python benchmarks/bench_soil_box_size.py [--diameters 10 15 20 30] [--seeds 1 2]
     [--stresses 100 200 300 400 500] [--config CFG] [--friction F --rolling R]
     [--young-mpa E] [--cached-only]
Work directory: $SRMYADE_BENCH_DIR/srmyade_bench/soil_box_size (default: the temp dir).
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from bench_dst_common import table, workdir

from srmyade.calibrate.soil import box_geometry, evaluate_envelope
from srmyade.config import load_config
from srmyade.post.mohr_coulomb import fit_mohr_coulomb

PAPER_BOX_DIAMETERS = 560.0 / 9.8


def _extrapolate(xs, ys, at: float) -> float | None:
    """Linear fit of y against 1 / x (x = box diameters), evaluated at ``at``."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    if len(np.unique(xs)) < 2:
        return None
    k, b = np.polyfit(1.0 / xs, ys, 1)
    return float(k / at + b)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--diameters", type=float, nargs="+", default=[10, 15, 20, 30],
                    help="box diameters in soil-ball diameters")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--stresses", type=float, nargs="+", default=None,
                    help="normal stresses (kPa); default dst.normal_stresses_kpa")
    ap.add_argument("--config", default="paper")
    ap.add_argument("--friction", type=float, default=None)
    ap.add_argument("--rolling", type=float, default=None)
    ap.add_argument("--young-mpa", type=float, default=None,
                    help="soil contact modulus E* (MPa; default materials.soil.young_mpa, and the "
                         "run directories keep their names without _E)")
    ap.add_argument("--cached-only", action="store_true",
                    help="report only the (box, seed) pairs whose DSTs are all in evaluations.csv")
    a = ap.parse_args()
    cfg = load_config(a.config)
    fr = cfg.materials.soil.friction if a.friction is None else a.friction
    ro = cfg.materials.soil.rolling if a.rolling is None else a.rolling
    young = float(cfg.materials.soil.young_mpa if a.young_mpa is None else a.young_mpa)
    soil = (fr, ro, young, float(cfg.materials.soil.young_mpa))
    d_ball = 2.0 * float(np.mean(cfg.soil.radius_mm))
    stresses = a.stresses or list(cfg.dst.normal_stresses_kpa)
    w = workdir("soil_box_size")
    rows = []
    for n_d in a.diameters:
        D = round(n_d * d_ball, 1)
        for seed in a.seeds:
            plan = {**box_geometry(cfg, D), "normal_stresses_kpa": stresses, "seeds": [seed],
                    "workers": cfg.calibrate_soil.workers}
            if a.cached_only and not _cached(w, soil, D, seed, stresses):
                print(f"skipped (not cached): {n_d:g} diameters, seed {seed}")
                continue
            t0 = time.time()
            env = evaluate_envelope(cfg, w, fr, ro, plan, young_mpa=a.young_mpa)
            fit = env["fit"]
            sj = json.loads((w / "samples" / f"d{D:g}mm_s{seed}" / "sample.json").read_text())
            rows.append({
                "D_over_d": D / d_ball, "D_mm": D, "seed": seed, "balls": sj["n_soil_balls"],
                "porosity": sj["porosity_balls"], "c_kpa": fit["cohesion_kpa"],
                "c_ci_kpa": f"[{fit['cohesion_ci_low_kpa']:.1f}, {fit['cohesion_ci_high_kpa']:.1f}]",
                "phi_deg": fit["friction_angle_deg"],
                "phi_ci_deg": f"[{fit['friction_angle_ci_low_deg']:.1f}, "
                              f"{fit['friction_angle_ci_high_deg']:.1f}]",
                "r2": fit["r2"], "peaks_at_end": env["n_peak_at_end"],
                "peaks_kpa": " ".join(f"{r['peak_kpa']:.0f}" for r in env["rows"]),
                "dst_wall_s": sum(r["wall_s"] for r in env["rows"]), "this_call_s": time.time() - t0,
            })
            print(table(rows[-1:], list(rows[-1])), flush=True)
    print(f"\nSoil-only DST box-size study: soil r {cfg.soil.radius_mm} mm, friction {fr:g}, "
          f"rolling {ro:g}, E* {young:g} MPa, stresses {stresses} kPa, shear 10 % of D, "
          f"I = {cfg.dst.inertial_number:g}")
    print(table(rows, ["D_over_d", "D_mm", "seed", "balls", "porosity", "c_kpa", "c_ci_kpa", "phi_deg",
                       "phi_ci_deg", "r2", "peaks_at_end", "peaks_kpa", "dst_wall_s"]))
    means = []
    for n_d in sorted({r["D_over_d"] for r in rows}):
        rs = [r for r in rows if r["D_over_d"] == n_d]
        pooled = [e for e in _pooled(w, rs, soil, stresses)]
        fit = fit_mohr_coulomb([p[0] for p in pooled], [p[1] for p in pooled],
                               confidence=cfg.post.confidence)
        means.append({"D_over_d": n_d, "seeds": len(rs),
                      "c_mean_kpa": float(np.mean([r["c_kpa"] for r in rs])),
                      "c_sd_kpa": float(np.std([r["c_kpa"] for r in rs], ddof=1)) if len(rs) > 1 else math.nan,
                      "phi_mean_deg": float(np.mean([r["phi_deg"] for r in rs])),
                      "phi_sd_deg": float(np.std([r["phi_deg"] for r in rs], ddof=1)) if len(rs) > 1 else math.nan,
                      "c_pooled_kpa": fit["cohesion_kpa"], "phi_pooled_deg": fit["friction_angle_deg"]})
    print("\nPer box (mean and sd over seeds; pooled = one fit to every seed's peaks)")
    print(table(means, list(means[0])))
    ext_c = _extrapolate([m["D_over_d"] for m in means], [m["c_mean_kpa"] for m in means], PAPER_BOX_DIAMETERS)
    ext_p = _extrapolate([m["D_over_d"] for m in means], [m["phi_mean_deg"] for m in means], PAPER_BOX_DIAMETERS)
    if ext_c is not None:
        print(f"\nLinear in d/D, extrapolated to the paper's box ({PAPER_BOX_DIAMETERS:.0f} diameters): "
              f"c = {ext_c:.1f} kPa, phi = {ext_p:.1f} deg (paper DEM {cfg.paper.soil_dem_cohesion_kpa} kPa / "
              f"{cfg.paper.soil_dem_friction_deg} deg, lab {cfg.paper.soil_lab_cohesion_kpa} kPa / "
              f"{cfg.paper.soil_lab_friction_deg} deg)")
    (w / "box_size.json").write_text(json.dumps({"rows": rows, "per_box": means,
                                                 "extrapolated_57": {"c_kpa": ext_c, "phi_deg": ext_p}},
                                                indent=2, default=str))
    _plot(w / "box_size.png", rows, means, cfg, (ext_c, ext_p))
    print(f"figure: {w / 'box_size.png'}")


def _same_soil(e: dict, soil: tuple) -> bool:
    """Row ``e`` of evaluations.csv has the soil ``(friction, rolling, E*, E* of rows without
    the modulus column)``: such rows, written before the column existed, ran at the config's
    modulus (``evaluate_envelope`` adds the column when it next reads the file)."""
    fr, ro, young, young0 = soil
    e_young = young0 if e.get("young_mpa") is None else e["young_mpa"]
    return abs(e["friction"] - fr) < 1e-9 and abs(e["rolling"] - ro) < 1e-9 and abs(e_young - young) < 1e-9


def _cached(w, soil, D, seed, stresses) -> bool:
    from srmyade.calibrate.soil import read_evaluations

    have = {e["normal_stress_kpa"] for e in read_evaluations(w / "evaluations.csv")
            if _same_soil(e, soil) and e["box_diameter_mm"] == D and e["seed"] == seed}
    return set(stresses) <= have


def _pooled(w, rs, soil, stresses):
    from srmyade.calibrate.soil import read_evaluations

    ev = read_evaluations(w / "evaluations.csv")
    for r in rs:
        for e in ev:
            if (_same_soil(e, soil) and e["box_diameter_mm"] == r["D_mm"] and e["seed"] == r["seed"]
                    and e["normal_stress_kpa"] in stresses):
                yield e["normal_stress_kpa"], e["peak_kpa"]


def _plot(path, rows, means, cfg, ext):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for k, (key, mkey, lab, dem, e) in enumerate((
            ("c_kpa", "c_mean_kpa", cfg.paper.soil_lab_cohesion_kpa, cfg.paper.soil_dem_cohesion_kpa, ext[0]),
            ("phi_deg", "phi_mean_deg", cfg.paper.soil_lab_friction_deg, cfg.paper.soil_dem_friction_deg, ext[1]))):
        ax[k].plot([r["D_over_d"] for r in rows], [r[key] for r in rows], "o", color="0.5", label="one seed")
        ax[k].plot([m["D_over_d"] for m in means], [m[mkey] for m in means], "ks-", label="mean")
        if e is not None:
            xs = np.linspace(min(m["D_over_d"] for m in means), PAPER_BOX_DIAMETERS, 40)
            x_, y_ = [m["D_over_d"] for m in means], [m[mkey] for m in means]
            kk, bb = np.polyfit(1.0 / np.asarray(x_), y_, 1)
            ax[k].plot(xs, kk / xs + bb, "k:", label="linear in d/D")
        ax[k].axhline(lab, color="r", ls="--", label="lab")
        ax[k].axhline(dem, color="tab:blue", ls=":", label="paper DEM (57 d)")
        ax[k].set_xlabel("box diameter / soil-ball diameter")
        ax[k].set_ylabel("cohesion c (kPa)" if k == 0 else "friction angle φ (deg)")
        ax[k].grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    main()
