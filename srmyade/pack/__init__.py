"""Block ball models and the S-RM sample in the cylindrical shear box (Zhang et al. 2021,
Sections 3.3, 4.1, 4.2).

Public API, flat:

- sample: :func:`build_sample`, :func:`load_sample`, :func:`save_sample`,
  :func:`build_block_models`, :func:`assemble_sample`, :class:`BlockSet` (the YADE balancing
  is :func:`srmyade.run.balance.balance_sample`, passed in by the caller)
- block models: :func:`block_balls`, :class:`BlockBalls`, :func:`bond_pairs`,
  :func:`bond_components`, :func:`coordination_number`, :func:`max_overlap_ratio`,
  :func:`clump_mass_properties`, :func:`balls_in_voids`, :func:`segments_cross_voids`
- shapes: :class:`RadialShape`, :func:`sphere_shape`, :func:`ellipsoid_shape`,
  :func:`ellipsoid_radius`, :func:`shape_volume`
- template: :func:`template_packing`, :class:`Template`
- resolution policy (``block_balls.resolution_by_size``): :func:`block_rmax_over_D`,
  :func:`policy_record` (the ``resolution_policy`` record of sample.json and spec.json)
- assembly: :func:`place_blocks`, :class:`Placement`, :func:`soil_fill`, :func:`overlap_degree`
  (Eq. 20), :func:`porosity_curve`, :func:`choose_threshold`, :func:`union_porosity`,
  :func:`lens_volume`
- relaxation: :func:`relax_soil`, :func:`overlap_stats`, :func:`relaxed_threshold` (the Eq. 20
  threshold on the relaxed porosity, Fig. 13b), :class:`PorosityUnreachable`
"""
from srmyade.pack.block_balls import BlockBalls, block_balls, max_overlap_ratio
from srmyade.pack.bonds import bond_components, bond_pairs, coordination_number
from srmyade.pack.build import BlockSet, assemble_sample, build_block_models, build_sample
from srmyade.pack.clumps import clump_mass_properties
from srmyade.pack.placement import Placement, place_blocks
from srmyade.pack.relax import RelaxResult, overlap_stats, relax_soil
from srmyade.pack.resolution import block_rmax_over_D, policy_record
from srmyade.pack.sample_io import load_sample, save_sample
from srmyade.pack.shapes import (
                                 RadialShape,
                                 ellipsoid_radius,
                                 ellipsoid_shape,
                                 shape_volume,
                                 sphere_directions,
                                 sphere_shape,
)
from srmyade.pack.soil import choose_threshold, lens_volume, overlap_degree, porosity_curve, soil_fill, union_porosity
from srmyade.pack.template import Template, template_packing
from srmyade.pack.threshold import PorosityUnreachable, relaxed_threshold
from srmyade.pack.voids import balls_in_voids, segments_cross_voids

__all__ = [
    "build_sample", "load_sample", "save_sample", "build_block_models", "assemble_sample",
    "BlockSet",
    "block_balls", "BlockBalls", "bond_pairs", "bond_components", "coordination_number",
    "max_overlap_ratio", "clump_mass_properties", "balls_in_voids", "segments_cross_voids",
    "RadialShape", "sphere_shape", "ellipsoid_shape", "ellipsoid_radius", "shape_volume",
    "sphere_directions",
    "template_packing", "Template", "block_rmax_over_D", "policy_record",
    "place_blocks", "Placement", "soil_fill", "overlap_degree", "porosity_curve",
    "choose_threshold", "union_porosity", "lens_volume",
    "relax_soil", "RelaxResult", "overlap_stats", "relaxed_threshold", "PorosityUnreachable",
]
