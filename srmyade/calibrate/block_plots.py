"""The block calibration figure: force-displacement curves of the crushing test (cf. Fig. 15d)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from srmyade.calibrate import point_load
from srmyade.config import Config

__all__ = ["plot_block_calibration"]


def plot_block_calibration(path: Path, out_dir: Path, summary: dict, rows: list[dict],
                           cfg: Config) -> Path:
    """Axial force against platen displacement for each test in ``rows`` (intact solid,
    fractured dashed, one colour per seed), the peaks, and the target force band (the shale's
    UCS +- its spread through the point-load rule at k and at the k band)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    cb = cfg.calibrate_block
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    seeds = sorted({int(r["seed"]) for r in rows})
    x_max = 0.0
    for r in rows:
        fd = pd.read_csv(Path(out_dir) / r["run_dir"] / "force_displacement.csv")
        c = colours[seeds.index(int(r["seed"])) % len(colours)]
        ls = "-" if r["variant"] == "intact" else "--"
        ax.plot(fd.axial_disp_mm, fd.axial_force_kn, ls, color=c, lw=1.2,
                label=f"{r['variant']}, seed {r['seed']}")
        i = int(np.argmin(np.abs(fd.axial_force_kn.to_numpy() - float(r["peak_force_kn"]))))
        ax.plot(fd.axial_disp_mm[i], fd.axial_force_kn[i], "o", color=c, ms=5)
        x_max = max(x_max, float(fd.axial_disp_mm.iloc[-1]) * 1.05)
    w, h = summary["width_mm"], summary["height_mm"]
    t, s = summary["target_ucs_mpa"], summary["target_spread_mpa"]
    f_lo, f_hi = (point_load.force_for_ucs_kn(u, w, h, cb.point_load_k) for u in (t - s, t + s))
    f_t = point_load.force_for_ucs_kn(t, w, h, cb.point_load_k)
    ax.axhspan(f_lo, f_hi, color="0.85", zorder=0,
               label=f"target UCS {t:g} ± {s:g} MPa (k = {cb.point_load_k:g})")
    ax.axhline(f_t, color="0.4", lw=1.0, zorder=0)
    for kk in cb.point_load_k_band:
        ax.axhline(point_load.force_for_ucs_kn(t, w, h, kk), color="0.6", lw=0.8, ls=":", zorder=0)
    ax.set_xlim(0, x_max or None)
    ax.set_ylim(0, None)
    ax.set_xlabel("platen displacement (mm)")
    ax.set_ylabel("axial force (kN)")
    ax.set_title(f"{summary['size_mm']:g} mm block ({summary['shape']}), r_max = D/"
                 f"{1 / summary['rmax_over_D']:.0f}, bond strength {summary['bond_tensile_mpa']:.3g} MPa:"
                 f" UCS_eq {summary['achieved_ucs_mpa']:.2f} MPa", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=cfg.post.dpi)
    plt.close(fig)
    return path
