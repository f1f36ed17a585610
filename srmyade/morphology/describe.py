"""The full descriptor set of a block mesh (the blocks.csv columns)."""
from __future__ import annotations

import math

from srmyade.errors import InputError
from srmyade.morphology._mesh import check_mesh
from srmyade.morphology.form import form_class, principal_axes
from srmyade.morphology.inscribed import inscribed_radius
from srmyade.morphology.roundness import roundness as _roundness
from srmyade.morphology.sphericity import sphericity

__all__ = ["describe_mesh", "DESCRIPTOR_COLUMNS"]

# the contract columns of blocks.csv / fractures.csv (ARCHITECTURE.md), shared by every writer
BLOCKS_CSV_COLUMNS = ["block_id", "D_mm", "la_mm", "lb_mm", "lc_mm", "EI", "FI", "form", "volume_mm3",
                      "surface_mm2", "sphericity", "roundness", "n_fractures"]
FRACTURES_CSV_COLUMNS = ["block_id", "fracture_id", "lfa_mm", "lfb_mm", "lfc_mm", "theta_deg",
                         "gamma_deg", "volume_mm3"]

DESCRIPTOR_COLUMNS = ("D_mm", "la_mm", "lb_mm", "lc_mm", "EI", "FI", "form", "volume_mm3",
                      "surface_mm2", "sphericity", "roundness", "r_ins_mm",
                      "centroid_x_mm", "centroid_y_mm", "centroid_z_mm")


def describe_mesh(mesh, *, roundness: bool = True, neighbourhood: float = 0.1,
                  form_threshold: float = 2.0 / 3.0, repair: bool = True,
                  inscribed: bool | None = None) -> dict:
    """Morphology descriptors of one closed block surface (Section 2.2).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Watertight block surface in mm (the descriptors are unit-agnostic; the
        key names say mm because blocks.csv is in mm).
    roundness : bool
        Compute the 3D roundness R (the only costly step besides r_ins);
        ``False`` returns ``roundness=None``.
    neighbourhood : float
        Curvature fitting radius as a fraction of r_ins (see :func:`roundness`).
    form_threshold : float
        EI/FI limit of the form classes (paper 2/3).
    repair : bool
        Repair a non-watertight / badly wound mesh on a copy
        (:func:`check_mesh`) instead of raising.
    inscribed : bool, optional
        Compute r_ins (the maximum inscribed sphere). Default: only when
        ``roundness`` is computed, so ``roundness=False`` is the cheap path
        (PCA, volume, area, sphericity: ~1–2 ms on a 2k-face mesh) and gives
        ``r_ins_mm=None``.

    Returns
    -------
    dict
        ``D_mm`` (= lb), ``la_mm, lb_mm, lc_mm`` (area-weighted surface PCA
        extents), ``EI`` = lb/la, ``FI`` = lc/lb, ``form``, ``volume_mm3``,
        ``surface_mm2``, ``sphericity`` (Eq. 2), ``roundness`` (Eqs. 4–5, or
        None), ``r_ins_mm`` (maximum inscribed sphere, or None) and the volume
        centroid ``centroid_{x,y,z}_mm``. All floats are finite.

    Raises
    ------
    InputError
        The mesh is not a closed, non-degenerate surface (after repair if allowed).

    Examples
    --------
    >>> import trimesh
    >>> d = describe_mesh(trimesh.creation.icosphere(4, radius=10.0))
    >>> round(d["sphericity"], 2), d["form"]
    (1.0, 'spheroid')
    """
    mesh = check_mesh(mesh, repair=repair)
    centroid, _, ext = principal_axes(mesh)
    la, lb, lc = (float(v) for v in ext)
    if not lc > 0:
        raise InputError("mesh is flat (zero short dimension); a block must enclose a volume")
    volume, surface = float(mesh.volume), float(mesh.area)
    if inscribed is None:
        inscribed = bool(roundness)
    if roundness and not inscribed:
        raise ValueError("roundness needs the inscribed sphere: do not pass inscribed=False with roundness=True")
    r_ins = inscribed_radius(mesh) if inscribed else None
    out = {
        "D_mm": lb, "la_mm": la, "lb_mm": lb, "lc_mm": lc,
        "EI": lb / la, "FI": lc / lb,
        "form": form_class(lb / la, lc / lb, form_threshold),
        "volume_mm3": volume, "surface_mm2": surface,
        "sphericity": sphericity(volume, surface),
        "roundness": _roundness(mesh, r_ins=r_ins, neighbourhood=neighbourhood) if roundness else None,
        "r_ins_mm": float(r_ins) if r_ins is not None else None,
        "centroid_x_mm": float(centroid[0]), "centroid_y_mm": float(centroid[1]),
        "centroid_z_mm": float(centroid[2]),
    }
    bad = [k for k, v in out.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        raise InputError(f"descriptors {bad} are not finite for this mesh; it is degenerate — "
                         "check the mesh (e.g. trimesh's is_volume) and re-mesh it")
    return out
