"""``OUT/block_models.npz``: the block ball models of a build, kept so a re-run resumes after them.

The block models are the longest stage of a paper-scale build (4159 blocks at D/20, ~5.4 M
balls); a build stopped later (the soil stage, a full disk, a kill) would otherwise redo them.
The file carries a key (a digest of the generated blocks, the ``block_balls`` settings and the
seed); a build whose key differs rebuilds and overwrites it.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import zipfile
from pathlib import Path

import numpy as np

from srmyade.pack.block_balls import BlockBalls
from srmyade.progress import get_logger

__all__ = ["CACHE_NAME", "block_models_key", "save_block_models", "load_block_models", "code_digest"]

_log = get_logger("pack.block_cache")
CACHE_NAME = "block_models.npz"
_VERSION = 2
# the code that makes a block model: a change to any of these files changes the key
_SOURCES = ("block_balls.py", "template.py", "shapes.py", "voids.py", "bonds.py", "fire.py",
            "resolution.py", "stages.py", "block_cache.py", "block_models.py")


def code_digest(sources: tuple[str, ...]) -> str:
    """Digest of the package version and of the files ``sources`` of ``srmyade/pack``."""
    import srmyade

    h = hashlib.sha256(str(getattr(srmyade, "__version__", "")).encode())
    here = Path(__file__).parent
    for name in sources:
        f = here / name
        h.update(name.encode() + (f.read_bytes() if f.is_file() else b""))
    return h.hexdigest()


def jsonable(v):
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(f"cannot store {type(v).__name__} in block_models.npz")


def block_models_key(generated, bb_cfg, seed) -> str:
    """Digest of what the block models depend on: the generated shapes, scales, sizes and
    fractures, every ``block_balls`` setting, the seed (its place in the seed tree and the
    children already spawned) and the code that builds them (:data:`_SOURCES`, the version)."""
    h = hashlib.sha256(code_digest(_SOURCES).encode())
    for name in ("block_coeffs", "block_scale", "block_D_mm", "block_volume_mm3", "frac_block",
                 "frac_center", "frac_half_extents", "frac_rotation"):
        a = np.ascontiguousarray(np.asarray(getattr(generated, name)))
        h.update(name.encode())
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    settings = dataclasses.asdict(bb_cfg) if dataclasses.is_dataclass(bb_cfg) else dict(vars(bb_cfg))
    settings.pop("jobs", None)  # the worker count does not change the models
    h.update(json.dumps(settings, sort_keys=True, default=str).encode())
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    h.update(json.dumps([str(ss.entropy), list(ss.spawn_key), ss.n_children_spawned]).encode())
    return f"v{_VERSION}:" + h.hexdigest()


def save_block_models(path, models: list[BlockBalls], key: str) -> Path:
    """Write the models (concatenated arrays and per-block counts) atomically to ``path``."""
    path = Path(path)
    n = np.array([m.n for m in models], np.int64)
    nb = np.array([len(m.bonds) for m in models], np.int64)
    ni = np.array([len(m.bonds_intact) for m in models], np.int64)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, key=np.array(key), n=n, n_bonds=nb, n_bonds_intact=ni,
             pos=np.vstack([m.pos for m in models]),
             radius=np.concatenate([m.radius for m in models]),
             in_void=np.concatenate([m.in_void for m in models]),
             bonds=np.vstack([np.asarray(m.bonds, np.int64).reshape(-1, 2) for m in models]),
             bonds_intact=np.vstack([np.asarray(m.bonds_intact, np.int64).reshape(-1, 2)
                                     for m in models]),
             volume=np.array([m.volume for m in models], float),
             stats=np.array([json.dumps(m.stats, default=jsonable) for m in models]))
    os.replace(tmp, path)
    return path


def load_block_models(path, key: str) -> list[BlockBalls] | None:
    """The models saved at ``path`` when its key is ``key``; None when absent, unreadable or
    made from other inputs (the reason is logged)."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) != key:
                _log.info("%s was made from other blocks, settings or code: rebuilding", path)
                return None
            d = {k: z[k] for k in z.files}
        out = _models_of(d)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        _log.warning("%s unreadable (%s): rebuilding the block models", path, e)
        return None
    _log.info("block models of %d blocks reused from %s", len(out), path)
    return out


def _models_of(d: dict) -> list[BlockBalls]:
    """The models of the arrays of a ``block_models.npz``; ValueError when its counts and its
    arrays disagree (a file cut short or made by other code)."""
    cb = np.concatenate([[0], np.cumsum(d["n"])])
    cbb = np.concatenate([[0], np.cumsum(d["n_bonds"])])
    cbi = np.concatenate([[0], np.cumsum(d["n_bonds_intact"])])
    K = len(d["n"])
    if not (cb[-1] == len(d["pos"]) == len(d["radius"]) == len(d["in_void"])
            and cbb[-1] == len(d["bonds"]) and cbi[-1] == len(d["bonds_intact"])
            and len(d["volume"]) == len(d["stats"]) == K):
        raise ValueError("its per-block counts do not match its arrays")
    out = []
    for k in range(K):
        s = slice(cb[k], cb[k + 1])
        out.append(BlockBalls(d["pos"][s], d["radius"][s], d["in_void"][s],
                              d["bonds"][cbb[k]:cbb[k + 1]], d["bonds_intact"][cbi[k]:cbi[k + 1]],
                              float(d["volume"][k]), json.loads(str(d["stats"][k]))))
    return out
