"""Spherical-harmonic analysis of block shapes (Zhang et al. 2021, Section 3.1).

Coefficients are pyshtools complex arrays ``(2, n+1, n+1)``, orthonormal, Condon-Shortley phase
(see :mod:`srmyade.sh.conventions`). Public API, flat:

- :func:`fit_mesh` -> :class:`SHFit`; :func:`fit_radius_grid`
- :func:`evaluate_radius`, :func:`contains`, :func:`series_volume`
- :func:`reconstruct_mesh`
- :func:`normalise`, :func:`rotate_coeffs`
- :func:`read_anm`, :func:`import_anm`, :func:`fit_library`
- :class:`Library`, :func:`build_library`, :func:`load_library`, :func:`merge_libraries`
- :func:`degree_study`
"""
from srmyade.sh.anm import read_anm
from srmyade.sh.conventions import (
                                    CSPHASE,
                                    KIND,
                                    NORMALIZATION,
                                    check_coeffs,
                                    degree_of,
                                    make_real_symmetric,
                                    symmetry_error,
                                    truncate,
)
from srmyade.sh.degree_study import degree_study, smallest_degree
from srmyade.sh.evaluate import contains, evaluate_radius, series_volume
from srmyade.sh.fit import SHFit, fit_mesh, fit_radius_grid
from srmyade.sh.library import BUILTIN_LIBRARIES, Library, build_library, load_library, merge_libraries
from srmyade.sh.meshio import load_mesh, mesh_paths
from srmyade.sh.normalise import normalise, rotate_coeffs
from srmyade.sh.reconstruct import reconstruct_mesh, sphere_grid
from srmyade.sh.sources import fit_library, import_anm

__all__ = [
    "NORMALIZATION", "CSPHASE", "KIND", "check_coeffs", "degree_of", "truncate", "symmetry_error",
    "make_real_symmetric", "evaluate_radius", "contains", "series_volume", "SHFit", "fit_mesh",
    "fit_radius_grid", "reconstruct_mesh", "sphere_grid", "normalise", "rotate_coeffs", "read_anm",
    "Library", "build_library", "load_library", "merge_libraries", "BUILTIN_LIBRARIES", "load_mesh", "mesh_paths",
    "fit_library", "import_anm", "degree_study", "smallest_degree",
]
