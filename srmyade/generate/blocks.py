"""Random blocks from a library: Eqs. 16-17, cheap grid pre-check, exact acceptance (Eqs. 1, 3, 6).

A candidate combines N library shapes with random weights (Eq. 16). Because
the SH series is linear in its coefficients, the candidate's radius on the
reconstruction grid is the same weighted sum of the library entries' grid
radii, so the pre-check costs one small matrix product plus a few vectorised
sums on the triangles (volume, area, principal extents) and never touches the
SH series. The grid mesh is the very mesh ``reconstruct_mesh(lmax_grid=...)``
builds, so the pre-check of Eq. 1 and Eq. 3 (with a round-off ``margin``) is
already exact. Candidates that pass it are scaled to unit volume (exact series
volume), rebuilt with :func:`srmyade.sh.reconstruct_mesh` and described with
the functions of :mod:`srmyade.morphology` (as ``describe_mesh`` does); Eq. 1
and Eq. 3 are checked again on those numbers, and roundness (Eq. 6), the
costliest descriptor, only for candidates that passed everything else and only
when ``use_roundness`` (its inscribed sphere on a coarser mesh, ``rins_lmax``).

The size D (mm) of each block slot is drawn from the class law first; the
candidate shape is then scaled so that its intermediate dimension l_b equals
D (Eqs. 3, 6 are evaluated at that D). D' of Eq. 17 is kept as information
(``D_prime_mm``): with a library of a few scanned sizes it cannot, on its own,
cover the classes of Table 2 (see docs/generate.md).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from srmyade.errors import SrmyadeError
from srmyade.generate.bounds import REJECT_REASONS, BlockBounds
from srmyade.generate.gradation import PowerLaw
from srmyade.generate.weights import combine_coeffs, combined_size, draw_weights

__all__ = ["LibraryGrid", "library_grid", "grid_shape_stats", "draw_block_candidates",
           "generate_class_batch", "GenerationImpossible", "new_stats", "merge_stats"]


class GenerationImpossible(SrmyadeError):
    """The bounds rejected every candidate of a block slot: the request cannot be met."""

    def __init__(self, message: str, stats: dict | None = None):
        super().__init__(message)
        self.stats = stats or {}

    def __reduce__(self):  # picklable across worker processes
        return (GenerationImpossible, (str(self), self.stats))


@dataclass
class LibraryGrid:
    """Library shapes as grid radii on the reconstruction grid (shared by all candidates)."""

    coeffs: np.ndarray          # (K, 2, n+1, n+1) complex, at the generation degree
    D_mm: np.ndarray            # (K,)
    radii: np.ndarray           # (K, V) radius of each entry at the grid vertices
    directions: np.ndarray      # (V, 3) unit vertex directions
    faces: np.ndarray           # (F, 3)
    lmax_grid: int

    @property
    def size(self) -> int:
        return int(self.coeffs.shape[0])


def library_grid(coeffs: np.ndarray, D_mm: np.ndarray, lmax_grid: int) -> LibraryGrid:
    """Synthesise every library entry once on the grid of ``reconstruct_mesh(lmax_grid=...)``.

    Parameters
    ----------
    coeffs : ndarray (K, 2, n+1, n+1)
        Normalised library coefficients at the generation degree.
    D_mm : ndarray (K,)
        Library block sizes (mm).
    lmax_grid : int
        Grid degree (``generation.grid_lmax``).

    Returns
    -------
    LibraryGrid
    """
    from srmyade.sh.reconstruct import sphere_grid, synthesise_dh

    dirs, faces = sphere_grid(int(lmax_grid))
    radii = np.empty((coeffs.shape[0], dirs.shape[0]))
    for k, c in enumerate(coeffs):
        g = synthesise_dh(c, int(lmax_grid))
        n = g.shape[0] - 1
        radii[k] = np.concatenate([[g[0, 0]], g[1:n, :-1].ravel(), [g[n, 0]]])
    return LibraryGrid(np.asarray(coeffs), np.asarray(D_mm, dtype=float), radii,
                       np.asarray(dirs), np.asarray(faces), int(lmax_grid))


def grid_shape_stats(radius: np.ndarray, grid: LibraryGrid) -> dict:
    """Volume, area, sphericity and principal extents of the grid mesh of a radius vector.

    Returns a dict with ``volume, surface, sphericity, la, lb, lc`` in grid units.
    """
    v = grid.directions * radius[:, None]
    tri = v[grid.faces]
    cr = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    areas = 0.5 * np.linalg.norm(cr, axis=1)
    surface = float(areas.sum())
    volume = float(np.einsum("ij,ij->", tri[:, 0], cr) / 6.0)
    ext = _surface_pca_extents(v, tri, areas, surface)
    la, lb, lc = np.sort(ext)[::-1]
    sp = (36.0 * math.pi * volume ** 2) ** (1.0 / 3.0) / surface if volume > 0 else 0.0
    return {"volume": volume, "surface": surface, "sphericity": sp,
            "la": float(la), "lb": float(lb), "lc": float(lc)}


def _surface_pca_extents(v: np.ndarray, tri: np.ndarray, areas: np.ndarray, total: float) -> np.ndarray:
    """Extents along the area-weighted surface PCA axes (same definition as
    :func:`srmyade.morphology.principal_axes`, written as one BLAS product for speed)."""
    centroid = (areas[:, None] * tri.sum(axis=1)).sum(axis=0) / (3.0 * total)
    t = tri - centroid
    w = np.sqrt(areas / (12.0 * total))[:, None]
    X = np.concatenate([w * t[:, 0], w * t[:, 1], w * t[:, 2], w * t.sum(axis=1)])
    _, vec = np.linalg.eigh(X.T @ X)
    proj = v @ vec
    return proj.max(axis=0) - proj.min(axis=0)


def draw_block_candidates(grid: LibraryGrid, rng: np.random.Generator, n: int, *,
                          n_per_draw: int, alpha: float) -> dict:
    """Draw ``n`` candidate shapes (Eqs. 16-17) and their grid radii.

    Returns
    -------
    dict with ``index (n, N)``, ``weights (n, N)``, ``D_prime_mm (n,)`` (Eq. 17) and
    ``radii (n, V)`` (grid radii of the Eq. 16 combination).
    """
    index, weights = draw_weights(rng, n, grid.size, n_per_draw, alpha)
    radii = np.einsum("ni,niv->nv", weights, grid.radii[index])
    return {"index": index, "weights": weights,
            "D_prime_mm": combined_size(grid.D_mm, index, weights), "radii": radii}


def new_stats() -> dict:
    """Empty acceptance statistics."""
    # times are CPU seconds of the worker (time.process_time), robust to a busy machine
    st = {"candidates": 0, "accepted": 0, "precheck_rejected": 0, "final_rejected": 0,
          "time_precheck_s": 0.0, "time_describe_s": 0.0, "time_roundness_s": 0.0,
          "roundness_evaluations": 0}
    for r in REJECT_REASONS:
        st[f"precheck_reject_{r}"] = 0
        st[f"final_reject_{r}"] = 0
    return st


def merge_stats(a: dict, b: dict) -> dict:
    """Sum two statistics dicts."""
    return {k: a.get(k, 0) + b.get(k, 0) for k in set(a) | set(b)}


@dataclass
class BatchSpec:
    """One worker task: ``n_accept`` accepted blocks of one class from one seed."""

    class_index: int
    batch_index: int
    d_min: float
    d_max: float
    b: float
    n_accept: int
    seed_entropy: int
    seed_key: tuple
    n_per_draw: int
    alpha: float
    max_candidates: int
    margin: float
    neighbourhood: float = 0.1
    form_threshold: float = 2.0 / 3.0
    precheck: bool = True
    rins_lmax: int = 16
    extra: dict = field(default_factory=dict)


def _describe_unit(mesh, need_r_ins: bool, form_threshold: float) -> dict:
    """The ``describe_mesh`` descriptors of a generated (watertight by construction) mesh.

    Same definitions and functions as :func:`srmyade.morphology.describe_mesh`, but the
    inscribed sphere (as costly as the rest together) only when roundness needs it.
    """
    from srmyade.morphology import form_class, inscribed_radius, principal_axes, sphericity

    centroid, axes, ext = principal_axes(mesh)
    la, lb, lc = (float(x) for x in ext)
    volume, surface = float(mesh.volume), float(mesh.area)
    out = {"D_mm": lb, "la_mm": la, "lb_mm": lb, "lc_mm": lc, "EI": lb / la, "FI": lc / lb,
           "form": form_class(lb / la, lc / lb, form_threshold), "volume_mm3": volume,
           "surface_mm2": surface, "sphericity": sphericity(volume, surface), "roundness": None,
           "r_ins_mm": float(inscribed_radius(mesh)) if need_r_ins else None,
           "centroid_x_mm": float(centroid[0]), "centroid_y_mm": float(centroid[1]),
           "centroid_z_mm": float(centroid[2])}
    return out, np.asarray(axes)


def _final_describe(coeffs: np.ndarray, grid: LibraryGrid, bounds: BlockBounds, D: float,
                    st: dict, neighbourhood: float, form_threshold: float, rins_lmax: int = 16):
    """Scale to unit volume, rebuild and describe one candidate; the record or None (rejected).

    The blend of normalised library shapes keeps their frame (long axis near z, short near x);
    it is not re-rotated (``srmyade.sh.normalise`` would cost more than all the rest), its exact
    principal axes are returned instead and define the fracture orientations. Eqs. 1 and 3 were
    decided exactly by the grid pre-check on this very mesh, so roundness (Eq. 6) is decided
    first and the other descriptors are only computed for blocks that are kept; Eqs. 1 and 3
    are then re-checked on them (round-off guard).
    """
    from srmyade.morphology import inscribed_radius, roundness
    from srmyade.sh import reconstruct_mesh, series_volume

    t0 = time.process_time()
    unit = coeffs / series_volume(coeffs) ** (1.0 / 3.0)   # unit volume; frame of the blend kept
    mesh = reconstruct_mesh(unit, lmax_grid=grid.lmax_grid)
    st["time_describe_s"] += time.process_time() - t0
    r_ins = R = None
    if bounds.use_roundness:
        t0 = time.process_time()
        coarse = mesh if grid.lmax_grid <= rins_lmax else reconstruct_mesh(unit, lmax_grid=rins_lmax)
        r_ins = float(inscribed_radius(coarse))
        R = float(roundness(mesh, r_ins=r_ins, neighbourhood=neighbourhood))
        st["time_roundness_s"] += time.process_time() - t0
        st["roundness_evaluations"] += 1
        if not bounds.roundness_ok(D, R):
            st["final_rejected"] += 1
            st["final_reject_roundness"] += 1
            return None
    t0 = time.process_time()
    desc, axes = _describe_unit(mesh, False, form_threshold)
    desc["roundness"], desc["r_ins_mm"] = R, r_ins
    D_unit = float(desc["D_mm"])
    reason = bounds.shape_reason(D, D * desc["la_mm"] / D_unit, D * desc["lc_mm"] / D_unit,
                                 float(desc["sphericity"]))
    st["time_describe_s"] += time.process_time() - t0
    if reason is not None:
        st["final_rejected"] += 1
        st[f"final_reject_{reason}"] += 1
        return None
    return unit, D_unit, desc, axes, np.asarray(mesh.bounds)


def _scaled_descriptors(desc: dict, s: float) -> dict:
    """Descriptors of the unit shape at real size (linear factor s, mm per unit)."""
    out = {}
    for k, v in desc.items():
        if v is None:
            out[k] = None
        elif k.endswith("_mm3"):
            out[k] = float(v) * s ** 3
        elif k.endswith("_mm2"):
            out[k] = float(v) * s ** 2
        elif k.endswith("_mm"):
            out[k] = float(v) * s
        else:
            out[k] = v
    return out


def generate_class_batch(spec: BatchSpec, grid: LibraryGrid, bounds: BlockBounds) -> dict:
    """Generate ``spec.n_accept`` accepted blocks of one size class.

    Each block slot first draws its size D from the class law (``PowerLaw(d_min, d_max, b)``),
    then draws candidates until one passes the bounds at that D (so the size law is kept
    exactly and the shapes follow the bounds).

    Parameters
    ----------
    spec : BatchSpec
    grid : LibraryGrid
    bounds : BlockBounds

    Returns
    -------
    dict with ``blocks`` (list of per-block dicts: ``coeffs`` unit shape, ``scale_mm``,
    ``D_mm``, ``D_prime_mm``, ``index``, ``weights``, ``descriptors`` at real size,
    ``axes`` (principal axes, rows long/inter/short, SH frame), ``bounds_unit``) and ``stats``.

    Raises
    ------
    GenerationImpossible
        When ``spec.max_candidates`` candidates in a row are rejected for one slot.
    """
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed_entropy, spawn_key=spec.seed_key))
    law = PowerLaw(spec.d_min, spec.d_max, spec.b)
    sizes = law.sample(rng, spec.n_accept)
    st = new_stats()
    blocks = []
    chunk = 8
    for D in sizes:
        rejected = 0
        rec = None
        while rec is None:
            if rejected >= spec.max_candidates:
                raise GenerationImpossible(
                    f"class {spec.d_min}-{spec.d_max} mm: {rejected} candidates in a row rejected "
                    f"for a block of D = {D:.2f} mm (generation.max_candidates_per_block); the "
                    "library cannot produce shapes within the bounds at this size. Widen the bounds "
                    "(bounds.*), use bounds.fit_from_library: true, or another library. "
                    f"Statistics: {_stats_line(st)}", st)
            cand = draw_block_candidates(grid, rng, chunk, n_per_draw=spec.n_per_draw,
                                         alpha=spec.alpha)
            for j in range(chunk):
                st["candidates"] += 1
                if spec.precheck:
                    t0 = time.process_time()
                    g = grid_shape_stats(cand["radii"][j], grid)
                    reason = bounds.shape_reason(D, D * g["la"] / g["lb"], D * g["lc"] / g["lb"],
                                                 g["sphericity"], margin=spec.margin)
                    st["time_precheck_s"] += time.process_time() - t0
                    if reason is not None:
                        st["precheck_rejected"] += 1
                        st[f"precheck_reject_{reason}"] += 1
                        rejected += 1
                        if rejected >= spec.max_candidates:
                            break
                        continue
                coeffs = combine_coeffs(grid.coeffs, cand["index"][j], cand["weights"][j])
                out = _final_describe(coeffs, grid, bounds, float(D), st, spec.neighbourhood,
                                       spec.form_threshold, spec.rins_lmax)
                if out is None:
                    rejected += 1
                    if rejected >= spec.max_candidates:
                        break
                    continue
                unit, D_unit, desc, axes, bnd = out
                s = float(D) / D_unit
                blocks.append({
                    "coeffs": unit, "scale_mm": s, "D_mm": float(D),
                    "D_prime_mm": float(cand["D_prime_mm"][j]),
                    "index": cand["index"][j].copy(), "weights": cand["weights"][j].copy(),
                    "descriptors": _scaled_descriptors(desc, s), "axes": axes,
                    "bounds_unit": bnd, "class_index": spec.class_index,
                })
                st["accepted"] += 1
                rec = True
                break
    return {"blocks": blocks, "stats": st, "class_index": spec.class_index,
            "batch_index": spec.batch_index}


def _stats_line(st: dict) -> str:
    parts = [f"{st.get('candidates', 0)} candidates", f"{st.get('accepted', 0)} accepted"]
    for stage in ("precheck", "final"):
        rs = [f"{r} {st.get(f'{stage}_reject_{r}', 0)}" for r in REJECT_REASONS
              if st.get(f"{stage}_reject_{r}", 0)]
        if rs:
            parts.append(f"{stage} rejections: " + ", ".join(rs))
    return "; ".join(parts)
