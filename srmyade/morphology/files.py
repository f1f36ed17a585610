"""Describe mesh files (STL/PLY/OBJ) into ``morphology.csv`` with provenance."""
from __future__ import annotations

import time
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from srmyade.errors import InputError
from srmyade.morphology.describe import DESCRIPTOR_COLUMNS, describe_mesh
from srmyade.progress import get_logger, progress

__all__ = ["MESH_SUFFIXES", "find_meshes", "load_mesh", "describe_files"]

MESH_SUFFIXES = (".stl", ".ply", ".obj")
_log = get_logger("morphology")


def find_meshes(paths: Iterable[str | Path]) -> list[Path]:
    """Mesh files named directly or found (sorted, non-recursive) in the given folders.

    Raises
    ------
    InputError
        A path does not exist, has an unsupported suffix, or no mesh was found.
    """
    found: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found += sorted(q for q in p.iterdir() if q.suffix.lower() in MESH_SUFFIXES)
        elif p.is_file():
            if p.suffix.lower() not in MESH_SUFFIXES:
                raise InputError(f"{p}: unsupported mesh format {p.suffix!r}; use one of {MESH_SUFFIXES}")
            found.append(p)
        else:
            raise InputError(f"{p}: no such file or directory")
    if not found:
        raise InputError(f"no {'/'.join(s[1:].upper() for s in MESH_SUFFIXES)} meshes in "
                         f"{[str(p) for p in paths]}")
    return found


def load_mesh(path: str | Path, *, scale: float = 1.0):
    """Load one mesh file as a single ``trimesh.Trimesh``, lengths multiplied by ``scale``.

    Raises
    ------
    InputError
        The file cannot be read or holds no triangles.
    """
    import trimesh

    path = Path(path)
    if not (np.isfinite(scale) and scale > 0):
        raise InputError(f"scale = {scale!r} must be a positive factor (e.g. 1000 for metres -> mm)")
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types for bad files
        raise InputError(f"{path}: cannot read mesh ({exc}); check the file") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(f"{path}: no triangles in the file")
    if scale != 1.0:
        mesh.apply_scale(scale)
    return mesh


def describe_files(paths: Iterable[str | Path], out_dir: str | Path, *, scale: float = 1.0,
                   roundness: bool = True, neighbourhood: float = 0.1,
                   form_threshold: float = 2.0 / 3.0, repair: bool = True, config=None):
    """Describe every mesh and write ``morphology.csv`` + ``morphology.json`` in ``out_dir``.

    Parameters
    ----------
    paths : iterable of path
        Mesh files or folders of them (STL/PLY/OBJ, lengths in mm after ``scale``).
    out_dir : path
        Output folder (created).
    scale : float
        Length factor applied on load (1000 for meshes in metres).
    roundness, neighbourhood, form_threshold, repair
        Passed to :func:`describe_mesh`.
    config : Config, optional
        Recorded in the provenance file.

    Returns
    -------
    pandas.DataFrame
        One row per mesh: ``block_id``, the :data:`DESCRIPTOR_COLUMNS`,
        ``n_fractures`` (0: a lone mesh carries no fracture information),
        ``n_faces`` and ``source`` (the file path).

    Raises
    ------
    InputError
        No meshes, an unreadable file, or a mesh that is not closed (the
        message names the file).
    """
    import pandas as pd

    from srmyade.provenance import provenance, write_json

    files = find_meshes(paths)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows, t0 = [], time.perf_counter()
    for i, f in enumerate(progress(files, desc="morph", unit="mesh")):
        mesh = load_mesh(f, scale=scale)
        try:
            d = describe_mesh(mesh, roundness=roundness, neighbourhood=neighbourhood,
                              form_threshold=form_threshold, repair=repair)
        except InputError as exc:
            raise InputError(f"{f}: {exc}") from exc
        rows.append({"block_id": i, **d, "n_fractures": 0, "n_faces": len(mesh.faces), "source": str(f)})
    cols = ["block_id", *DESCRIPTOR_COLUMNS, "n_fractures", "n_faces", "source"]
    df = pd.DataFrame(rows, columns=cols)
    df.to_csv(out / "morphology.csv", index=False)
    write_json(out / "morphology.json", provenance(
        config, stage="morph", inputs=[str(f) for f in files], scale=scale, roundness=roundness,
        neighbourhood=neighbourhood, form_threshold=form_threshold, repair=repair,
        n_meshes=len(files), wall_time_s=time.perf_counter() - t0))
    _log.info("described %d meshes in %.2f s", len(files), time.perf_counter() - t0)
    return df
