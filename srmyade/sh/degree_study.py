"""SH degree study (Sec. 3.1.2, Eq. 15, Fig. 10): descriptor errors of reconstructions vs degree."""
from __future__ import annotations

import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from srmyade.errors import InputError
from srmyade.progress import get_logger, progress
from srmyade.sh.fit import fit_mesh
from srmyade.sh.meshio import load_mesh, mesh_paths
from srmyade.sh.reconstruct import reconstruct_mesh

__all__ = ["degree_study", "smallest_degree", "relative_error_pct", "plot_degree_study",
           "ERROR_COLUMNS", "PAPER_LIMITS_PCT"]

_log = get_logger("sh.degree_study")

# error name -> descriptor key of describe_mesh
ERROR_COLUMNS = {"EI": "EI", "FI": "FI", "Sp": "sphericity", "R": "roundness"}
PAPER_LIMITS_PCT = {"EI": 5.0, "FI": 5.0, "Sp": 5.0, "R": 10.0}


def relative_error_pct(value, reference) -> float:
    """Eq. 15: |X_SH - X_CT| / X_CT x 100 %."""
    ref = float(reference)
    if not np.isfinite(ref) or ref == 0:
        raise InputError(f"reference descriptor {reference!r} cannot normalise a relative error")
    return abs(float(value) - ref) / abs(ref) * 100.0


def smallest_degree(table: pd.DataFrame, limits_pct: Mapping[str, float]) -> dict:
    """Smallest degree from which every mesh meets every error limit at every higher tested degree.

    Parameters
    ----------
    table : DataFrame
        ``degree_study`` output (columns ``mesh``, ``degree``, ``E_<X>_pct``).
    limits_pct : mapping
        Error limit in % per descriptor name (``EI``, ``FI``, ``Sp``, ``R``).

    Returns
    -------
    dict
        ``{"all": n or None, "EI": n or None, ...}``; None when no tested degree qualifies.
    """
    out: dict[str, int | None] = {}
    degrees = np.sort(table["degree"].unique())
    ok_all = pd.Series(True, index=degrees)
    for name, lim in limits_pct.items():
        col = f"E_{name}_pct"
        if col not in table:
            raise InputError(f"no column {col} in the degree-study table; known limits: "
                             + ", ".join(ERROR_COLUMNS))
        ok = table.assign(ok=table[col] <= float(lim)).groupby("degree")["ok"].all().reindex(degrees)
        ok_all &= ok
        out[name] = _first_stable(ok)
    out["all"] = _first_stable(ok_all)
    return out


def _first_stable(ok: pd.Series) -> int | None:
    """First index from which ``ok`` stays True to the end."""
    vals = ok.to_numpy(bool)
    if not vals[-1]:
        return None
    bad = np.flatnonzero(~vals)
    return int(ok.index[0] if len(bad) == 0 else ok.index[bad[-1] + 1])


def _describe(mesh, roundness: bool) -> dict:
    from srmyade.morphology import describe_mesh

    return describe_mesh(mesh, roundness=roundness)


def degree_study(inputs: Iterable, *, degrees: Sequence[int] = tuple(range(1, 31)), out_dir=None,
                 limits_pct: Mapping[str, float] | None = None, mesh_scale: float = 1.0,
                 lmax_grid: int | None = None, roundness: bool = True, config=None):
    """Relative descriptor errors of SH reconstructions against the source meshes (Fig. 10).

    Parameters
    ----------
    inputs : iterable
        Mesh files, directories of meshes, or ``trimesh.Trimesh`` objects (lengths in mm).
    degrees : sequence of int
        SH degrees n to test (paper 1..30).
    out_dir : path, optional
        Write ``degree_study.csv``, ``degree_study.png`` and ``degree_study.json`` here.
    limits_pct : mapping, optional
        Error limits per descriptor (default the paper's 5 % EI, FI, Sp and 10 % R).
    mesh_scale : float
        Multiply mesh coordinates by this (1000 for meshes in metres).
    lmax_grid : int, optional
        Reconstruction resolution, the same for every degree so that errors measure the degree
        and not the mesh (default ``2 * max(degrees)``).
    roundness : bool
        Include E_R (the costliest descriptor).
    config : Config, optional
        Recorded in ``degree_study.json``.

    Returns
    -------
    table : DataFrame
        One row per (mesh, degree): descriptors of the reconstruction, ``E_EI_pct``,
        ``E_FI_pct``, ``E_Sp_pct``, ``E_R_pct`` (Eq. 15), ``E_V_pct`` (volume), the source fit's
        ``star_fraction`` and times ``fit_s``, ``reconstruct_s``, ``describe_s``, ``total_s``.
    summary : dict
        Reference descriptors per mesh and the smallest degree meeting the limits.

    Notes
    -----
    Each degree is fitted afresh (:func:`fit_mesh` with its default sampling grid), as
    ``srmyade sh fit --degree n`` would, so ``total_s`` is the per-block cost of fit +
    reconstruction + descriptors at that degree. E_X = |X_SH - X_CT| / X_CT x 100 % (Eq. 15)
    with X_CT the descriptor of the source mesh.
    """
    degrees = sorted({int(d) for d in degrees})
    if not degrees or degrees[0] < 0:
        raise InputError(f"degrees must be non-negative integers, got {degrees}")
    limits = dict(PAPER_LIMITS_PCT if limits_pct is None else limits_pct)
    if not roundness:
        limits.pop("R", None)
    L = 2 * max(degrees[-1], 4) if lmax_grid is None else int(lmax_grid)
    items = list(inputs)
    meshes = []
    for item in items:
        if hasattr(item, "faces"):
            m = item.copy()
            if mesh_scale != 1.0:
                m.apply_scale(float(mesh_scale))
            meshes.append((f"mesh{len(meshes)}", m))
        else:
            for p in mesh_paths([item]):
                meshes.append((p.stem, load_mesh(p, scale=mesh_scale)))
    rows, reference = [], {}
    with progress(total=len(meshes) * len(degrees), desc="degree study", unit="fit") as bar:
        for name, mesh in meshes:
            ref = _describe(mesh, roundness)
            reference[name] = ref
            for n in degrees:
                t0 = time.perf_counter()
                fit = fit_mesh(mesh, n)
                t1 = time.perf_counter()
                rec = reconstruct_mesh(fit.coeffs, lmax_grid=L)
                t2 = time.perf_counter()
                d = _describe(rec, roundness)
                t3 = time.perf_counter()
                row = {"mesh": name, "degree": n, "D_mm": d["D_mm"], "EI": d["EI"], "FI": d["FI"],
                       "sphericity": d["sphericity"], "roundness": d.get("roundness"),
                       "volume_mm3": d["volume_mm3"]}
                for key, desc_key in ERROR_COLUMNS.items():
                    if key == "R" and not roundness:
                        continue
                    row[f"E_{key}_pct"] = relative_error_pct(d[desc_key], ref[desc_key])
                row["E_V_pct"] = relative_error_pct(d["volume_mm3"], ref["volume_mm3"])
                row.update(star_fraction=fit.star_fraction, fit_s=t1 - t0, reconstruct_s=t2 - t1,
                           describe_s=t3 - t2, total_s=t3 - t0)
                rows.append(row)
                bar.update(1)
    table = pd.DataFrame(rows)
    summary = {"degrees": degrees, "reconstruction_lmax_grid": L, "limits_pct": limits,
               "smallest_degree": smallest_degree(table, limits), "reference": reference,
               "meshes": [n for n, _ in meshes]}
    if out_dir is not None:
        from srmyade.provenance import provenance, write_json

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        table.to_csv(out / "degree_study.csv", index=False, float_format="%.6g")
        plot_degree_study(table, out / "degree_study.png", limits_pct=limits,
                          chosen=summary["smallest_degree"]["all"])
        write_json(out / "degree_study.json", provenance(config, **summary))
    return table, summary


def plot_degree_study(table: pd.DataFrame, path, *, limits_pct: Mapping[str, float] | None = None,
                      chosen: int | None = None) -> Path:
    """Fig. 10-style PNG: E_EI, E_FI, E_Sp, E_R, volume error and time per block vs degree."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    limits = limits_pct or {}
    panels = [(f"E_{k}_pct", f"$E_{{{k}}}$ (%)", limits.get(k)) for k in ERROR_COLUMNS
              if f"E_{k}_pct" in table]
    panels += [("E_V_pct", "volume error (%)", None), ("total_s", "time per block (s)", None)]
    fig, axs = plt.subplots(2, 3, figsize=(13, 7.5), constrained_layout=True)
    for ax, (col, label, lim) in zip(axs.ravel(), panels):
        for name, g in table.groupby("mesh", sort=False):
            ax.plot(g["degree"], g[col], marker="o", ms=3, label=str(name))
        if lim is not None:
            ax.axhline(lim, color="k", ls="--", lw=1, label=f"limit {lim:g} %")
        if chosen is not None:
            ax.axvline(chosen, color="tab:red", ls=":", lw=1.2, label=f"n = {chosen}")
        ax.set_xlabel("SH degree n")
        ax.set_ylabel(label)
        if col.startswith("E_") and (table[col] > 0).all():
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    for ax in axs.ravel()[len(panels):]:
        ax.axis("off")
    axs.ravel()[0].legend(fontsize=8)
    fig.suptitle("SH reconstruction error vs degree (Eq. 15, cf. Fig. 10 of Zhang et al. 2021)")
    p = Path(path)
    fig.savefig(p, dpi=130)
    plt.close(fig)
    return p
