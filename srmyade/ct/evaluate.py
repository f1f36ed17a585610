"""Scoring a CT segmentation against a phantom's ground truth (used by tests and benchmarks).

Blocks and fractures of ``blocks.csv`` / ``fractures.csv`` rows are matched to
the truth of :func:`srmyade.ct.make_phantom` by centroid distance, one to one.
Fractures are scored strictly (:func:`match_fractures`: every fracture of a
parallel pair is one truth entry) or as a scan can resolve them
(:func:`score_fractures`: a pair whose rock bridge is narrower than 2 voxels is
one truth entry, their union).
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

__all__ = ["read_rows", "match_blocks", "match_fractures", "fracture_truth", "resolvable_fracture_truth",
           "score_fractures"]


def read_rows(path: str | Path) -> list[dict]:
    """Rows of a CSV file as dicts of strings."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _centroids_xyz(rows: list[dict]) -> np.ndarray:
    return np.array([[float(r[f"centroid_{a}_mm"] or "nan") for a in "xyz"] for r in rows]).reshape(-1, 3)


def _greedy(dist: np.ndarray, limit: np.ndarray) -> list[int]:
    """One-to-one assignment (truth row -> detected column, -1 if none), closest pairs first."""
    out = [-1] * dist.shape[0]
    if dist.size == 0:
        return out
    used: set[int] = set()
    for flat in np.argsort(dist, axis=None):
        i, j = np.unravel_index(flat, dist.shape)
        if dist[i, j] > limit[i]:
            break
        if out[i] < 0 and j not in used:
            out[i] = int(j)
            used.add(int(j))
    return out


def match_blocks(rows: list[dict], truth: dict, *, tol_frac: float = 0.25) -> list[int]:
    """Index into ``rows`` of each truth block (-1: not found) by mesh centroid.

    A truth block matches a row whose centroid is within ``tol_frac`` D of its centre.
    """
    cents = _centroids_xyz(rows)
    tc = np.array([b["center_mm"][::-1] for b in truth["blocks"]]).reshape(-1, 3)  # (z, y, x) -> (x, y, z)
    dist = np.linalg.norm(tc[:, None, :] - cents[None, :, :], axis=-1) if len(cents) else np.zeros((len(tc), 0))
    return _greedy(dist, np.array([tol_frac * b["D_mm"] for b in truth["blocks"]]))


def fracture_truth(truth: dict) -> list[dict]:
    """Flat list of the truth fractures with their block index (``block``) and l_fa >= l_fb >= l_fc."""
    out = []
    for i, b in enumerate(truth["blocks"]):
        for f in b["fractures"]:
            lf = np.sort(2.0 * np.asarray(f["half_extents_mm"]))[::-1]
            out.append(dict(f, block=i, lfa_mm=float(lf[0]), lfb_mm=float(lf[1]), lfc_mm=float(lf[2])))
    return out


def match_fractures(frows: list[dict], truth: dict, *, tol_mm: float = 1.5) -> tuple[list[dict], list[int]]:
    """Truth fractures and, for each, the index into ``frows`` of its match (-1: missed).

    A truth fracture matches a detected one whose centroid is within
    ``max(tol_mm, l_fc)`` of its centre; closest pairs are assigned first.
    """
    tf = fracture_truth(truth)
    cents = _centroids_xyz(frows)
    tc = np.array([f["center_mm"][::-1] for f in tf]).reshape(-1, 3)
    dist = np.linalg.norm(tc[:, None, :] - cents[None, :, :], axis=-1) if len(cents) else np.zeros((len(tc), 0))
    return tf, _greedy(dist, np.array([max(tol_mm, f["lfc_mm"]) for f in tf]))


def _union_of_pair(tf: list[dict], i: int, j: int) -> dict:
    """One truth entry for a parallel pair of fractures a scan cannot resolve (their union).

    The centre is the volume-weighted centroid of the two voids (where the void-fraction
    centroid of one merged detection lies), l_fa/l_fb the larger member's, l_fc the summed
    aperture ``t_i + t_j`` (the void thickness across both, which is what a merged detection's
    aperture map measures; the rock bridge is not void) and ``span_mm`` the outer thickness
    ``t_i + gap + t_j`` along the normal.
    """
    a, b = tf[i], tf[j]
    va, vb = a["volume_mm3"], b["volume_mm3"]
    ca, cb = np.asarray(a["center_mm"], float), np.asarray(b["center_mm"], float)
    normal = np.asarray(a["rotation"], float)[:, 2]
    return {"block": a["block"], "members": [i, j], "gap_vox": a["gap_vox"],
            "center_mm": ((va * ca + vb * cb) / (va + vb)).tolist(),
            "lfa_mm": max(a["lfa_mm"], b["lfa_mm"]), "lfb_mm": max(a["lfb_mm"], b["lfb_mm"]),
            "lfc_mm": a["lfc_mm"] + b["lfc_mm"], "thickness_vox": a["thickness_vox"] + b["thickness_vox"],
            "span_mm": float(abs((cb - ca) @ normal) + 0.5 * (a["lfc_mm"] + b["lfc_mm"])),
            "volume_mm3": va + vb}


def resolvable_fracture_truth(truth: dict, *, min_gap_vox: float = 2.0) -> list[dict]:
    """Truth fractures as a scan can tell them apart: a pair closer than ``min_gap_vox`` is one.

    Parameters
    ----------
    truth : dict
        Ground truth of :func:`srmyade.ct.make_phantom`.
    min_gap_vox : float
        Two parallel fractures whose rock bridge is at least this many voxels (along
        their normal) are two fractures; closer ones are one truth entry, their union
        (:func:`_union_of_pair`), with ``members`` = the indices in :func:`fracture_truth`.

    Returns
    -------
    list of dict
        Single fractures as in :func:`fracture_truth` (with ``members`` = [own index]) and unions.
    """
    tf = fracture_truth(truth)
    first = {}
    for k, f in enumerate(tf):
        first.setdefault(f["block"], k)
    out, used = [], set()
    for k, f in enumerate(tf):
        if k in used:
            continue
        mate = first[f["block"]] + f["pair"] if "pair" in f else None
        if mate is not None and f["gap_vox"] < min_gap_vox:
            used.update((k, mate))
            out.append(_union_of_pair(tf, min(k, mate), max(k, mate)))
        else:
            out.append(dict(f, members=[k]))
    return out


def score_fractures(frows: list[dict], truth: dict, *, min_gap_vox: float = 2.0, tol_mm: float = 1.5) -> dict:
    """Match detections to the resolvable truth (pairs closer than ``min_gap_vox`` voxels are one fracture).

    Parameters
    ----------
    frows : list of dict
        Rows of ``fractures.csv``.
    truth : dict
        Ground truth of :func:`srmyade.ct.make_phantom`.
    min_gap_vox : float
        See :func:`resolvable_fracture_truth`.
    tol_mm : float
        A truth entry matches a detection whose centroid is within ``max(tol_mm, l_fc)``
        of its centre (``span_mm`` for a union); closest pairs are assigned first.

    Returns
    -------
    dict
        ``truth`` (resolvable entries), ``match`` (index into ``frows`` per entry, -1: missed),
        ``n_detected``, ``n_true`` (detections matched to an entry, plus those matching a member
        of an already matched union: a pair the scan did resolve is not a false positive),
        ``n_resolved_extra`` (the latter).
    """
    rt = resolvable_fracture_truth(truth, min_gap_vox=min_gap_vox)
    tf = fracture_truth(truth)
    cents = _centroids_xyz(frows)
    tc = np.array([f["center_mm"][::-1] for f in rt]).reshape(-1, 3)
    dist = np.linalg.norm(tc[:, None, :] - cents[None, :, :], axis=-1) if len(cents) else np.zeros((len(tc), 0))
    limit = np.array([max(tol_mm, f.get("span_mm", f["lfc_mm"])) for f in rt])
    match = _greedy(dist, limit)
    used = {m for m in match if m >= 0}
    extra = 0
    for f, m in zip(rt, match):
        if m < 0 or len(f["members"]) < 2:
            continue
        for k in f["members"]:
            d = np.linalg.norm(cents - np.asarray(tf[k]["center_mm"][::-1]), axis=1)
            free = [j for j in np.argsort(d) if j not in used and d[j] <= max(tol_mm, tf[k]["lfc_mm"])]
            if free:
                used.add(int(free[0]))
                extra += 1
    return {"truth": rt, "match": match, "n_detected": len(frows), "n_true": len(used), "n_resolved_extra": extra}
