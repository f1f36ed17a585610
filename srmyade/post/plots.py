"""PNG figures of the direct shear tests, each the analogue of a figure of the paper.

Fig. 16a τ–δ curves, 16b δv–δh, 16c cracks–δ (one panel per variant, one colour per normal
stress, lab curves dashed), Fig. 17 stages O-A-B-C of one test, Fig. 18 rotation map of the
mid-section with the band, Fig. 19 strength envelopes of the variants. Every function takes
plain data, writes one PNG and returns its path.
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["stress_colours", "plot_curves", "plot_stages", "plot_rotation_maps", "plot_strength"]

_VARIANT_STYLE = {"fractured": ("tab:red", "o"), "intact": ("tab:blue", "s"),
                  "unbreakable": ("tab:green", "^"), "soil": ("tab:brown", "D"), "lab": ("black", "x")}
_EXTRA = ("tab:purple", "tab:orange", "tab:cyan", "tab:olive")
_CURVE_Y = {
    "shear_stress": ("shear_stress_kpa", "Shear stress τ (kPa)", "Shear stress vs shear displacement"),
    "dilation": ("vertical_disp_mm", "Vertical displacement δv (mm)\n(contraction < 0 < dilation)",
                 "Vertical vs shear displacement"),
    "cracks": (None, "Meso-cracks (cumulative count)", "Meso-cracks vs shear displacement"),
}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def variant_style(variant: str, k: int = 0) -> tuple[str, str]:
    """(colour, marker) of a variant, stable across figures."""
    return _VARIANT_STYLE.get(variant, (_EXTRA[k % len(_EXTRA)], "v"))


def stress_colours(stresses: Sequence[float]) -> dict[float, tuple]:
    """One colour per normal stress (viridis, low = dark), shared by every curve figure."""
    plt = _plt()
    vals = sorted({float(s) for s in stresses})
    cmap = plt.get_cmap("viridis")
    if len(vals) == 1:
        return {vals[0]: cmap(0.35)}
    return {v: cmap(0.9 * i / (len(vals) - 1)) for i, v in enumerate(vals)}


def _save(fig, path: Path, dpi: int) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", facecolor="white")
    _plt().close(fig)
    return path


def plot_curves(runs, kind: str, path, *, lab=None, dpi: int = 150) -> Path:
    """Fig. 16a/b/c: one panel per variant, one curve per normal stress.

    Parameters
    ----------
    runs : list of RunData
    kind : {"shear_stress", "dilation", "cracks"}
        τ–δ (16a), δv–δh (16b) or cumulative cracks–δ (16c; tensile solid, shear dotted).
    path : path of the PNG
    lab : pandas.DataFrame, optional
        Lab curves (:func:`~srmyade.post.parse.read_lab_csv`) drawn dashed in the colour of their
        normal stress on every panel (``shear_stress``; ``dilation`` when the lab CSV has
        ``vertical_disp_mm``).
    dpi : int

    Returns
    -------
    Path
    """
    if kind not in _CURVE_Y:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(_CURVE_Y)}")
    plt = _plt()
    col, ylabel, title = _CURVE_Y[kind]
    variants = list(dict.fromkeys(r.variant for r in runs))
    stresses = [r.normal_stress_kpa for r in runs]
    lab_ok = lab is not None and (kind == "shear_stress" or
                                  (kind == "dilation" and "vertical_disp_mm" in lab.columns))
    if lab_ok:
        stresses += list(lab["normal_stress_kpa"].unique())
    colours = stress_colours(stresses)
    from matplotlib.lines import Line2D

    fig, axes = plt.subplots(1, len(variants), figsize=(4.9 * len(variants) + 1.9, 4.3),
                             sharey=True, squeeze=False)
    for ax, variant in zip(axes[0], variants):
        for r in sorted((r for r in runs if r.variant == variant), key=lambda r: r.normal_stress_kpa):
            ts = r.timeseries
            c = colours[r.normal_stress_kpa]
            d = ts["shear_disp_mm"]
            if kind == "cracks":
                ax.plot(d, ts["cracks_tensile"], color=c, lw=1.6)
                ax.plot(d, ts["cracks_shear"], color=c, lw=1.4, ls=":")
                ax.plot(d, ts["cracks_tensile"] + ts["cracks_shear"], color=c, lw=0.8, alpha=0.6)
            else:
                ax.plot(d, ts[col], color=c, lw=1.6)
            if not r.complete:
                yend = ts["cracks_tensile"].iloc[-1] if kind == "cracks" else ts[col].iloc[-1]
                ax.plot(d.iloc[-1], yend, "x", color=c, ms=8, mew=2)
        if lab_ok:
            for s_, g in lab.groupby("normal_stress_kpa"):
                ax.plot(g["shear_disp_mm"], g[col], color=colours[float(s_)], lw=1.4, ls="--",
                        marker="o", ms=3, markevery=max(1, len(g) // 12))
        if kind == "dilation":
            ax.axhline(0.0, color="0.4", lw=0.8)
        ax.set_title(variant)
        ax.set_xlabel("Shear displacement δ (mm)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(ylabel)
    handles = [Line2D([], [], color=c, lw=2.5, label=f"σ = {s_:g} kPa") for s_, c in colours.items()]
    if kind == "cracks":
        handles += [Line2D([], [], color="0.2", lw=1.6, label="tensile"),
                    Line2D([], [], color="0.2", lw=1.4, ls=":", label="shear"),
                    Line2D([], [], color="0.2", lw=0.8, alpha=0.6, label="total")]
    else:
        handles += [Line2D([], [], color="0.2", lw=1.6, label="DEM")]
        if lab_ok:
            handles += [Line2D([], [], color="0.2", lw=1.4, ls="--", marker="o", ms=3, label="lab")]
    if any(not r.complete for r in runs):
        handles += [Line2D([], [], color="0.2", ls="none", marker="x", ms=8, mew=2,
                           label="run stopped")]
    fig.legend(handles=handles, loc="center right", fontsize=8.5, frameon=False)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1 - 1.7 / fig.get_figwidth(), 1))
    return _save(fig, path, dpi)


def _mark_stages(ax, stages: dict, y_key: str) -> None:
    for name in ("A", "B", "C"):
        p = stages[name]
        ax.axvline(p["shear_disp_mm"], color="0.5", lw=0.9, ls="--", zorder=0)
    for name in ("O", "A", "B", "C"):
        p = stages[name]
        ax.plot(p["shear_disp_mm"], p[y_key], "o", color="black", ms=5, zorder=5)
        ax.annotate(name, (p["shear_disp_mm"], p[y_key]), textcoords="offset points",
                    xytext=(4, 6), fontsize=11, fontweight="bold")


def plot_stages(run, stages: dict, path, *, dpi: int = 150) -> Path:
    """Fig. 17: (a) τ and δv against δ, (b) cracks against δ, with O, A, B, C marked."""
    plt = _plt()
    ts = run.timeseries
    d = ts["shear_disp_mm"]
    fig, (ax1, ax3) = plt.subplots(1, 2, figsize=(12.5, 4.6))
    ax1.plot(d, ts["shear_stress_kpa"], color="tab:blue", lw=1.7, label="shear stress τ")
    ax1.set_xlabel("Shear displacement δ (mm)")
    ax1.set_ylabel("Shear stress τ (kPa)", color="tab:blue")
    ax1.grid(alpha=0.3)
    _mark_stages(ax1, stages, "shear_stress_kpa")
    ax2 = ax1.twinx()
    ax2.plot(d, ts["vertical_disp_mm"], color="tab:orange", lw=1.5, label="vertical displacement δv")
    ax2.axhline(0.0, color="tab:orange", lw=0.6, alpha=0.5)
    ax2.set_ylabel("Vertical displacement δv (mm, contraction < 0)", color="tab:orange")
    a = stages["A"]
    ax2.plot(a["shear_disp_mm"], a["vertical_disp_mm"], "v", color="tab:orange", ms=8)
    lines = ax1.get_lines()[:1] + ax2.get_lines()[:1]
    ax1.legend(lines, [ln.get_label() for ln in lines], loc="lower right", fontsize=8)
    ax1.set_title("(a) Shear stress and vertical displacement", pad=18)

    total = ts["cracks_tensile"] + ts["cracks_shear"]
    ax3.plot(d, total, color="black", lw=1.7, label="total")
    ax3.plot(d, ts["cracks_tensile"], color="tab:red", lw=1.5, label="tensile")
    ax3.plot(d, ts["cracks_shear"], color="tab:green", lw=1.5, label="shear")
    ax3.set_xlabel("Shear displacement δ (mm)")
    ax3.set_ylabel("Meso-cracks (cumulative count)")
    ax3.grid(alpha=0.3)
    for name in ("A", "B", "C"):
        ax3.axvline(stages[name]["shear_disp_mm"], color="0.5", lw=0.9, ls="--", zorder=0)
    import matplotlib.transforms as mtransforms

    above = mtransforms.blended_transform_factory(ax3.transData, ax3.transAxes)
    for name in ("O", "A", "B", "C"):
        ax3.text(stages[name]["shear_disp_mm"], 1.01, name, transform=above, ha="center",
                 va="bottom", fontsize=11, fontweight="bold")
    ax3.legend(loc="lower right", fontsize=8)
    ax3.set_title("(b) Meso-cracks", pad=18)
    status = "" if run.complete else f" — {run.status}, stopped at {d.iloc[-1]:.1f} mm"
    fig.suptitle(f"Stages O-A-B-C, {run.label}{status}: compaction O-A, yield A-B, failure B-C")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return _save(fig, path, dpi)


def plot_rotation_maps(panels: list[dict], path, *, title: str, dpi: int = 150) -> Path:
    """Fig. 18: rotation of the mid-section balls at a few displacements, band edges drawn.

    Parameters
    ----------
    panels : list of dict
        Each with ``label`` (e.g. "nearest B (at 4.00 mm)"), ``shear_disp_mm``, ``snapshot``
        (DataFrame of ``read_rotation_snapshot``; block balls, ``owner`` >= 0, get a thin grey
        edge), ``band`` (a :func:`band_thickness` dict), ``cracks`` (DataFrame of the cracks in
        the slab up to that displacement, may be empty) and ``shear_plane_z_mm`` (or None).
    path : path of the PNG
    title : str
    dpi : int
    """
    plt = _plt()
    from matplotlib.collections import EllipseCollection
    from matplotlib.colors import Normalize

    allrot = np.concatenate([np.asarray(p["snapshot"]["rot_y_rad"], float) for p in panels])
    vmax = float(np.percentile(np.abs(allrot), 98)) or 1e-6
    norm = Normalize(-vmax, vmax)
    cmap = plt.get_cmap("RdBu_r")
    snap0 = panels[0]["snapshot"]
    width = float(np.ptp(snap0["x_mm"]) + 2 * snap0["radius_mm"].max())
    height = float(np.ptp(snap0["z_mm"]) + 2 * snap0["radius_mm"].max())
    aspect = height / width if width > 0 else 0.7
    fig, axes = plt.subplots(len(panels), 2, figsize=(10.0, 0.5 + len(panels) * max(2.2, 6.6 * aspect)),
                             squeeze=False, gridspec_kw={"width_ratios": [5, 1]})
    for (ax, axp), p in zip(axes, panels):
        s = p["snapshot"]
        xy = np.column_stack([s["x_mm"], s["z_mm"]])
        dia = 2.0 * s["radius_mm"].to_numpy(float)
        block = s["owner"].to_numpy() >= 0
        coll = EllipseCollection(dia, dia, np.zeros_like(dia), units="xy", offsets=xy,
                                 offset_transform=ax.transData, cmap=cmap, norm=norm,
                                 edgecolors=np.where(block[:, None], (0.25, 0.25, 0.25, 0.6),
                                                     (0, 0, 0, 0)), linewidths=0.3)
        coll.set_array(s["rot_y_rad"].to_numpy(float))
        ax.add_collection(coll)
        cr = p.get("cracks")
        if cr is not None and len(cr):
            ax.plot(cr["x_mm"], cr["z_mm"], ls="none", marker="_", color="black", ms=5, mew=1.2,
                    label=f"meso-cracks ({len(cr)})")
        b = p["band"]
        if p.get("shear_plane_z_mm") is not None:
            ax.axhline(p["shear_plane_z_mm"], color="0.3", lw=0.8, ls=":", label="ring split")
        if b["found"]:
            for zz in (b["z_low_mm"], b["z_high_mm"]):
                ax.axhline(zz, color="black", lw=1.1, ls="--")
            ax.plot([], [], color="black", ls="--", label=f"band {b['thickness_mm']:.1f} mm")
        pad = float(s["radius_mm"].max())
        ax.set_xlim(s["x_mm"].min() - pad, s["x_mm"].max() + pad)
        ax.set_ylim(s["z_mm"].min() - pad, s["z_mm"].max() + pad)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm, shear direction)")
        ax.set_ylabel("z (mm)")
        ax.set_title(f"δ = {p['shear_disp_mm']:.2f} mm: {p['label']}", fontsize=10)
        ax.legend(loc="upper right", fontsize=7.5, framealpha=0.85)
        fig.colorbar(coll, ax=ax, shrink=0.85, pad=0.01,
                     label="rotation θy (rad, + = clockwise)")
        axp.plot(b["profile_fraction_rotated"], b["profile_z_mm"], color="black", lw=1.3)
        axp.axvline(0.5, color="0.5", lw=0.8, ls=":")
        if b["found"]:
            axp.axhspan(b["z_low_mm"], b["z_high_mm"], color="tab:red", alpha=0.2)
        axp.set_ylim(ax.get_ylim())
        axp.set_xlim(0, 1)
        axp.set_xlabel(f"fraction |θy| > {b['threshold_rad']:.3f} rad", fontsize=8)
        axp.tick_params(labelsize=8)
        axp.grid(alpha=0.3)
    fig.suptitle(title, y=1.0)
    fig.tight_layout(rect=(0, 0, 1, 0.985))
    return _save(fig, path, dpi)


def plot_strength(points: dict, fits: dict, path, *, dpi: int = 150, paper: dict | None = None) -> Path:
    """Fig. 19: peak shear stress against normal stress with the Mohr-Coulomb line per variant.

    Parameters
    ----------
    points : dict
        variant -> (sigma_kpa, tau_kpa, complete, peak_at_end) arrays; runs that stopped early
        get a hollow marker, runs whose τ still rises at the end (the value is the end value) a
        hollow marker with a dot (the 4th array may be omitted).
    fits : dict
        variant -> :func:`fit_mohr_coulomb` dict (variants without a fit get points only).
    paper : dict, optional
        label -> (c_kpa, phi_deg) reference lines drawn thin grey dotted.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.6, 5.4))
    smax = max(float(np.max(v[0])) for v in points.values())
    xs = np.linspace(0.0, 1.1 * smax, 50)
    any_end = False
    for k, (variant, pts) in enumerate(points.items()):
        colour, marker = variant_style(variant, k)
        sig, tau, ok = np.asarray(pts[0]), np.asarray(pts[1]), np.asarray(pts[2], bool)
        end = np.asarray(pts[3], bool) if len(pts) > 3 else np.zeros(len(sig), bool)
        full = ok & ~end
        ax.plot(sig[full], tau[full], ls="none", marker=marker, color=colour, ms=7)
        if (~ok).any():
            ax.plot(sig[~ok], tau[~ok], ls="none", marker=marker, mfc="none", color=colour, ms=7)
        if (ok & end).any():
            any_end = True
            ax.plot(sig[ok & end], tau[ok & end], ls="none", marker=marker, mfc="none", mew=1.6,
                    color=colour, ms=9)
            ax.plot(sig[ok & end], tau[ok & end], ls="none", marker=".", color=colour, ms=4)
        fit = fits.get(variant)
        if fit:
            lab = (f"{variant}: c = {fit['cohesion_kpa']:.1f} kPa, φ = {fit['friction_angle_deg']:.1f}°, "
                   f"r² = {fit['r2']:.3f}")
            ax.plot(xs, fit["cohesion_kpa"] + xs * fit["tan_phi"], color=colour, lw=1.5, label=lab)
        else:
            ax.plot([], [], ls="none", marker=marker, color=colour, label=f"{variant} (no fit: < 2 stresses)")
    for label, (c, phi) in (paper or {}).items():
        ax.plot(xs, c + xs * np.tan(np.radians(phi)), color="0.5", lw=1.0, ls=":",
                label=f"{label}: c = {c:g} kPa, φ = {phi:g}°")
    if any((~np.asarray(v[2], bool)).any() for v in points.values()):
        ax.plot([], [], ls="none", marker="o", mfc="none", color="0.3", label="run stopped early")
    if any_end:
        ax.plot([], [], ls="none", marker="o", mfc="none", mew=1.6, ms=9, color="0.3",
                label="no peak: τ still rising at the end (end value)")
    ax.set_xlim(0, 1.1 * smax)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("Normal stress σ (kPa)")
    ax.set_ylabel("Peak shear stress τ (kPa)")
    ax.set_title("Shear strength: Mohr-Coulomb envelopes τ = c + σ tan φ")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return _save(fig, path, dpi)
