"""Scoring a CT segmentation against a phantom's ground truth (used by tests and benchmarks).

Blocks and fractures of ``blocks.csv`` / ``fractures.csv`` rows are matched to
the truth of :func:`srmyade.ct.make_phantom` by centroid distance, one to one.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

__all__ = ["read_rows", "match_blocks", "match_fractures", "fracture_truth"]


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
