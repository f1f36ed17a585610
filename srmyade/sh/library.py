"""SH shape libraries: normalised coefficients + size + descriptors, saved as library.npz/.csv."""
from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from srmyade.errors import InputError
from srmyade.progress import get_logger, progress
from srmyade.sh.conventions import CSPHASE, KIND, NORMALIZATION, check_coeffs, degree_of, truncate
from srmyade.sh.normalise import normalise
from srmyade.sh.reconstruct import reconstruct_mesh

__all__ = ["Library", "build_library", "merge_libraries", "load_library", "BUILTIN_LIBRARIES", "DESCRIPTOR_COLUMNS"]

_log = get_logger("sh.library")

FORMAT_VERSION = 1
BUILTIN_LIBRARIES = {"vcctl": "vcctl_library.npz"}
DESCRIPTOR_COLUMNS = ("block_id", "name", "D_mm", "la_mm", "lb_mm", "lc_mm", "EI", "FI", "form",
                      "volume_mm3", "surface_mm2", "sphericity", "roundness", "n_fractures",
                      "r_ins_mm", "scale_mm", "star_fraction")
_CONVENTION = {"normalization": NORMALIZATION, "csphase": CSPHASE, "kind": KIND}


@dataclass
class Library:
    """A library of normalised block shapes (Sec. 3.1.3), the input of stochastic generation.

    Attributes
    ----------
    coeffs : ndarray (K, 2, n+1, n+1) complex
        Unit-volume shapes about their centroids, long axis z, intermediate y, short x.
    degree : int
        SH degree n.
    D_mm : ndarray (K,)
        Particle size D of each entry at its real size (``describe_mesh`` of the reconstruction).
    names : list of str
        Entry names (file stems).
    descriptors : pandas.DataFrame
        One row per entry, ``blocks.csv`` columns at real size plus ``name``, ``scale_mm``
        (real shape = scale_mm x unit shape) and ``star_fraction`` of the source fit.
    scale_mm : ndarray (K,)
        Linear factor of each entry: real volume = scale_mm**3 mm^3.
    metadata : dict
        Source, convention, provenance.
    """

    coeffs: np.ndarray
    degree: int
    D_mm: np.ndarray
    names: list
    descriptors: pd.DataFrame
    scale_mm: np.ndarray
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.coeffs = check_coeffs(self.coeffs, name="Library.coeffs", batch=True)
        k = len(self.coeffs)
        self.degree = int(self.degree)
        if degree_of(self.coeffs) != self.degree:
            raise InputError(f"Library.degree {self.degree} does not match coeffs of degree "
                             f"{degree_of(self.coeffs)}")
        self.D_mm = np.asarray(self.D_mm, dtype=float)
        self.scale_mm = np.asarray(self.scale_mm, dtype=float)
        self.names = [str(n) for n in self.names]
        if not (len(self.D_mm) == len(self.names) == len(self.scale_mm) == len(self.descriptors) == k):
            raise InputError("Library fields coeffs, D_mm, names, scale_mm, descriptors differ in length")
        if k == 0:
            raise InputError("a library needs at least one entry")

    def __len__(self) -> int:
        return len(self.coeffs)

    def real_coeffs(self, k: int) -> np.ndarray:
        """Coefficients of entry ``k`` at its real size (mm)."""
        return self.coeffs[k] * self.scale_mm[k]

    def mesh(self, k: int, *, real_size: bool = True, lmax_grid: int | None = None):
        """Reconstructed mesh of entry ``k`` (mm if ``real_size`` else unit volume)."""
        c = self.real_coeffs(k) if real_size else self.coeffs[k]
        return reconstruct_mesh(c, lmax_grid=lmax_grid)

    def truncated(self, degree: int) -> Library:
        """The same library with coefficients truncated/padded to ``degree`` (descriptors kept)."""
        return Library(truncate(self.coeffs, degree), degree, self.D_mm.copy(), list(self.names),
                       self.descriptors.copy(), self.scale_mm.copy(), dict(self.metadata))

    def save(self, path) -> Path:
        """Write ``library.npz`` and ``library.csv`` (or ``<stem>.npz``/``<stem>.csv``).

        Parameters
        ----------
        path : str or Path
            A directory (files ``library.npz``, ``library.csv`` inside) or a ``.npz`` file name.

        Returns
        -------
        Path of the ``.npz`` file.
        """
        from srmyade.provenance import to_jsonable

        p = Path(path)
        npz = p if p.suffix == ".npz" else p / "library.npz"
        npz.parent.mkdir(parents=True, exist_ok=True)
        desc = self.descriptors
        arrays = {f"desc_{col}": np.asarray(desc[col].to_numpy(),
                                            dtype=float if pd.api.types.is_numeric_dtype(desc[col]) else str)
                  for col in desc.columns}
        np.savez_compressed(
            npz, format_version=np.int64(FORMAT_VERSION), coeffs=self.coeffs,
            degree=np.int64(self.degree), D_mm=self.D_mm, names=np.asarray(self.names, dtype=str),
            scale_mm=self.scale_mm, descriptor_columns=np.asarray(list(desc.columns), dtype=str),
            convention_json=np.asarray(json.dumps(_CONVENTION)),
            metadata_json=np.asarray(json.dumps(to_jsonable(self.metadata))), **arrays)
        desc.to_csv(npz.with_suffix(".csv"), index=False, float_format="%.6g")
        return npz


def _describe(mesh, roundness: bool) -> dict:
    from srmyade.morphology import describe_mesh

    return describe_mesh(mesh, roundness=roundness)


def _describe_entry(unit, scale: float, k: int, name: str, star: float, *, roundness: bool,
                    lmax_grid: int | None) -> dict:
    """One ``library.csv`` row: descriptors of the entry's reconstruction at real size."""
    d = _describe(reconstruct_mesh(unit * scale, lmax_grid=lmax_grid), roundness)
    row = {"block_id": k, "name": str(name)}
    for col in DESCRIPTOR_COLUMNS[2:]:
        row[col] = d.get(col, np.nan)
    row["roundness"] = np.nan if d.get("roundness") is None else float(d["roundness"])
    row["n_fractures"] = 0
    row["scale_mm"] = float(scale)
    row["star_fraction"] = float(star)
    return row


def merge_libraries(libraries: Sequence[Library], *, degree: int | None = None,
                    roundness: bool = True, lmax_grid: int | None = None) -> Library:
    """Concatenate libraries into one (e.g. CT fits + ``builtin:vcctl``).

    Parameters
    ----------
    libraries : sequence of Library
        At least one.
    degree : int, optional
        Degree of the merged library (default: the largest). Entries of a higher degree are
        truncated and their descriptors recomputed at the new degree; lower ones are zero-padded
        (same shape, descriptors kept).
    roundness, lmax_grid
        As in :func:`build_library`, for recomputed descriptors.

    Returns
    -------
    Library
        Entries in order; ``block_id`` renumbered; names made unique with a ``#k`` suffix.
    """
    libs = list(libraries)
    if not libs or not all(isinstance(lib, Library) for lib in libs):
        raise InputError("merge_libraries needs a non-empty sequence of srmyade.sh.Library")
    deg = max(lib.degree for lib in libs) if degree is None else int(degree)
    coeffs, rows, seen = [], [], {}
    for lib in libs:
        for k in range(len(lib)):
            unit = truncate(lib.coeffs[k], deg)
            name = lib.names[k]
            if name in seen:
                seen[name] += 1
                name = f"{name}#{seen[name]}"
            else:
                seen[name] = 0
            if deg < lib.degree:
                star = float(lib.descriptors["star_fraction"].iloc[k]) if "star_fraction" in lib.descriptors else 1.0
                row = _describe_entry(unit, lib.scale_mm[k], 0, name, star, roundness=roundness,
                                      lmax_grid=lmax_grid)
            else:
                row = lib.descriptors.iloc[k].to_dict()
                row["name"] = name
            row["block_id"] = len(rows)
            coeffs.append(unit)
            rows.append(row)
    desc = pd.DataFrame(rows)
    cols = [c for c in DESCRIPTOR_COLUMNS if c in desc] + [c for c in desc if c not in DESCRIPTOR_COLUMNS]
    desc = desc[cols]
    meta = {"convention": _CONVENTION, "source": "merged",
            "parts": [lib.metadata.get("source", "") for lib in libs]}
    return Library(np.stack(coeffs), deg, desc["D_mm"].to_numpy(float), list(desc["name"]), desc,
                   desc["scale_mm"].to_numpy(float), meta)


def build_library(shapes: Sequence, names: Sequence[str], *, degree: int | None = None,
                  roundness: bool = True, lmax_grid: int | None = None,
                  star_fractions: Sequence[float] | None = None, metadata: dict | None = None) -> Library:
    """Normalise SH shapes and describe them at real size: a :class:`Library`.

    Parameters
    ----------
    shapes : sequence of array_like
        Coefficients ``(2, n+1, n+1)`` in mm (any origin and orientation), e.g. from
        :func:`fit_mesh` or :func:`read_anm`.
    names : sequence of str
        One name per shape.
    degree : int, optional
        Library degree (truncate/pad); default the degree of the first shape.
    roundness : bool
        Compute roundness (the costliest descriptor); ``False`` writes NaN.
    lmax_grid : int, optional
        Reconstruction resolution for normalisation and descriptors (default ``2 n``).
    star_fractions : sequence of float, optional
        Fraction of star-shaped rays of each source fit (default 1.0).
    metadata : dict, optional
        Stored with the library (source, provenance).

    Returns
    -------
    Library
    """
    if len(shapes) == 0 or len(shapes) != len(names):
        raise InputError("build_library needs one name per shape and at least one shape")
    deg = degree_of(shapes[0]) if degree is None else int(degree)
    star = [1.0] * len(shapes) if star_fractions is None else [float(s) for s in star_fractions]
    units, scales, rows = [], [], []
    for k, (c, name) in enumerate(progress(list(zip(shapes, names)), desc="library", unit="shape")):
        c = truncate(check_coeffs(c, name=f"shape {name!r}"), deg)
        unit, scale, _ = normalise(c, lmax_grid=lmax_grid)
        row = _describe_entry(unit, scale, k, name, star[k], roundness=roundness, lmax_grid=lmax_grid)
        units.append(unit)
        scales.append(scale)
        rows.append(row)
    desc = pd.DataFrame(rows, columns=list(DESCRIPTOR_COLUMNS))
    meta = {"convention": _CONVENTION, **(metadata or {})}
    return Library(np.stack(units), deg, desc["D_mm"].to_numpy(float), list(desc["name"]), desc,
                   np.asarray(scales), meta)


def _builtin_path(name: str) -> Path:
    if name not in BUILTIN_LIBRARIES:
        raise InputError(f"unknown built-in library {name!r}; available: "
                         + ", ".join(f"builtin:{k}" for k in BUILTIN_LIBRARIES))
    p = Path(str(resources.files("srmyade.data").joinpath(BUILTIN_LIBRARIES[name])))
    if not p.is_file():
        raise InputError(f"the built-in library file {p} is missing; regenerate it with "
                         "python benchmarks/build_builtin_library.py")
    return p


def load_library(path_or_builtin) -> Library:
    """Load a library from ``library.npz`` (a file or a directory holding it) or a built-in.

    Parameters
    ----------
    path_or_builtin : str or Path
        ``"builtin:vcctl"`` (24 NIST/VCCTL limestone aggregates, MIT, see
        ``srmyade/data/VCCTL-SOURCE.md``), a ``.npz`` path, or a directory with ``library.npz``.

    Returns
    -------
    Library

    Raises
    ------
    InputError
        Missing file, unknown built-in, or a file that is not an srmyade library.
    """
    s = str(path_or_builtin)
    if s.startswith("builtin:"):
        p = _builtin_path(s.split(":", 1)[1])
    else:
        p = Path(s)
        if p.is_dir():
            p = p / "library.npz"
        if not p.is_file():
            raise InputError(f"{p}: no library file; make one with 'srmyade sh fit' or "
                             "'srmyade sh import-anm', or use builtin:vcctl")
    try:
        z = np.load(p, allow_pickle=False)
    except Exception as exc:  # noqa: BLE001 - report any unreadable file the same way
        raise InputError(f"{p}: not a readable .npz library ({exc})") from None
    with z:
        if "coeffs" not in z or "format_version" not in z:
            raise InputError(f"{p}: not an srmyade library (no coeffs/format_version arrays)")
        if int(z["format_version"]) > FORMAT_VERSION:
            raise InputError(f"{p}: library format {int(z['format_version'])} is newer than this "
                             f"srmyade reads ({FORMAT_VERSION}); upgrade srmyade")
        conv = json.loads(str(z["convention_json"]))
        if conv != _CONVENTION:
            raise InputError(f"{p}: SH convention {conv} differs from srmyade's {_CONVENTION}")
        cols = [str(c) for c in z["descriptor_columns"]]
        desc = pd.DataFrame({c: z[f"desc_{c}"] for c in cols})
        for c in ("block_id", "n_fractures"):
            if c in desc:
                desc[c] = desc[c].astype(int)
        meta = json.loads(str(z["metadata_json"]))
        return Library(z["coeffs"], int(z["degree"]), z["D_mm"], [str(n) for n in z["names"]], desc,
                       z["scale_mm"], meta)
