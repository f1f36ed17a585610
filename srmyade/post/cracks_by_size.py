"""Cracks per block-size class of DST runs (issue 18: which blocks break at a stress).

A run directory holds ``cracks.csv`` (one row per broken bond; ``block`` = the block index, the
``ball_owner`` of ``sample.npz``), ``sample.npz`` (``block_size_mm`` = D of each block) and
``spec.json`` (the variant, and the config whose gradation gives the size classes). For each
class the table gives the blocks, the bonds the variant runs with, the cracks, cracks per
block and the fraction of the bonds broken.

Command line::

    python -m srmyade.post.cracks_by_size RUN_DIR... [--edges-mm 20 30 40 45] [--phase shear]
"""
from __future__ import annotations

import argparse
import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from srmyade.errors import InputError
from srmyade.yade_scripts import srm_contract as contract

__all__ = ["COLUMNS", "cracks_by_size", "cracks_by_size_runs", "class_edges_mm", "markdown_table",
           "main"]

COLUMNS = ("D_min_mm", "D_max_mm", "n_blocks", "n_blocks_cracked", "n_bonds", "n_cracks",
           "cracks_per_block", "fraction_bonds_broken")


def class_edges_mm(gradation: Sequence[dict], D_mm: np.ndarray | None = None) -> np.ndarray:
    """Class edges (mm) of a gradation: the sorted bounds ``d_min_mm``/``d_max_mm`` of its classes.

    Parameters
    ----------
    gradation : sequence of dict
        ``generation.gradation`` rows (``d_min_mm``, ``d_max_mm``).
    D_mm : ndarray, optional
        Block sizes; the outer edges are widened to hold every one of them.

    Returns
    -------
    ndarray
        Increasing edges, at least two.
    """
    edges = sorted({float(c["d_min_mm"]) for c in gradation} | {float(c["d_max_mm"]) for c in gradation})
    if len(edges) < 2:
        raise InputError("the gradation gives no size class; pass the class edges (--edges-mm)")
    edges = np.array(edges)
    if D_mm is not None and len(D_mm):
        edges[0], edges[-1] = min(edges[0], float(np.min(D_mm))), max(edges[-1], float(np.max(D_mm)))
    return edges


def _class_of(D_mm: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Class index of each size: class ``i`` is ``edges[i] < D <= edges[i+1]`` (the first also
    holds ``D = edges[0]``)."""
    return np.searchsorted(edges[1:-1], D_mm, side="left")


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read ({exc}); is this a run directory?") from None


def _crack_blocks(path: Path, phase: str | None) -> np.ndarray:
    """The ``block`` column of ``cracks.csv`` (rows of ``phase`` only, when given); empty when
    the file has no rows."""
    if not path.is_file():
        raise InputError(f"{path} not found: the run has not written its cracks (run it first)")
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if rows and "block" not in rows[0]:
        raise InputError(f"{path}: no `block` column (written by run_dst.py since spec_version 3)")
    return np.array([int(r["block"]) for r in rows if phase is None or r["phase"] == phase], int)


def _variant_bonds_per_block(npz_path: Path, variant: str) -> tuple[np.ndarray, np.ndarray]:
    """Block sizes D (mm) and the number of bonds of each block in the variant's ball set."""
    with np.load(npz_path, allow_pickle=False) as d:
        D_mm = np.asarray(d["block_size_mm"], float)
        sel = contract.select_variant(d, variant, str(npz_path))
    bonds = np.asarray(sel["bonds"], int).reshape(-1, 2)
    owner = np.asarray(sel["owner"], int)
    n_bonds = np.bincount(owner[bonds[:, 0]], minlength=len(D_mm)) if len(bonds) else np.zeros(len(D_mm), int)
    return D_mm, n_bonds


def _class_rows(D_mm: np.ndarray, n_bonds: np.ndarray, crack_block: np.ndarray,
                edges: np.ndarray) -> list[dict]:
    """Aggregate blocks, bonds and cracks per size class."""
    n_cracks = np.bincount(crack_block, minlength=len(D_mm))[: len(D_mm)]
    cls = _class_of(D_mm, edges)
    rows = []
    for i in range(len(edges) - 1):
        m = cls == i
        nb, nbond, ncr = int(m.sum()), int(n_bonds[m].sum()), int(n_cracks[m].sum())
        rows.append({"D_min_mm": float(edges[i]), "D_max_mm": float(edges[i + 1]), "n_blocks": nb,
                     "n_blocks_cracked": int(np.count_nonzero(n_cracks[m])), "n_bonds": nbond,
                     "n_cracks": ncr, "cracks_per_block": ncr / nb if nb else math.nan,
                     "fraction_bonds_broken": ncr / nbond if nbond else math.nan})
    return rows


def cracks_by_size(run_dir: str | Path, *, edges_mm: Sequence[float] | None = None,
                   sample: str | Path | None = None, phase: str | None = None) -> list[dict]:
    """Cracks per block-size class of one DST run.

    Parameters
    ----------
    run_dir : path
        Run directory with ``spec.json`` and ``cracks.csv``.
    edges_mm : sequence of float, optional
        Class edges (mm, increasing); default the gradation of the run's config
        (``spec.json`` provenance), widened to hold every block.
    sample : path, optional
        ``sample.npz`` of the run; default the copy in the run directory.
    phase : {"consolidation", "shear"}, optional
        Count only the cracks of this phase; default all.

    Returns
    -------
    list of dict
        One row per class, keys :data:`COLUMNS`: ``n_bonds`` are the bonds the run's variant
        starts with (``srm_contract.select_variant``: ``bonds`` for fractured, ``bonds_intact``
        for intact, none for unbreakable); ``cracks_per_block`` and ``fraction_bonds_broken``
        are NaN for a class without blocks or bonds.

    Raises
    ------
    InputError
        Not a run directory, no ``cracks.csv``, a crack naming a block the sample lacks, or
        edges that are not increasing.
    """
    run = Path(run_dir)
    spec = _read_json(run / "spec.json")
    npz = Path(sample) if sample is not None else run / spec.get("sample", "sample.npz")
    D_mm, n_bonds = _variant_bonds_per_block(npz, spec["variant"])
    blocks = _crack_blocks(run / "cracks.csv", phase)
    if len(blocks) and (blocks.min() < 0 or blocks.max() >= len(D_mm)):
        raise InputError(f"{run / 'cracks.csv'}: block {int(blocks.max())} not in {npz} "
                         f"({len(D_mm)} blocks): the run's sample is not this one")
    if edges_mm is None:
        gradation = spec["provenance"]["config"]["generation"]["gradation"]
        edges = class_edges_mm(gradation, D_mm)
    else:
        edges = np.asarray(edges_mm, float)
        if len(edges) < 2 or np.any(np.diff(edges) <= 0):
            raise InputError(f"class edges {list(edges_mm)}: need at least two, increasing")
    return _class_rows(D_mm, n_bonds, blocks, edges)


def cracks_by_size_runs(run_dirs: Sequence[str | Path], **kw) -> list[dict]:
    """:func:`cracks_by_size` of several runs, each row led by ``run, variant, normal_stress_kpa``."""
    out = []
    for r in run_dirs:
        spec = _read_json(Path(r) / "spec.json")
        head = {"run": Path(r).name, "variant": spec["variant"],
                "normal_stress_kpa": float(spec["normal_stress_kpa"])}
        out += [dict(head, **row) for row in cracks_by_size(r, **kw)]
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return "–" if math.isnan(v) else f"{v:.3g}" if abs(v) < 1 else f"{v:.4g}"
    return str(v)


def markdown_table(rows: list[dict]) -> str:
    """Rows of :func:`cracks_by_size_runs` as a Markdown table (classes as ``D_min–D_max``)."""
    cols = [c for c in rows[0] if c not in ("D_min_mm", "D_max_mm")] if rows else []
    cols.insert(cols.index("n_blocks") if "n_blocks" in cols else 0, "D_mm")
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        r = dict(r, D_mm=f"{r['D_min_mm']:g}–{r['D_max_mm']:g}")
        lines.append("| " + " | ".join(_fmt(r[c]) for c in cols) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m srmyade.post.cracks_by_size RUN_DIR...``: print the Markdown table."""
    ap = argparse.ArgumentParser(prog="python -m srmyade.post.cracks_by_size",
                                 description="cracks per block-size class of DST run directories")
    ap.add_argument("runs", nargs="+", help="run directories (spec.json, cracks.csv, sample.npz)")
    ap.add_argument("--edges-mm", type=float, nargs="+", help="class edges (default: the gradation)")
    ap.add_argument("--phase", choices=("consolidation", "shear"), help="count one phase only")
    a = ap.parse_args(argv)
    print(markdown_table(cracks_by_size_runs(a.runs, edges_mm=a.edges_mm, phase=a.phase)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
