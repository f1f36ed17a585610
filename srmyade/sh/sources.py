"""Libraries from data: SH fits of block meshes, or NIST/VCCTL ``.anm`` files."""
from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from srmyade.errors import InputError
from srmyade.progress import get_logger, progress
from srmyade.sh.anm import read_anm
from srmyade.sh.fit import fit_mesh
from srmyade.sh.library import Library, build_library
from srmyade.sh.meshio import load_mesh, mesh_paths

__all__ = ["fit_library", "import_anm", "write_library"]

_log = get_logger("sh.sources")


def write_library(library: Library, out_dir, *, config=None, **extra) -> Path:
    """Save ``library.npz`` + ``library.csv`` + ``library.json`` (provenance) in ``out_dir``."""
    from srmyade.provenance import provenance, write_json

    out = Path(out_dir)
    npz = library.save(out)
    write_json(out / "library.json", provenance(config, n_entries=len(library), degree=library.degree,
                                                names=library.names, **library.metadata, **extra))
    return npz


def fit_library(inputs: Iterable, *, degree: int = 25, out_dir=None, mesh_scale: float = 1.0,
                roundness: bool = True, lmax_grid: int | None = None, config=None) -> Library:
    """SH-fit block meshes and build a normalised :class:`Library` (``srmyade sh fit``).

    Parameters
    ----------
    inputs : iterable of str or Path
        Mesh files or directories of meshes (STL/PLY/OBJ/OFF), lengths in mm.
    degree : int
        SH degree n (paper 25).
    out_dir : path, optional
        Write ``library.npz``, ``library.csv`` and ``library.json`` here.
    mesh_scale : float
        Multiply mesh coordinates by this (e.g. 1000 for meshes in metres).
    roundness : bool
        Compute roundness for ``library.csv``.
    lmax_grid : int, optional
        Reconstruction resolution (default ``2 n``).
    config : Config, optional
        Recorded in ``library.json``.

    Returns
    -------
    Library

    Notes
    -----
    Each mesh is fitted from its volume centroid (:func:`fit_mesh`); rays crossing the surface
    more than once keep the outermost hit and the fraction of star-shaped rays is stored in the
    ``star_fraction`` column.
    """
    paths = mesh_paths(inputs)
    shapes, names, star = [], [], []
    for p in progress(paths, desc="sh fit", unit="mesh"):
        fit = fit_mesh(load_mesh(p, scale=mesh_scale), int(degree))
        if fit.star_fraction < 1.0:
            _log.warning("%s: %.2f %% of rays cross the surface more than once (not star-shaped "
                         "from the centroid); the outermost hit is kept", p.name,
                         100 * fit.non_star_fraction)
        shapes.append(fit.coeffs)
        names.append(p.stem)
        star.append(fit.star_fraction)
    lib = build_library(shapes, names, degree=int(degree), roundness=roundness, lmax_grid=lmax_grid,
                        star_fractions=star,
                        metadata={"source": "sh fit", "inputs": [str(p) for p in paths],
                                  "mesh_scale": float(mesh_scale)})
    if out_dir is not None:
        write_library(lib, out_dir, config=config)
    return lib


def import_anm(files: Iterable, *, voxel_mm: float, degree: int | None = None, out_dir=None,
               roundness: bool = True, lmax_grid: int | None = None, config=None) -> Library:
    """Build a normalised :class:`Library` from NIST/VCCTL ``.anm`` files (``srmyade sh import-anm``).

    Parameters
    ----------
    files : iterable of str or Path
        ``.anm`` files (or directories of ``.anm``/``.dat`` files).
    voxel_mm : float
        Voxel size in mm (the files' radii are in voxels).
    degree : int, optional
        Truncate every series at this degree (default: the smallest degree among the files).
    out_dir, roundness, lmax_grid, config
        As in :func:`fit_library`.

    Returns
    -------
    Library
    """
    paths = mesh_paths(files, suffixes=(".anm", ".dat"))
    raw = [read_anm(p, voxel_mm=voxel_mm) for p in paths]
    deg = min(c.shape[-1] - 1 for c in raw) if degree is None else int(degree)
    if deg < 0:
        raise InputError(f"degree must be >= 0, got {degree}")
    lib = build_library([c[:, :deg + 1, :deg + 1] for c in raw], [p.stem for p in paths], degree=deg,
                        roundness=roundness, lmax_grid=lmax_grid,
                        metadata={"source": "anm import", "inputs": [str(p) for p in paths],
                                  "voxel_mm": float(voxel_mm)})
    if out_dir is not None:
        write_library(lib, out_dir, config=config)
    return lib
