"""The generated set: ``generated.npz`` layout, loading, and the ``blocks.csv``/``fractures.csv`` tables.

``generated.npz`` (format_version 1; SI lengths unless the name says mm):

=====================  =================  ==================================================
array                  shape              meaning
=====================  =================  ==================================================
format_version         ()                 1
block_coeffs           (K, 2, n+1, n+1)   unit-volume normalised SH shape (complex)
block_scale            (K,)               metres per normalised unit (real = scale x shape)
block_D_mm             (K,)               block size D = l_b (mm)
block_volume_mm3       (K,)               real volume (mm^3) = scale^3 x unit-shape volume
block_class            (K,) int           gradation class index
frac_block             (F,) int           block of each fracture
frac_center            (F, 3)             centre (m) in the block's SH frame
frac_half_extents      (F, 3)             half sizes (m), long >= inter >= short
frac_rotation          (F, 3, 3)          columns = fracture long/inter/short axes (SH frame)
frac_theta_deg         (F,)               theta (Fig. 6)
frac_gamma_deg         (F,)               gamma (Fig. 6)
degree                 ()                 SH degree n
config_json            ()                 the config that made the set (JSON text)
block_axes             (K, 3, 3)          extension: principal axes (rows long/inter/short)
seed                   ()                 extension: master seed
=====================  =================  ==================================================
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srmyade.errors import InputError

__all__ = ["GeneratedSet", "save_generated", "load_generated", "write_blocks_csv",
           "write_fractures_csv", "fracture_table", "FORMAT_VERSION",
           "BLOCK_COLUMNS", "FRACTURE_COLUMNS"]

from srmyade.morphology import BLOCKS_CSV_COLUMNS, FRACTURES_CSV_COLUMNS

FORMAT_VERSION = 1
BLOCK_COLUMNS = BLOCKS_CSV_COLUMNS
FRACTURE_COLUMNS = FRACTURES_CSV_COLUMNS
_REQUIRED = ("format_version", "block_coeffs", "block_scale", "block_D_mm", "block_volume_mm3",
             "block_class", "frac_block", "frac_center", "frac_half_extents", "frac_rotation",
             "frac_theta_deg", "frac_gamma_deg", "degree", "config_json")


@dataclass
class GeneratedSet:
    """Generated blocks (SH shape, scale) and their cuboid fractures (block frame).

    Attributes mirror the arrays of ``generated.npz`` (see module docstring).
    """

    block_coeffs: np.ndarray
    block_scale: np.ndarray
    block_D_mm: np.ndarray
    block_volume_mm3: np.ndarray
    block_class: np.ndarray
    frac_block: np.ndarray
    frac_center: np.ndarray
    frac_half_extents: np.ndarray
    frac_rotation: np.ndarray
    frac_theta_deg: np.ndarray
    frac_gamma_deg: np.ndarray
    degree: int
    config_json: str = "{}"
    block_axes: np.ndarray | None = None
    seed: int | None = None

    @property
    def n_blocks(self) -> int:
        return int(self.block_scale.shape[0])

    @property
    def n_fractures(self) -> int:
        return int(self.frac_block.shape[0])

    @property
    def config(self) -> dict:
        """The generating config as a plain mapping."""
        return json.loads(self.config_json)

    def n_fractures_per_block(self) -> np.ndarray:
        """Fracture count of every block (K,)."""
        return np.bincount(self.frac_block, minlength=self.n_blocks).astype(np.int64)

    def fractures_of(self, k: int) -> np.ndarray:
        """Indices of the fractures of block ``k``."""
        return np.flatnonzero(self.frac_block == k)

    def block_mesh(self, k: int, *, unit: str = "m", lmax_grid: int | None = None):
        """Real-size surface of block ``k`` (``srmyade.sh.reconstruct_mesh``), in m or mm."""
        from srmyade.sh import reconstruct_mesh

        if unit not in ("m", "mm"):
            raise ValueError(f"unit = {unit!r}: use 'm' or 'mm'")
        if not 0 <= k < self.n_blocks:
            raise IndexError(f"block {k} out of range (0..{self.n_blocks - 1})")
        mesh = reconstruct_mesh(self.block_coeffs[k], lmax_grid=lmax_grid)
        mesh.apply_scale(float(self.block_scale[k]) * (1000.0 if unit == "mm" else 1.0))
        return mesh

    def fracture_corners(self, i: int) -> np.ndarray:
        """The 8 corners (m, block frame) of fracture ``i``."""
        signs = np.array([(a, b, c) for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
        return self.frac_center[i] + (signs * self.frac_half_extents[i]) @ self.frac_rotation[i].T

    def arrays(self) -> dict:
        """All arrays for ``numpy.savez``."""
        out = {"format_version": np.int64(FORMAT_VERSION)}
        for name in _REQUIRED[1:]:
            out[name] = getattr(self, name)
        out["degree"] = np.int64(self.degree)
        out["config_json"] = np.array(self.config_json)
        if self.block_axes is not None:
            out["block_axes"] = self.block_axes
        if self.seed is not None:
            out["seed"] = np.int64(self.seed)
        return out


def save_generated(path: str | Path, gs: GeneratedSet) -> Path:
    """Write ``generated.npz`` (compressed); return its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **gs.arrays())
    return path


def load_generated(path: str | Path) -> GeneratedSet:
    """Read a generated set from ``generated.npz`` or a directory holding it.

    Raises
    ------
    InputError
        Missing file, missing arrays or an unknown format version.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "generated.npz"
    if not p.is_file():
        raise InputError(f"{p}: no generated.npz; run `srmyade generate CONFIG --out DIR` first")
    with np.load(p, allow_pickle=False) as z:
        missing = [k for k in _REQUIRED if k not in z.files]
        if missing:
            raise InputError(f"{p}: not a generated set (missing {', '.join(missing)})")
        if int(z["format_version"]) != FORMAT_VERSION:
            raise InputError(f"{p}: format_version {int(z['format_version'])} is not supported "
                             f"(this srmyade reads {FORMAT_VERSION}); regenerate it")
        kw = {k: z[k] for k in _REQUIRED if k not in ("format_version", "degree", "config_json")}
        return GeneratedSet(**kw, degree=int(z["degree"]), config_json=str(z["config_json"]),
                            block_axes=z["block_axes"] if "block_axes" in z.files else None,
                            seed=int(z["seed"]) if "seed" in z.files else None)


def write_blocks_csv(path: str | Path, rows: list[dict]) -> Path:
    """``blocks.csv``: the contract columns first, then the extras of the rows (class, D', ...)."""
    import pandas as pd

    df = pd.DataFrame(rows)
    if df.empty:
        df = pd.DataFrame(columns=BLOCK_COLUMNS)
    extra = [c for c in df.columns if c not in BLOCK_COLUMNS]
    df = df[BLOCK_COLUMNS + extra]
    path = Path(path)
    df.to_csv(path, index=False, float_format="%.6g")
    return path


def fracture_table(gs: GeneratedSet):
    """``fractures.csv`` rows as a DataFrame (mm, degrees); extra columns: centre in mm."""
    import pandas as pd

    fb = gs.frac_block
    fid = np.zeros(fb.shape[0], dtype=np.int64)
    for k in np.unique(fb):
        sel = np.flatnonzero(fb == k)
        fid[sel] = np.arange(sel.size)
    L = 2000.0 * gs.frac_half_extents
    df = pd.DataFrame({"block_id": fb, "fracture_id": fid, "lfa_mm": L[:, 0], "lfb_mm": L[:, 1],
                       "lfc_mm": L[:, 2], "theta_deg": gs.frac_theta_deg,
                       "gamma_deg": gs.frac_gamma_deg, "volume_mm3": L.prod(axis=1)})
    for i, ax in enumerate("xyz"):
        df[f"centre_{ax}_mm"] = 1000.0 * gs.frac_center[:, i]
    return df


def write_fractures_csv(path: str | Path, gs: GeneratedSet) -> Path:
    """``fractures.csv`` per the file contract."""
    path = Path(path)
    fracture_table(gs).to_csv(path, index=False, float_format="%.6g")
    return path
