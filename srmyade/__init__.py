"""srmyade: CT scans of rock blocks to 3D DEM soil-rock mixtures run in YADE.

Implements Zhang, Hu, Boldini et al. (2021), "3D modelling of soil-rock mixtures
considering the morphology and fracture characteristics of breakable blocks",
Computers and Geotechnics.
"""
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("srmyade")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.1.0"

__all__ = ["__version__"]
