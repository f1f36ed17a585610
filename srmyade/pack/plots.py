"""Figures of a sample: a vertical cut, the block size distribution, the porosity curve."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_sample"]


def plot_sample(path, arrays: dict, gradation: list, *, title: str = "") -> Path:
    """``sample.png``: balls cut by the plane y = 0 (blocks coloured by size class, soil grey)
    and the block size distribution (volume % per class) against the gradation target."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    pos, r, owner = arrays["ball_pos"], arrays["ball_radius"], arrays["ball_owner"]
    cls = arrays["block_class"]
    D, H = float(arrays["box_diameter"]), float(arrays["box_height"])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1.5, 1]})
    cut = np.abs(pos[:, 1]) < r
    rc = np.sqrt(np.maximum(r[cut] ** 2 - pos[cut, 1] ** 2, 0.0))
    cmap = plt.get_cmap("viridis", max(len(gradation), 1))
    colours = []
    for o in owner[cut]:
        colours.append((0.72, 0.72, 0.72, 1.0) if o < 0 else cmap(int(cls[o])))
    circles = [Circle((x * 1e3, z * 1e3), q * 1e3) for (x, _, z), q in zip(pos[cut], rc)]
    ax.add_collection(PatchCollection(circles, facecolors=colours, edgecolors="none"))
    ax.add_patch(Rectangle((-D * 500, 0), D * 1e3, H * 1e3, fill=False, lw=1.5, ec="k"))
    ax.axhline(float(arrays["box_split_z"]) * 1e3, color="r", lw=1, ls="--", label="ring split")
    ax.set_xlim(-D * 550, D * 550)
    ax.set_ylim(-H * 50, H * 1050)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title("vertical cut y = 0 (soil grey, blocks by size class)")
    for c, g in enumerate(gradation):
        ax.plot([], [], "o", color=cmap(c), label=f"{g.d_min_mm:g}-{g.d_max_mm:g} mm")
    ax.plot([], [], "o", color=(0.72, 0.72, 0.72), label="soil")
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    v_box = np.pi * 0.25 * D ** 2 * H
    vol = arrays["block_volume_mm3"] * 1e-9
    got = [100 * vol[cls == c].sum() / v_box for c in range(len(gradation))]
    want = [g.vbp_pct for g in gradation]
    x = np.arange(len(gradation))
    bx.bar(x - 0.2, want, 0.4, label="gradation target", color="0.6")
    bx.bar(x + 0.2, got, 0.4, label="placed blocks", color="tab:blue")
    bx.set_xticks(x, [f"{g.d_min_mm:g}-{g.d_max_mm:g}" for g in gradation])
    bx.set_xlabel("block size class D (mm)")
    bx.set_ylabel("VBP of the class (% of box volume)")
    bx.set_title(f"block size distribution ({len(cls)} blocks, VBP {sum(got):.1f} %)")
    bx.legend()
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
