"""CT stage: a 3D scan -> labelled blocks, fractures and their meshes (Paper Section 2.1.2, Fig. 3).

Public API (flat): :func:`read_scan`, :func:`write_labels`, :func:`segment_blocks`,
:func:`segment_to_dir`, :func:`block_voids`, :func:`mask_to_mesh`,
:func:`median_filter_3d`, :func:`otsu_threshold`, :func:`container_mask`,
:func:`split_touching`, :func:`make_phantom`, :func:`superellipsoid_volume`.
"""
from srmyade.ct.container import container_mask
from srmyade.ct.denoise import median_filter_3d
from srmyade.ct.fractures import block_voids, voxel_extents_mm
from srmyade.ct.io import check_spacing, read_labels, read_scan, write_labels, write_scan
from srmyade.ct.mesh import mask_to_mesh, mesh_checks
from srmyade.ct.phantom import DEFAULT_LEVELS, make_phantom, superellipsoid_volume
from srmyade.ct.pipeline import BLOCK_COLUMNS, FRACTURE_COLUMNS, segment_to_dir
from srmyade.ct.segment import Segmentation, segment_blocks, split_touching
from srmyade.ct.threshold import halfway_level, otsu_threshold

__all__ = [
    "read_scan", "write_scan", "write_labels", "read_labels", "check_spacing",
    "median_filter_3d", "otsu_threshold", "halfway_level", "container_mask",
    "segment_blocks", "split_touching", "Segmentation",
    "block_voids", "voxel_extents_mm", "mask_to_mesh", "mesh_checks",
    "segment_to_dir", "BLOCK_COLUMNS", "FRACTURE_COLUMNS",
    "make_phantom", "superellipsoid_volume", "DEFAULT_LEVELS",
]
