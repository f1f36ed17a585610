"""Mesh checks, documented repair and the cached triangle arrays every descriptor uses."""
from __future__ import annotations

import numpy as np

from srmyade.errors import InputError
from srmyade.progress import get_logger

__all__ = ["check_mesh", "triangle_arrays"]

_log = get_logger("morphology")


def _as_trimesh(mesh):
    import trimesh

    if not isinstance(mesh, trimesh.Trimesh):
        raise InputError(f"expected a trimesh.Trimesh, got {type(mesh).__name__}; "
                         "load meshes with trimesh.load(path, force='mesh')")
    return mesh


def check_mesh(mesh, *, repair: bool = True, require_watertight: bool = True):
    """Validate a closed triangle mesh, repairing it on a copy if allowed.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Block or fracture surface (any length unit).
    repair : bool
        If the mesh is not watertight or inconsistently wound, try on a copy:
        merge duplicate vertices, drop degenerate and duplicate faces, fill
        holes, make the winding consistent and the normals point outwards.
    require_watertight : bool
        Raise if the (repaired) mesh still does not enclose a volume.

    Returns
    -------
    trimesh.Trimesh
        ``mesh`` itself when it already passes, else a repaired copy; the input
        is never modified.

    Raises
    ------
    InputError
        Empty mesh, non-finite vertices, zero volume or surface, or a mesh that
        is not watertight after repair.
    """

    mesh = _as_trimesh(mesh)
    if len(mesh.faces) < 4 or len(mesh.vertices) < 4:
        raise InputError(f"mesh has {len(mesh.faces)} faces and {len(mesh.vertices)} vertices; "
                         "a closed surface needs at least 4 of each")
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError("mesh has non-finite (NaN or inf) vertex coordinates; fix the mesh source")
    with np.errstate(invalid="ignore", divide="ignore"):   # trimesh divides by a zero volume
        return _checked(mesh, repair, require_watertight)


def _checked(mesh, repair: bool, require_watertight: bool):
    import trimesh

    ok = mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    if not ok and repair:
        fixed = mesh.copy()
        fixed.merge_vertices()
        fixed.update_faces(fixed.nondegenerate_faces())
        fixed.update_faces(fixed.unique_faces())
        fixed.remove_unreferenced_vertices()
        if not fixed.is_watertight:
            trimesh.repair.fill_holes(fixed)
        trimesh.repair.fix_normals(fixed)
        if fixed.volume < 0:
            fixed.invert()
        _log.info("mesh repaired: %d -> %d faces, watertight=%s", len(mesh.faces),
                  len(fixed.faces), fixed.is_watertight)
        mesh = fixed
    if require_watertight and not mesh.is_watertight:
        edges = mesh.edges_sorted
        _, counts = np.unique(edges, axis=0, return_counts=True)
        n_open = int(np.sum(counts == 1))
        raise InputError(f"mesh is not watertight ({n_open} boundary edges"
                         f"{' after repair' if repair else ''}): volume, sphericity and the "
                         "inscribed sphere are undefined; close the surface (e.g. re-mesh the "
                         "segmented volume with marching cubes) or pass repair=True")
    if require_watertight and not mesh.is_winding_consistent:
        raise InputError("mesh faces are not consistently wound; pass repair=True or re-mesh")
    area = float(mesh.area)
    if not area > 0:
        raise InputError("mesh has zero surface area (all faces degenerate); fix the mesh source")
    if require_watertight:
        vol = float(mesh.volume)
        scale = float(np.max(mesh.extents))
        if not vol > 1e-9 * scale ** 3:
            raise InputError(f"mesh encloses no volume (V = {vol:.3g}); it is flat, inverted or "
                             "degenerate — check the face winding and the source geometry")
    return mesh


def triangle_arrays(mesh):
    """Triangles (F,3,3), unit normals (F,3) and areas (F) of a mesh, as float64."""
    tri = np.asarray(mesh.vertices, dtype=np.float64)[np.asarray(mesh.faces)]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(cross, axis=1)
    areas = 0.5 * norm
    normals = cross / np.where(norm > 0, norm, 1.0)[:, None]
    return tri, normals, areas
