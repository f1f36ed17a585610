"""Calibration of the micro-parameters against the paper's macro targets (Section 4.3).

* :mod:`srmyade.calibrate.block` -- the 64 mm block crushed between two platens, its peak
  converted to a UCS by the ISRM irregular-lump point-load rule, bond strength root-found;
* :mod:`srmyade.calibrate.soil` -- soil-only direct shear tests, friction and rolling
  resistance tuned to the lab's c and phi.

Both write a YAML materials section that the ``calibrated`` materials profile reads.
"""
