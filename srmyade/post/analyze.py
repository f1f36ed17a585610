"""``analyze``: run directories -> per-run metrics, strength.csv, bands, figures, report.html."""
from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from srmyade.errors import InputError
from srmyade.post.band import band_thickness
from srmyade.post.mohr_coulomb import fit_mohr_coulomb
from srmyade.post.parse import RunData, read_lab_csv, read_rotation_snapshot, read_run
from srmyade.post.stages import run_metrics
from srmyade.progress import get_logger, progress
from srmyade.provenance import provenance, write_json

__all__ = ["analyze", "strength_table", "band_table"]

log = get_logger("post")

STRENGTH_COLUMNS = ["variant", "cohesion_kpa", "friction_angle_deg", "r2", "n_tests",
                    "cohesion_ci_low_kpa", "cohesion_ci_high_kpa", "friction_angle_ci_low_deg",
                    "friction_angle_ci_high_deg", "confidence", "source", "n_peak_at_end",
                    "materials_profile"]
RUN_COLUMNS = ["run", "variant", "materials_profile", "normal_stress_kpa", "status", "complete",
               "peak_shear_stress_kpa",
               "shear_disp_at_peak_mm", "peak_at_end", "residual_shear_stress_kpa",
               "max_contraction_mm", "shear_disp_at_max_contraction_mm", "final_vertical_disp_mm",
               "dilation_after_contraction_mm", "cracks_tensile", "cracks_shear", "cracks_total",
               "tensile_fraction", "disp_A_mm", "disp_B_mm", "disp_C_mm", "final_shear_disp_mm",
               "normal_stress_dev_pct"]
BAND_COLUMNS = ["run", "variant", "normal_stress_kpa", "shear_disp_mm", "nearest_stage",
                "thickness_mm", "z_low_mm", "z_high_mm", "threshold_rad", "bin_mm", "n_balls"]


def _usable_for_strength(m: dict) -> bool:
    """A peak counts for the envelope if the run finished, or passed its peak before stopping."""
    return bool(m["complete"] or not m["peak_at_end"])


def strength_table(metrics: list[dict], *, confidence: float = 0.95,
                   lab: pd.DataFrame | None = None) -> tuple[list[dict], list[str]]:
    """Mohr-Coulomb fit per variant (and of the lab peaks when given).

    Returns
    -------
    (rows, notes)
        ``rows`` are dicts with ``STRENGTH_COLUMNS`` (``source`` = ``dem`` or ``lab``); a variant
        with fewer than two usable normal stresses gets a note instead of a row.
    """
    rows, notes = [], []
    variants = list(dict.fromkeys(m["variant"] for m in metrics))
    groups = [(v, [m for m in metrics if m["variant"] == v], "dem") for v in variants]
    if lab is not None:
        peaks = lab.groupby("normal_stress_kpa")["shear_stress_kpa"].max()
        groups.append(("lab", [{"normal_stress_kpa": s, "peak_shear_stress_kpa": p, "complete": True,
                                "peak_at_end": False} for s, p in peaks.items()], "lab"))
    for variant, ms, source in groups:
        use = [m for m in ms if _usable_for_strength(m)]
        if len(use) < len(ms):
            notes.append(f"{variant}: {len(ms) - len(use)} run(s) stopped before their peak left out "
                         "of the strength fit")
        sig = [m["normal_stress_kpa"] for m in use]
        if len(set(sig)) < 2:
            notes.append(f"{variant}: no Mohr-Coulomb fit (tests at {len(set(sig))} normal stress(es); "
                         "2 or more needed)")
            continue
        fit = fit_mohr_coulomb(sig, [m["peak_shear_stress_kpa"] for m in use], confidence=confidence)
        fit["variant"], fit["source"] = variant, source
        at_end = sorted(m["normal_stress_kpa"] for m in use if m["peak_at_end"])
        fit["n_peak_at_end"] = len(at_end)
        fit["materials_profile"] = ", ".join(sorted({str(m.get("materials_profile", "lab")) for m in use}))
        if at_end:
            notes.append(f"{variant}: the Mohr-Coulomb fit used end values at "
                         f"{', '.join(f'{s:g}' for s in at_end)} kPa (τ still rising at the end of "
                         "the test, no peak reached): c and φ are lower bounds there")
        if fit["cohesion_kpa"] < 0:
            notes.append(f"{variant}: fitted cohesion is negative ({fit['cohesion_kpa']:.1f} kPa)")
        rows.append({k: fit.get(k) for k in STRENGTH_COLUMNS})
    return rows, notes


def _nearest_stage(disp: float, stages: dict) -> str:
    names = ("A", "B", "C")
    return min(names, key=lambda n: abs(stages[n]["shear_disp_mm"] - disp))


def _slab_cracks(run: RunData, snap: pd.DataFrame, disp: float) -> pd.DataFrame:
    cr = run.cracks
    if cr.empty:
        return cr
    yc = 0.5 * (snap["y_mm"].min() + snap["y_mm"].max())
    half = 0.5 * float(np.ptp(snap["y_mm"])) + float(snap["radius_mm"].max())
    sel = (np.abs(cr["y_mm"] - yc) <= half) & (cr["shear_disp_mm"] <= disp + 1e-9)
    return cr[sel]


def band_table(run: RunData, stages: dict, *, median_factor: float = 3.0,
               bin_mm: float | None = None) -> list[dict]:
    """Band thickness at every rotation snapshot of a run; each row also keeps its data.

    Rows carry ``BAND_COLUMNS`` plus private keys ``_snapshot`` (DataFrame) and ``_band`` (the
    :func:`band_thickness` dict) used by the Fig. 18 plot.
    """
    rows = []
    for disp, path in run.rotation_files.items():
        snap = read_rotation_snapshot(path)
        band = band_thickness(snap["z_mm"], snap["rot_y_rad"], radius_mm=snap["radius_mm"],
                              shear_plane_z_mm=run.shear_plane_z_mm, bin_mm=bin_mm,
                              median_factor=median_factor)
        rows.append({"run": run.name, "variant": run.variant,
                     "normal_stress_kpa": run.normal_stress_kpa, "shear_disp_mm": disp,
                     "nearest_stage": _nearest_stage(disp, stages),
                     "thickness_mm": band["thickness_mm"], "z_low_mm": band["z_low_mm"],
                     "z_high_mm": band["z_high_mm"], "threshold_rad": band["threshold_rad"],
                     "bin_mm": band["bin_mm"], "n_balls": band["n_balls"],
                     "_snapshot": snap, "_band": band})
    return rows


def _coerce_cfg(cfg):
    from srmyade.config import Config, load_config

    if cfg is None:
        return load_config("paper")
    if isinstance(cfg, Config):
        return cfg
    return load_config(cfg)


def _unique_names(runs: list[RunData]) -> None:
    seen: dict[str, int] = {}
    for r in runs:
        seen[r.name] = seen.get(r.name, 0) + 1
    for r in runs:
        if seen[r.name] > 1:
            r.name = f"{r.run_dir.parent.name}/{r.run_dir.name}"


def _representative(runs: list[RunData], variant: str, need_rotations: bool = False) -> RunData | None:
    """The run shown in Figs. 17/18 for a variant: highest normal stress, complete runs first."""
    cand = [r for r in runs if r.variant == variant and (r.rotation_files or not need_rotations)]
    if not cand:
        return None
    return max(cand, key=lambda r: (r.complete, r.normal_stress_kpa))


def _rotation_panels(rows: list[dict], stages: dict, n_max: int = 3) -> list[dict]:
    """Snapshots for Fig. 18: the one nearest each of A, B, C, topped up with the others
    (spread over the test) when stages share a snapshot, in displacement order."""
    chosen: dict[int, str] = {}
    for name in ("A", "B", "C"):
        k = min(range(len(rows)), key=lambda i: abs(rows[i]["shear_disp_mm"] - stages[name]["shear_disp_mm"]))
        tag = f"{name} (at {stages[name]['shear_disp_mm']:.2f} mm)"
        chosen[k] = chosen[k] + ", " + tag if k in chosen else "nearest " + tag
    rest = [i for i in range(len(rows)) if i not in chosen]
    while rest and len(chosen) < n_max:
        far = max(rest, key=lambda i: min(abs(rows[i]["shear_disp_mm"] - rows[j]["shear_disp_mm"])
                                          for j in chosen))
        chosen[far] = "snapshot"
        rest.remove(far)
    return [{"label": chosen[k], "shear_disp_mm": rows[k]["shear_disp_mm"],
             "snapshot": rows[k]["_snapshot"], "band": rows[k]["_band"]}
            for k in sorted(chosen, key=lambda i: rows[i]["shear_disp_mm"])]


def _figures(runs, metrics, strength_rows, bands, lab, out: Path, cfg) -> dict[str, Path]:
    from srmyade.post import plots

    dpi = cfg.post.dpi
    figs: dict[str, Path] = {}
    figs["fig16a"] = plots.plot_curves(runs, "shear_stress", out / "fig16a_shear_stress.png", lab=lab, dpi=dpi)
    figs["fig16b"] = plots.plot_curves(runs, "dilation", out / "fig16b_vertical_disp.png", lab=lab, dpi=dpi)
    figs["fig16c"] = plots.plot_curves(runs, "cracks", out / "fig16c_cracks.png", dpi=dpi)
    by_name = {m["run"]: m for m in metrics}
    for variant in dict.fromkeys(r.variant for r in runs):
        rep = _representative(runs, variant)
        figs[f"fig17_{variant}"] = plots.plot_stages(
            rep, by_name[rep.name]["stages"], out / f"fig17_stages_{variant}.png", dpi=dpi)
        rep = _representative(runs, variant, need_rotations=True)
        if rep is None:
            continue
        rows = [b for b in bands if b["run"] == rep.name]
        stages = by_name[rep.name]["stages"]
        panels = [{**panel, "shear_plane_z_mm": rep.shear_plane_z_mm,
                   "cracks": _slab_cracks(rep, panel["snapshot"], panel["shear_disp_mm"])}
                  for panel in _rotation_panels(rows, stages)]
        figs[f"fig18_{variant}"] = plots.plot_rotation_maps(
            panels, out / f"fig18_rotation_{variant}.png", dpi=dpi,
            title=f"Particle rotation in the mid-section, {rep.label}\n"
                  "snapshots nearest A (max contraction), B (peak), C (end)")
    points = {}
    for variant in dict.fromkeys(m["variant"] for m in metrics):
        ms = [m for m in metrics if m["variant"] == variant]
        points[variant] = ([m["normal_stress_kpa"] for m in ms], [m["peak_shear_stress_kpa"] for m in ms],
                           [_usable_for_strength(m) and m["complete"] for m in ms],
                           [bool(m["peak_at_end"]) for m in ms])
    if lab is not None:
        peaks = lab.groupby("normal_stress_kpa")["shear_stress_kpa"].max()
        points["lab"] = (list(peaks.index), list(peaks.values), [True] * len(peaks), [False] * len(peaks))
    paper = None
    if any(v == "soil" for v in points):
        paper = {"paper soil DEM": (cfg.paper.soil_dem_cohesion_kpa, cfg.paper.soil_dem_friction_deg)}
    figs["fig19"] = plots.plot_strength(points, {r["variant"]: {**r, "tan_phi": np.tan(np.radians(
        r["friction_angle_deg"]))} for r in strength_rows}, out / "fig19_strength.png", dpi=dpi,
        paper=paper)
    return figs


def analyze(run_dirs: Iterable[str | Path], out_dir: str | Path, *, lab_csv: str | Path | None = None,
            cfg=None) -> dict:
    """Analyse direct shear run directories: metrics, strength, band, figures and report.

    Parameters
    ----------
    run_dirs : iterable of str or Path
        Run directories (``srmyade run dst``). Runs that stopped early are used as far as they
        go and marked; a directory without usable records is skipped with a note.
    out_dir : str or Path
        Where ``runs.csv``, ``strength.csv``, ``bands.csv``, ``analysis.json``, the PNG figures
        and ``report.html`` are written.
    lab_csv : str or Path, optional
        Measured lab curves (columns ``normal_stress_kpa, shear_disp_mm, shear_stress_kpa``,
        optional ``vertical_disp_mm``) overlaid on Fig. 16a/b and fitted as variant ``lab``.
    cfg : Config, optional
        Uses its ``post`` section (residual fraction, confidence, band threshold, dpi) and the
        paper reference values; default the ``paper`` preset.

    Returns
    -------
    dict
        ``out_dir``, ``runs`` (list of per-run metric dicts), ``strength`` (rows of
        strength.csv), ``bands`` (rows of bands.csv), ``figures`` (name -> PNG path), ``files``
        (name -> path of every table and the report), ``notes`` (list of str), ``skipped``
        (directory -> reason).

    Raises
    ------
    InputError
        If no directory could be read (the message gives the first reason), or the lab CSV is bad.

    Notes
    -----
    Per run: peak (first maximum of τ), residual (mean τ over the last ``post.residual_fraction``
    of the displacement), stages O-A-B-C (:func:`~srmyade.post.stages.detect_stages`), crack
    counts. Per variant: τ_peak = c + σ tan φ (:func:`~srmyade.post.mohr_coulomb.fit_mohr_coulomb`).
    Band: :func:`~srmyade.post.band.band_thickness` on every rotation snapshot.
    """
    cfg = _coerce_cfg(cfg)
    pc = cfg.post
    run_dirs = [Path(p) for p in run_dirs]
    if not run_dirs:
        raise InputError("analyze: no run directories given; pass one or more directories written "
                         "by `srmyade run dst`")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs: list[RunData] = []
    skipped: dict[str, str] = {}
    for d in progress(run_dirs, desc="reading runs", unit="run"):
        try:
            runs.append(read_run(d))
        except InputError as exc:
            skipped[str(d)] = str(exc)
            log.warning("skipping %s: %s", d, exc)
    if not runs:
        first = next(iter(skipped.values()))
        raise InputError(f"analyze: none of the {len(run_dirs)} run directories is usable; first: {first}")
    runs.sort(key=lambda r: (r.variant, r.normal_stress_kpa))
    _unique_names(runs)
    lab = read_lab_csv(lab_csv) if lab_csv is not None else None

    metrics = [run_metrics(r, residual_fraction=pc.residual_fraction) for r in runs]
    strength_rows, notes = strength_table(metrics, confidence=pc.confidence, lab=lab)
    bands: list[dict] = []
    for r, m in zip(runs, metrics):
        try:
            bands += band_table(r, m["stages"], median_factor=pc.band_median_factor, bin_mm=pc.band_bin_mm)
        except InputError as exc:
            notes.append(f"{r.name}: band not measured ({exc})")
    for r in runs:
        if not r.complete:
            notes.append(f"{r.name}: marked '{r.status}', incomplete — " + "; ".join(r.notes))
    for d, why in skipped.items():
        notes.append(f"skipped {d}: {why}")

    figures = _figures(runs, metrics, strength_rows, bands, lab, out, cfg)
    files = {
        "runs_csv": out / "runs.csv",
        "strength_csv": out / "strength.csv",
        "bands_csv": out / "bands.csv",
        "analysis_json": out / "analysis.json",
        "report_html": out / "report.html",
    }
    pd.DataFrame([{k: m[k] for k in RUN_COLUMNS} for m in metrics], columns=RUN_COLUMNS).to_csv(
        files["runs_csv"], index=False)
    pd.DataFrame(strength_rows, columns=STRENGTH_COLUMNS).to_csv(files["strength_csv"], index=False)
    band_rows = [{k: b[k] for k in BAND_COLUMNS} for b in bands]
    pd.DataFrame(band_rows, columns=BAND_COLUMNS).to_csv(files["bands_csv"], index=False)
    run_records = [{**{k: v for k, v in m.items()}, "provenance": r.provenance,
                    "run_dir": str(r.run_dir.resolve()), "summary": r.summary}
                   for r, m in zip(runs, metrics)]
    write_json(files["analysis_json"], provenance(
        cfg, stage="analyze", runs=run_records, strength=strength_rows, bands=band_rows,
        notes=notes, skipped=skipped, lab_csv=str(lab_csv) if lab_csv else None))

    from srmyade.post.report import write_report

    write_report(files["report_html"], runs=runs, metrics=metrics, strength=strength_rows,
                 bands=band_rows, figures=figures, notes=notes, cfg=cfg,
                 lab_csv=str(lab_csv) if lab_csv else None)
    return {"out_dir": out, "runs": metrics, "strength": strength_rows, "bands": band_rows,
            "figures": figures, "files": files, "notes": notes, "skipped": skipped}
