"""Stochastic generation of blocks and fractures (Zhang et al. 2021, Sections 3.1.3-3.2, Table 2).

Public API, flat:

- :func:`generate` (blocks + fractures of a gradation, written to a directory), :func:`generate_set`
- :class:`GeneratedSet`, :func:`load_generated`, :func:`save_generated`, CSV writers
- blocks: :func:`draw_weights` (Dirichlet r_i), :func:`combine_coeffs` (Eq. 16),
  :func:`combined_size` (Eq. 17), :func:`library_grid`, :func:`draw_block_candidates`,
  :func:`grid_shape_stats`, :func:`generate_class_batch`, :class:`BlockBounds`,
  :func:`bounds_from_config`, :func:`fit_bounds_from_library`
- gradation: :func:`box_volume_mm3`, :func:`class_volumes_mm3`, :class:`PowerLaw`,
  :func:`fit_power_exponent`, :func:`class_size_laws`
- fractures: :func:`amplitude_gaussian_law`, :func:`fracture_count` (Eq. 18),
  :func:`sample_fracture_sizes` (Eqs. 7-9), :func:`sample_orientations` (Eqs. 10-11, 19),
  :func:`orientation_axes`, :func:`fracture_rotation`, :func:`place_fractures`,
  :func:`fracture_block`
"""
from srmyade.generate.blocks import (
                                        GenerationImpossible,
                                        LibraryGrid,
                                        draw_block_candidates,
                                        generate_class_batch,
                                        grid_shape_stats,
                                        library_grid,
)
from srmyade.generate.bounds import BlockBounds, bounds_from_config, fit_bounds_from_library
from srmyade.generate.distributions import AmplitudeGaussianLaw, amplitude_gaussian_law
from srmyade.generate.fractures import (
                                        PlacementError,
                                        cuboid_probe_points,
                                        fracture_count,
                                        fracture_laws,
                                        fracture_rotation,
                                        orientation_axes,
                                        place_fractures,
                                        sample_fracture_sizes,
                                        sample_orientations,
)
from srmyade.generate.generator import class_size_laws, fracture_block, generate, generate_set
from srmyade.generate.gradation import PowerLaw, box_volume_mm3, class_volumes_mm3, fit_power_exponent
from srmyade.generate.io import (
                                        GeneratedSet,
                                        fracture_table,
                                        load_generated,
                                        save_generated,
                                        write_blocks_csv,
                                        write_fractures_csv,
)
from srmyade.generate.weights import combine_coeffs, combined_size, draw_weights

__all__ = [
    "generate", "generate_set", "GeneratedSet", "load_generated", "save_generated",
    "write_blocks_csv", "write_fractures_csv", "fracture_table",
    "draw_weights", "combine_coeffs", "combined_size", "library_grid", "LibraryGrid",
    "draw_block_candidates", "grid_shape_stats", "generate_class_batch", "GenerationImpossible",
    "BlockBounds", "bounds_from_config", "fit_bounds_from_library",
    "box_volume_mm3", "class_volumes_mm3", "PowerLaw", "fit_power_exponent", "class_size_laws",
    "AmplitudeGaussianLaw", "amplitude_gaussian_law", "fracture_count", "fracture_laws",
    "sample_fracture_sizes", "sample_orientations", "orientation_axes", "fracture_rotation",
    "cuboid_probe_points", "place_fractures", "PlacementError", "fracture_block",
]
