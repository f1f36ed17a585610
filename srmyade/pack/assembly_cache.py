"""``OUT/assembled.npz``: a build's state before the YADE balancing, kept so a re-run resumes there.

At the paper's scale the stages between the block models and the balancing (placement of 4159
blocks, the soil fill, Eq. 20, the protocol's geometric relaxation) take tens of minutes; a build
stopped in the balancing (a wall budget, a kill) or after it would redo them on every run. The
file holds the arrays and the record of :func:`srmyade.pack.assemble.assemble_sample` with a key:
a digest of the block models' key (which covers the generated blocks, the ``block_balls``
settings, their seed and code), every setting the assembly reads, its seed and its code. A build
whose key differs assembles afresh and overwrites it.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import zipfile
from pathlib import Path

import numpy as np

from srmyade.pack.block_cache import code_digest, jsonable
from srmyade.progress import get_logger

__all__ = ["ASSEMBLY_NAME", "assembly_key", "save_assembly", "load_assembly"]

_log = get_logger("pack.assembly_cache")
ASSEMBLY_NAME = "assembled.npz"
_VERSION = 1
# the code of the assembly: a change to any of these files changes the key
_SOURCES = ("assemble.py", "placement.py", "soil.py", "relax.py", "protocol.py", "threshold.py",
            "pairs.py", "fire.py", "template.py", "sample_io.py", "stages.py", "assembly_cache.py")
# the sample settings the assembly reads (the balancing's are left out: they do not change it)
_SAMPLE_KEYS = ("kind", "vbp_pct", "placement", "max_placement_tries", "max_overlap",
                "relax_max_iter", "relax_moving", "relax_skin", "compaction_start_scale")
_INFO = "_info_json"
_KEY = "_assembly_key"


def assembly_key(blocks_key: str, cfg, seed, block_class) -> str:
    """Digest of what :func:`~srmyade.pack.assemble.assemble_sample` depends on.

    Parameters
    ----------
    blocks_key : str
        ``block_models.npz``'s key of the block models (:func:`block_models_key`).
    block_class : array_like
        The generated blocks' size classes (copied into the sample; not in ``blocks_key``).
    cfg : Config
        Its ``box`` and ``soil`` sections and the sample settings in :data:`_SAMPLE_KEYS`.
    seed : int or SeedSequence
        The assembly's seed (its place in the seed tree included).
    """
    from srmyade.yade_scripts import srm_contract

    h = hashlib.sha256(code_digest(_SOURCES).encode())
    h.update(blocks_key.encode())
    h.update(f"sample format {srm_contract.FORMAT_VERSION}".encode())
    cls = np.ascontiguousarray(np.asarray(block_class, np.int64))
    h.update(str(cls.shape).encode() + cls.tobytes())
    settings = {"box": dataclasses.asdict(cfg.box), "soil": dataclasses.asdict(cfg.soil),
                "sample": {k: getattr(cfg.sample, k) for k in _SAMPLE_KEYS},
                "split_height_mm": cfg.split_height_mm}
    h.update(json.dumps(settings, sort_keys=True, default=str).encode())
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    h.update(json.dumps([str(ss.entropy), list(ss.spawn_key), ss.n_children_spawned]).encode())
    return f"v{_VERSION}:" + h.hexdigest()


def save_assembly(path, arrays: dict, info: dict, key: str) -> Path | None:
    """Write the assembly's arrays and record atomically to ``path``; None (logged, the build
    goes on) when it cannot be written (a full disk, a record JSON cannot hold)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    try:
        np.savez(tmp, **{_KEY: np.array(key), _INFO: np.array(json.dumps(info, default=jsonable))},
                 **{k: np.asarray(v) for k, v in arrays.items()})
        os.replace(tmp, path)
    except (OSError, TypeError, ValueError) as e:
        _log.warning("%s not written (%s): a re-run will assemble again", path, e)
        tmp.unlink(missing_ok=True)
        return None
    return path


def load_assembly(path, key: str) -> tuple[dict, dict] | None:
    """``(arrays, info)`` saved at ``path`` when its key is ``key``; None when absent,
    unreadable or made from other inputs (the reason is logged). The record's stages are
    marked ``reused_from_cache``."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            if _KEY not in z.files or str(z[_KEY]) != key:
                _log.info("%s was made from other blocks, settings or code: assembling afresh", path)
                return None
            info = json.loads(str(z[_INFO]))
            arrays = {}
            for k in z.files:
                if k not in (_KEY, _INFO):
                    a = z[k]
                    arrays[k] = a[()] if a.ndim == 0 else a
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        _log.warning("%s unreadable (%s): assembling afresh", path, e)
        return None
    for st in info.get("stages", []):
        st["reused_from_cache"] = True
    _log.info("the assembly before the balancing reused from %s", path)
    return arrays, info
