"""Figures of a generated set against its target laws (Fig. 14 analogue)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_generated"]


def _band(ax, band, d, label, color="k"):
    lo = band[0] * d + band[1]
    hi = band[2] * d + band[3]
    ax.plot(d, lo, "--", color=color, lw=1.2, label=label)
    ax.plot(d, hi, "--", color=color, lw=1.2)


def plot_generated(out_dir, cfg, library, rows: list[dict], gs, summary: dict) -> list[Path]:
    """Write ``generated_blocks.png`` and ``generated_fractures.png``; return their paths.

    Blocks: EI-FI with the form classes, Sp and R against D with the Eq. 3 / Eq. 6 bands, and
    the gradation (counts per class against Table 2, cumulative volume). Fractures: theta,
    gamma and l_fa histograms against the Eq. 10, 11, 7 densities; l_fb and l_fc against l_fa
    with the Eq. 8-9 bands.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from srmyade.generate.fractures import fracture_laws

    out = Path(out_dir)
    paths = []
    b = summary["bounds"]
    D = np.array([r["D_mm"] for r in rows], dtype=float)
    lib = getattr(library, "descriptors", None)

    fig, axs = plt.subplots(2, 2, figsize=(11, 9))
    ax = axs[0, 0]
    ei = np.array([r["EI"] for r in rows], float)
    fi = np.array([r["FI"] for r in rows], float)
    ax.scatter(fi, ei, s=4, alpha=0.4, label=f"generated ({len(rows)})")
    if lib is not None and len(lib):
        ax.scatter(lib["FI"], lib["EI"], s=25, marker="^", color="C3", label=f"library ({len(lib)})")
    t = cfg.morphology.form_threshold
    ax.axhline(t, color="k", lw=0.8)
    ax.axvline(t, color="k", lw=0.8)
    for (x, y, name) in ((0.85, 0.97, "spheroid"), (0.3, 0.97, "oblate"), (0.85, 0.35, "prolate"),
                         (0.3, 0.35, "blade")):
        ax.text(x, y, name, transform=ax.transAxes, fontsize=9, color="0.3")
    ax.set(xlim=(0, 1), ylim=(0, 1), xlabel="flatness FI = lc/lb", ylabel="elongation EI = lb/la",
           title="(a) form (Zingg classes)")
    ax.legend(loc="lower left", fontsize=8)

    dd = np.linspace(min(D.min(initial=10), 10), max(D.max(initial=80), 80), 50)
    for ax, key, band, lab, title in ((axs[0, 1], "sphericity", b["sphericity_band"], "Eq. 3",
                                      "(b) sphericity"),
                                     (axs[1, 0], "roundness", b["roundness_band"], "Eq. 6",
                                      "(c) roundness")):
        y = np.array([np.nan if r[key] is None else r[key] for r in rows], float)
        if np.isfinite(y).any():
            ax.scatter(D, y, s=4, alpha=0.4, label="generated")
        else:
            ax.text(0.5, 0.5, f"{key} not computed\n(bounds.use_{key}: false)", ha="center",
                    transform=ax.transAxes)
        if lib is not None and key in lib and np.isfinite(np.asarray(lib[key], float)).any():
            ax.scatter(lib["D_mm"], lib[key], s=25, marker="^", color="C3", label="library")
        _band(ax, band, dd, f"bounds ({lab})")
        ax.set(xlabel="block size D (mm)", ylabel=key, title=title)
        ax.legend(fontsize=8)

    ax = axs[1, 1]
    cl = summary["classes"]
    x = np.arange(len(cl))
    gen = [c["generated_count"] for c in cl]
    pap = [c["paper_count"] or 0 for c in cl]
    ax.bar(x - 0.2, gen, 0.4, label="generated")
    if any(pap):
        ax.bar(x + 0.2, pap, 0.4, label="Table 2 count")
    ax.set_xticks(x, [f"{c['d_min_mm']:g}-{c['d_max_mm']:g}" for c in cl])
    ax.set(xlabel="size class (mm)", ylabel="number of blocks", yscale="log",
           title="(d) gradation: counts per class")
    ax2 = ax.twinx()
    ax2.plot(x, [100 * c["generated_volume_mm3"] / c["target_volume_mm3"] for c in cl], "ko-",
             label="volume / target")
    ax2.set_ylabel("generated / target class volume (%)")
    ax2.set_ylim(0, 130)
    ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"Generated blocks: {len(rows)} blocks (paper {cfg.paper.n_blocks}), "
                 f"acceptance {100 * (summary['acceptance']['acceptance_rate'] or 0):.1f} %")
    fig.tight_layout()
    p = out / "generated_blocks.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)

    if gs.n_fractures:
        laws = fracture_laws(cfg.fractures)
        L = 2000.0 * gs.frac_half_extents
        fig, axs = plt.subplots(2, 2, figsize=(11, 9))
        for ax, vals, law, lab, title in (
                (axs[0, 0], gs.frac_theta_deg, laws["theta"], "theta (deg)", "(e) theta, Eqs. 10/19"),
                (axs[0, 1], gs.frac_gamma_deg, laws["gamma"], "gamma (deg)", "(f) gamma, Eq. 11"),
                (axs[1, 0], L[:, 0], laws["lfa"], "l_fa (mm)", "(g) l_fa, Eq. 7")):
            ax.hist(vals, bins=36 if "deg" in lab else 28, range=(law.lo, law.hi), density=True,
                    alpha=0.6, label=f"generated ({len(vals)})")
            xs = np.linspace(law.lo, law.hi, 400)
            ax.plot(xs, law.pdf(xs), "k-", label="target density")
            ax.set(xlabel=lab, ylabel="probability density", title=title)
            ax.legend(fontsize=8)
        ax = axs[1, 1]
        ax.scatter(L[:, 0], L[:, 1], s=4, alpha=0.4, label="l_fb")
        ax.scatter(L[:, 0], L[:, 2], s=4, alpha=0.4, label="l_fc")
        a = np.linspace(cfg.fractures.lfa.lo, cfg.fractures.lfa.hi, 50)
        for band, col, nm in ((cfg.fractures.lfb, "C0", "Eq. 8"), (cfg.fractures.lfc, "C1", "Eq. 9")):
            ax.plot(a, band.a_low * a + band.b_low, "--", color=col, label=f"{nm} bounds")
            ax.plot(a, band.a_high * a + band.b_high, "--", color=col)
        ax.plot(a, a, "k:", lw=0.8, label="l = l_fa")
        ax.set(xlabel="l_fa (mm)", ylabel="l_fb, l_fc (mm)", title="(h) l_fb, l_fc against l_fa",
               ylim=(0, 14))
        ax.legend(fontsize=8)
        fig.suptitle(f"Generated fractures: {gs.n_fractures} (paper {cfg.paper.n_fractures}) in "
                     f"{summary['fractures']['blocks_in_range']} blocks")
        fig.tight_layout()
        p = out / "generated_fractures.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths
