"""Morphology descriptors of blocks and fractures (Zhang et al. 2021, Sections 2.2–2.3).

Unit-agnostic (the column names say mm because blocks.csv is in mm). Meshes are
``trimesh.Trimesh``. See ``docs/morphology.md`` for the definitions.
"""
from srmyade.morphology._mesh import check_mesh
from srmyade.morphology.curvature import principal_curvatures, vertex_areas, vertex_normals
from srmyade.morphology.describe import BLOCKS_CSV_COLUMNS, DESCRIPTOR_COLUMNS, FRACTURES_CSV_COLUMNS, describe_mesh
from srmyade.morphology.form import FORM_CLASSES, form_class, principal_axes
from srmyade.morphology.fractures import describe_fracture, fracture_axis, fracture_frequency, fracture_orientation
from srmyade.morphology.inscribed import inscribed_radius, inscribed_sphere
from srmyade.morphology.roundness import roundness, roundness_from_curvature
from srmyade.morphology.sphericity import sphericity

__all__ = [
    "describe_mesh", "DESCRIPTOR_COLUMNS", "BLOCKS_CSV_COLUMNS", "FRACTURES_CSV_COLUMNS",
    "principal_axes", "form_class", "FORM_CLASSES",
    "sphericity", "inscribed_radius", "inscribed_sphere", "roundness", "roundness_from_curvature",
    "principal_curvatures", "vertex_areas", "vertex_normals", "fracture_orientation",
    "fracture_axis", "describe_fracture", "fracture_frequency", "check_mesh",
]
