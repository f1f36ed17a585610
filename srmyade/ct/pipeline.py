"""``segment_to_dir``: a CT scan in, labelled blocks, fracture meshes and tables out."""
from __future__ import annotations

import csv
import dataclasses
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from srmyade.ct.fractures import block_fractures, block_voids
from srmyade.ct.io import check_spacing, read_scan, write_labels
from srmyade.ct.mesh import mask_to_mesh
from srmyade.ct.segment import segment_blocks
from srmyade.ct.threshold import void_level
from srmyade.errors import InputError, SrmyadeError
from srmyade.morphology import BLOCKS_CSV_COLUMNS, FRACTURES_CSV_COLUMNS
from srmyade.progress import get_logger, progress
from srmyade.provenance import provenance, write_json

__all__ = ["segment_to_dir", "BLOCK_COLUMNS", "FRACTURE_COLUMNS"]

_LOG = get_logger("ct")

BLOCK_COLUMNS = BLOCKS_CSV_COLUMNS + [
    "r_ins_mm", "centroid_x_mm", "centroid_y_mm", "centroid_z_mm", "n_voxels", "voxel_volume_mm3",
    "threshold_local", "split_from", "mesh_faces", "watertight", "mesh_file"]
FRACTURE_COLUMNS = FRACTURES_CSV_COLUMNS + [
    "centroid_x_mm", "centroid_y_mm", "centroid_z_mm", "n_voxels", "watertight", "mesh_file"]


def _load(scan: Any, voxel_size_mm, default_spacing) -> tuple[np.ndarray, tuple, str]:
    if isinstance(scan, (str, Path)):
        try:
            vol, sp = read_scan(scan, voxel_size_mm=voxel_size_mm)
        except InputError as exc:
            if default_spacing is None or "no voxel size" not in str(exc):
                raise
            vol, sp = read_scan(scan, voxel_size_mm=default_spacing)
        return vol, sp, str(scan)
    if isinstance(scan, tuple) and len(scan) == 2:
        vol, sp = scan
        vol = np.asarray(vol)
        if vol.ndim != 3:
            raise InputError(f"the scan must be a 3D volume (Z, Y, X); got shape {vol.shape}")
        if voxel_size_mm is not None:
            sp = voxel_size_mm
        if sp is None:
            sp = default_spacing
        if sp is None:
            raise InputError("the scan array has no voxel size; pass voxel_size_mm (--voxel-size Z Y X)")
        return vol, check_spacing(sp), "<array>"
    raise InputError(f"scan = {type(scan).__name__}: pass a path or a (volume, spacing_mm) tuple")


def _crop(bbox: Sequence[int], shape: Sequence[int], margin: int) -> tuple[tuple[slice, ...], np.ndarray]:
    lo = np.array([max(bbox[0] - margin, 0), max(bbox[2] - margin, 0), max(bbox[4] - margin, 0)])
    hi = np.array([min(bbox[1] + margin, shape[0]), min(bbox[3] + margin, shape[1]),
                   min(bbox[5] + margin, shape[2])])
    return tuple(slice(a, b) for a, b in zip(lo, hi)), lo


def _fmt(v: Any) -> Any:
    if isinstance(v, (float, np.floating)):
        return "" if not math.isfinite(float(v)) else f"{float(v):.6g}"
    if v is None:
        return ""
    return v


def _write_csv(path: Path, columns: list[str], rows: list[dict]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(r.get(k)) for k in columns})


def _describe_block(row: dict, mesh, k: int, roundness: bool, warnings: list[str]) -> np.ndarray | None:
    """Add the morphology descriptors of block ``k``'s mesh to ``row``; return its principal axes.

    When roundness fails (e.g. no interior point for the inscribed sphere), the block is
    described again without it, so that it keeps its volume, sizes and centroid; the failure
    is recorded in ``warnings``. Returns None when the descriptors fail altogether.
    """
    from srmyade.morphology import describe_mesh, principal_axes

    try:
        row.update(describe_mesh(mesh, roundness=roundness))
    except (SrmyadeError, ValueError) as exc:
        if not roundness:
            warnings.append(f"block {k}: descriptors failed ({exc})")
            return None
        warnings.append(f"block {k}: roundness failed ({exc}); described without it")
        try:
            row.update(describe_mesh(mesh, roundness=False))
        except (SrmyadeError, ValueError) as exc2:
            warnings.append(f"block {k}: descriptors failed ({exc2})")
            return None
    try:
        return principal_axes(mesh)[1]
    except (SrmyadeError, ValueError) as exc:
        warnings.append(f"block {k}: principal axes failed ({exc})")
        return None


def segment_to_dir(scan: Any, out_dir: str | Path, *, cfg, voxel_size_mm: Sequence[float] | None = None,
                   threads: int | None = None) -> dict:
    """Segment a CT scan into blocks and fractures and write every CT output.

    Parameters
    ----------
    scan : str, Path or (ndarray, spacing_mm) tuple
        A scan file/folder (see :func:`srmyade.ct.read_scan`) or a volume with its voxel size.
    out_dir : str or Path
        Output directory (created).
    cfg : srmyade.config.CTConfig
        CT settings (median size, threshold, d_thr, fracture limits, meshing).
    voxel_size_mm : 3 floats, optional
        Voxel size Z Y X (mm); overrides the scan's metadata. ``cfg.voxel_size_mm``
        is used when neither is given.
    threads : int, optional
        Threads of the median filter (default: up to 2).

    Returns
    -------
    dict
        The content of ``ct_summary.json``: counts, thresholds, timings per stage
        (seconds), voxel size, output paths and provenance.

    Raises
    ------
    InputError
        Unreadable scan, missing voxel size, empty/uniform/all-solid scans.

    Notes
    -----
    Writes ``labels.tif`` (0 = matrix, k = block k, ImageJ TIFF with the voxel
    size), ``blocks/block_NNNN.stl`` (filled outer surface, mm),
    ``fractures/block_NNNN_frac_MM.stl``, ``blocks.csv`` and ``fractures.csv``
    (descriptors from :mod:`srmyade.morphology` on the meshes) and
    ``ct_summary.json``. Mesh vertices are (x, y, z) in mm with x the scan
    column, y the row and z the slice; the centre of voxel (i, j, k) (z, y, x
    indices) is at ``(k * sx, j * sy, i * sz)`` (the scikit-image convention).
    """
    from srmyade.morphology import fracture_orientation, principal_axes

    t_all = time.perf_counter()
    out = Path(out_dir)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    vol, sp, source = _load(scan, voxel_size_mm, cfg.voxel_size_mm)
    timings["read_s"] = time.perf_counter() - t0

    seg = segment_blocks(vol, sp, median_size=cfg.median_size, threshold=cfg.threshold,
                         min_block_size_mm=cfg.min_block_size_mm,
                         watershed_min_distance_mm=cfg.watershed_min_distance_mm,
                         watershed_merge_ratio=cfg.watershed_merge_ratio,
                         remove_container=cfg.remove_container, local_threshold=cfg.local_threshold,
                         threads=threads)
    timings.update(seg.stats["timings_s"])
    shape = vol.shape
    thin = bool(cfg.thin_fractures)
    void = void_level(vol, seg.threshold) if thin else None
    if not thin:
        del vol

    out.mkdir(parents=True, exist_ok=True)
    (out / "blocks").mkdir(exist_ok=True)
    (out / "fractures").mkdir(exist_ok=True)
    for old in list((out / "blocks").glob("block_*.stl")) + list((out / "fractures").glob("block_*_frac_*.stl")):
        old.unlink()
    t0 = time.perf_counter()
    write_labels(out / "labels.tif", seg.labels, sp)
    timings["write_labels_s"] = time.perf_counter() - t0

    mesh_opts = dict(presmooth_vox=cfg.mesh_presmooth_vox, smooth_iterations=cfg.smooth_iterations,
                     decimate_faces=cfg.decimate_faces)
    block_rows: list[dict] = []
    frac_rows: list[dict] = []
    warnings: list[str] = []
    if seg.stats.get("layout_warning"):
        warnings.append(seg.stats["layout_warning"])
        _LOG.warning("ct: %s", seg.stats["layout_warning"])
    t_frac = t_mesh = t_desc = 0.0
    voxel_volume = float(np.prod(sp))
    any_decimated = False
    for blk in progress(seg.blocks, desc="ct: meshes", unit="block"):
        k = blk["label"]
        csl, lo = _crop(blk["bbox"], shape, 2)
        solid = seg.labels[csl] == k
        t0 = time.perf_counter()
        if thin:
            voids, vinfo = block_fractures(vol[csl], solid, sp, void_level=void, min_voxels=cfg.min_fracture_voxels,
                                           min_size_mm=cfg.min_fracture_size_mm,
                                           sheet_depth=float(cfg.fracture_sheet_depth))
        else:
            voids, vinfo = block_voids(solid, sp, min_voxels=cfg.min_fracture_voxels,
                                       min_size_mm=cfg.min_fracture_size_mm)
        from scipy import ndimage as ndi

        filled = ndi.binary_fill_holes(solid)
        t_frac += time.perf_counter() - t0
        t0 = time.perf_counter()
        mesh, minfo = mask_to_mesh(filled, sp, origin_vox=lo, **mesh_opts)
        any_decimated |= bool(minfo["decimated"])
        name = f"block_{k:04d}.stl"
        mesh.export(out / "blocks" / name)
        t_mesh += time.perf_counter() - t0
        t0 = time.perf_counter()
        row: dict[str, Any] = {"block_id": k, "n_voxels": blk["n_voxels"],
                               "voxel_volume_mm3": blk["n_voxels_filled"] * voxel_volume,
                               "threshold_local": blk["threshold_local"], "split_from": blk["split_from"],
                               "mesh_faces": minfo["faces"], "watertight": minfo["watertight"],
                               "mesh_file": f"blocks/{name}"}
        block_axes = _describe_block(row, mesh, k, cfg.roundness, warnings)
        t_desc += time.perf_counter() - t0
        nf = int(voids.max()) if voids.size else 0
        row["n_fractures"] = nf
        block_rows.append(row)
        for j in range(1, nf + 1):
            t0 = time.perf_counter()
            fmask = voids == j
            fmesh, finfo = mask_to_mesh(fmask, sp, origin_vox=lo, **mesh_opts)
            fname = f"block_{k:04d}_frac_{j:02d}.stl"
            fmesh.export(out / "fractures" / fname)
            t_mesh += time.perf_counter() - t0
            t0 = time.perf_counter()
            frow: dict[str, Any] = {"block_id": k, "fracture_id": j, "n_voxels": int(fmask.sum()),
                                    "watertight": finfo["watertight"], "mesh_file": f"fractures/{fname}",
                                    "volume_mm3": float(fmesh.volume)}
            try:
                fc, faxes, fext = principal_axes(fmesh)
                frow.update(lfa_mm=float(fext[0]), lfb_mm=float(fext[1]), lfc_mm=float(fext[2]),
                            centroid_x_mm=float(fc[0]), centroid_y_mm=float(fc[1]), centroid_z_mm=float(fc[2]))
                if block_axes is not None:
                    th, ga = fracture_orientation(block_axes, faxes[0])
                    frow.update(theta_deg=float(th), gamma_deg=float(ga))
                if "lfc_mm" in vinfo[j - 1]:   # partial-volume measurement (thin-fracture mode)
                    frow.update({k: vinfo[j - 1][k] for k in ("lfa_mm", "lfb_mm", "lfc_mm", "volume_mm3")})
            except (SrmyadeError, ValueError) as exc:
                warnings.append(f"block {k} fracture {j}: descriptors failed ({exc})")
            t_desc += time.perf_counter() - t0
            frac_rows.append(frow)
    if thin:
        del vol
    timings.update(fractures_s=t_frac, mesh_s=t_mesh, describe_s=t_desc)
    _write_csv(out / "blocks.csv", BLOCK_COLUMNS, block_rows)
    _write_csv(out / "fractures.csv", FRACTURE_COLUMNS, frac_rows)
    timings["total_s"] = time.perf_counter() - t_all
    labelled = int(np.count_nonzero(seg.labels))
    summary = provenance(
        {"ct": dataclasses.asdict(cfg)},
        stage="ct",
        scan=source,
        shape_zyx=list(shape),
        voxel_size_mm=list(sp),
        threshold=seg.threshold,
        threshold_method="given" if cfg.threshold is not None else
        ("otsu+local-halfway" if cfg.local_threshold else "otsu"),
        threshold_local_range=[min((b["threshold_local"] for b in seg.blocks), default=None),
                               max((b["threshold_local"] for b in seg.blocks), default=None)],
        fractures={"method": "enclosed voids + Hessian dark sheets, partial-volume measurement" if thin
                   else "enclosed voids of the binary block", "void_level": void},
        n_blocks=len(block_rows),
        n_fractures=len(frac_rows),
        n_components=seg.stats["n_components"],
        n_components_split=seg.stats["n_components_split"],
        splits=seg.stats["splits"],
        n_too_small=seg.stats["n_too_small"],
        container_found=seg.stats["container_found"],
        solid_fraction=seg.stats["solid_fraction"],
        block_voxel_fraction=labelled / float(np.prod(shape)),
        mesh={"method": "skimage marching_cubes (Lewiner) at 0.5 on the Gaussian-presmoothed 0/1 mask",
              "presmooth_vox": cfg.mesh_presmooth_vox, "taubin_iterations": cfg.smooth_iterations,
              "decimate_faces": cfg.decimate_faces, "decimated": any_decimated,
              "all_watertight": all(r["watertight"] for r in block_rows + frac_rows)},
        timings_s={k: round(v, 3) for k, v in timings.items()},
        warnings=warnings,
        outputs={"labels": "labels.tif", "blocks_csv": "blocks.csv", "fractures_csv": "fractures.csv",
                 "block_meshes": "blocks/", "fracture_meshes": "fractures/"},
    )
    write_json(out / "ct_summary.json", summary)
    _LOG.info("ct: %d blocks, %d fractures -> %s", len(block_rows), len(frac_rows), out)
    return summary
