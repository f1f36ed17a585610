"""``sample.npz`` writing and reading (SI units; layout in docs/pack.md)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from srmyade.errors import InputError
from srmyade.yade_scripts import srm_contract as contract

__all__ = ["FORMAT_VERSION", "save_sample", "load_sample", "REQUIRED_ARRAYS"]

FORMAT_VERSION = contract.FORMAT_VERSION
REQUIRED_ARRAYS = contract.REQUIRED_ARRAYS


def save_sample(path, arrays: dict) -> Path:
    """Write ``arrays`` (must hold :data:`REQUIRED_ARRAYS`) to ``path`` (compressed npz)."""
    missing = [k for k in REQUIRED_ARRAYS if k not in arrays]
    if missing:
        raise ValueError(f"sample arrays miss {missing}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **arrays)
    return path


def load_sample(path) -> dict:
    """Read ``sample.npz`` (a file or the directory holding it) into a dict of arrays.

    Raises
    ------
    InputError
        Missing file, missing arrays, or an unknown ``format_version``.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "sample.npz"
    if not p.is_file():
        raise InputError(f"{p} not found: build the sample first (srmyade build CONFIG --out DIR)")
    with np.load(p, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    missing = [k for k in REQUIRED_ARRAYS if k not in data]
    if missing:
        raise InputError(f"{p} is not a srmyade sample (missing {', '.join(missing)}); rebuild it")
    if int(data["format_version"]) != FORMAT_VERSION:
        raise InputError(f"{p} has format_version {int(data['format_version'])}; this srmyade reads "
                         f"{FORMAT_VERSION}: rebuild the sample")
    return data
