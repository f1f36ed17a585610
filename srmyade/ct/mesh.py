"""Surface meshes of binary masks: marching cubes in mm, watertight, outward-facing."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["mask_to_mesh", "mesh_checks"]


def mask_to_mesh(mask: np.ndarray, spacing_mm: Sequence[float], *, origin_vox: Sequence[int] = (0, 0, 0),
                 presmooth_vox: float = 0.5, smooth_iterations: int = 0,
                 decimate_faces: int | None = None, keep_largest: bool = True):
    """Triangulated surface of a binary mask, in mm, in the scan frame.

    Parameters
    ----------
    mask : bool ndarray, shape (Z, Y, X)
        The object (a crop of the scan).
    spacing_mm : 3 floats
        Voxel size Z, Y, X in mm.
    origin_vox : 3 ints
        Index (z, y, x) of the crop's first voxel in the scan; vertices are
        placed at ``(index + origin) * spacing``.
    presmooth_vox : float
        Standard deviation (voxels) of a Gaussian applied to the 0/1 mask before
        marching cubes at level 0.5 (removes staircase facets and joins voxels
        that touch only by an edge or corner); 0 disables.
    smooth_iterations : int
        Taubin smoothing iterations after meshing (volume-preserving; 0: none).
    decimate_faces : int, optional
        Quadric decimation to about this many faces (needs ``fast_simplification``;
        skipped, and reported, when it is missing).
    keep_largest : bool
        Keep only the largest closed body (by volume) when the surface has several.

    Returns
    -------
    mesh : trimesh.Trimesh
        Vertices (x, y, z) in mm (x = scan column, y = row, z = slice).
    info : dict
        ``watertight``, ``winding_consistent``, ``n_bodies`` (before keeping the
        largest), ``smoothed`` (iterations), ``decimated`` (bool), ``faces``.

    Raises
    ------
    ValueError
        If the mask is empty or not 3D.

    Notes
    -----
    The mask is padded by two voxels so every surface is closed (watertight);
    faces are oriented so the signed volume is positive (outward normals).
    """
    import trimesh
    from scipy import ndimage as ndi
    from skimage.measure import marching_cubes

    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 3:
        raise ValueError(f"mask_to_mesh needs a 3D mask, got shape {mask.shape}")
    if not mask.any():
        raise ValueError("mask_to_mesh: the mask is empty; nothing to mesh")
    sp = np.asarray(spacing_mm, dtype=float)
    field = np.pad(mask, 2).astype(np.float32)
    if presmooth_vox > 0:
        field = ndi.gaussian_filter(field, presmooth_vox, mode="constant", truncate=3.0)
    verts, faces, _n, _v = marching_cubes(field, level=0.5, spacing=tuple(sp), allow_degenerate=False)
    verts = verts + (np.asarray(origin_vox, dtype=float) - 2.0) * sp
    mesh = trimesh.Trimesh(vertices=verts[:, ::-1], faces=faces, process=True)
    n_bodies = 1
    if keep_largest:
        parts = mesh.split(only_watertight=False)
        n_bodies = len(parts)
        if n_bodies > 1:
            mesh = max(parts, key=lambda m: abs(m.volume))
    if mesh.volume < 0:
        mesh.invert()
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_normals(mesh)
    decimated = False
    if decimate_faces is not None and len(mesh.faces) > decimate_faces:
        try:
            mesh = mesh.simplify_quadric_decimation(face_count=int(decimate_faces))
            decimated = True
        except (ImportError, ModuleNotFoundError, ValueError):
            decimated = False
    if smooth_iterations > 0:
        trimesh.smoothing.filter_taubin(mesh, iterations=int(smooth_iterations))
    if mesh.volume < 0:
        mesh.invert()
    info = mesh_checks(mesh)
    info.update(n_bodies=n_bodies, smoothed=int(smooth_iterations), decimated=decimated)
    return mesh, info


def mesh_checks(mesh) -> dict:
    """Watertightness, winding consistency, face count and signed volume of a mesh."""
    return {"watertight": bool(mesh.is_watertight), "winding_consistent": bool(mesh.is_winding_consistent),
            "faces": int(len(mesh.faces)), "volume_mm3": float(mesh.volume)}
