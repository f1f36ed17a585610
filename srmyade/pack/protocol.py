"""The soil protocols ``paper`` and ``compacted`` (``soil.protocol``; issue 17, docs/pack.md).

Both start as the paper does (Section 4.2): the soil fill, Eq. 20's overlap degree ``O_i`` and
deletion at the threshold whose kept set reaches ``soil.target_porosity`` on ball volumes (the
paper's porosity, ``1 - sum V_ball / V_box``). Then

* ``paper`` keeps that set where it is, overlaps and all; YADE's balancing
  (``yade_scripts/balance.py``, mode ``paper``) pushes it apart in the closed box and the
  sample keeps the stress that locks in;
* ``compacted`` shrinks the kept soil by ``sample.compaction_start_scale``, removes the overlaps
  of that shrunk set geometrically (:func:`srmyade.pack.relax.relax_soil`), and leaves the rest
  to YADE (mode ``grow``): the frictionless soil grows back to its size while the packing's mean
  stress stays below ``sample.compaction_stress_kpa``; a packing that jams first cannot hold
  the target overlap-free.

(``relaxed``, the third protocol, is :func:`srmyade.pack.threshold.relaxed_threshold`.)
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from srmyade.errors import InputError
from srmyade.pack.relax import SKIN, RelaxResult, caged_balls, caged_limit, may_take_out, relax_soil
from srmyade.pack.soil import choose_threshold
from srmyade.progress import get_logger

__all__ = ["ProtocolChoice", "protocol_soil", "START_SCALE_STEP", "START_SCALE_MIN"]

_log = get_logger("pack.protocol")
START_SCALE_STEP = 0.1   # compacted: shrink the start further by this when it does not relax
START_SCALE_MIN = 0.45


@dataclass
class ProtocolChoice:
    """The kept soil of a ``paper`` or ``compacted`` build.

    Attributes
    ----------
    threshold : float
        Eq. 20 deletion threshold (fraction) of the kept set.
    keep : ndarray of bool
        Kept soil balls (fill order).
    porosity : float
        ``1 - sum V_ball / V_box`` of the kept set at full size (the paper's porosity).
    pos, radius : ndarray
        Kept soil centres and radii handed to YADE (``compacted``: relaxed and shrunk).
    radius_final : ndarray
        Kept soil radii at full size.
    start_scale : float
        Soil radius / full radius at the start (1 for ``paper``).
    relax : RelaxResult or None
        ``compacted``: the geometric relaxation of the shrunk start.
    runs : list of dict
        The relaxations tried (``compacted``), as ``sample.json["relaxation_runs"]``.
    trapped_removed : int
        ``compacted``: soil balls removed because they stayed caged against the fixed blocks
        (over all start scales at most :func:`srmyade.pack.relax.caged_limit` of the kept soil;
        ``porosity`` counts without them, so it ends above the target by their volume).
    """
    threshold: float
    keep: np.ndarray
    porosity: float
    pos: np.ndarray
    radius: np.ndarray
    radius_final: np.ndarray
    start_scale: float = 1.0
    relax: RelaxResult | None = None
    runs: list = field(default_factory=list)
    trapped_removed: int = 0


def protocol_soil(protocol: str, O, soil_pos, soil_r, block_pos, block_r, block_owner, *,
                  block_centres, block_volume_balls: float, box_volume: float,
                  target_porosity: float, diameter: float, height: float, tol: float,
                  max_iter: int, start_scale: float = 0.85, seed=None,
                  moving: str = "all", skin: float = SKIN) -> ProtocolChoice:
    """Eq. 20 deletion to the target on ball volumes, then the protocol's start state.

    Parameters
    ----------
    protocol : {"paper", "compacted"}
    O, soil_pos, soil_r : ndarray
        Overlap degree, centres and radii of the soil fill (SI).
    block_pos, block_r, block_owner, block_centres : ndarray
        Every block ball (``intact`` set), its block, the block centres.
    block_volume_balls, box_volume : float
        Sum of the (fractured-set) block ball volumes, box volume (m^3).
    target_porosity : float
        ``soil.target_porosity`` on ball volumes.
    diameter, height : float
        Box (m).
    tol, max_iter : float, int
        Overlap tolerance and FIRE step limit of the shrunk start's relaxation.
    start_scale : float
        ``compacted``: first soil radius scale tried (smaller ones follow, down to 0.45, when a
        start does not relax overlap-free).
    seed : optional
        The relaxation's seed.
    moving : {"all", "overlapping"}
        Which soil balls the relaxation moves (:func:`relax_soil`, ``sample.relax_moving``).
    skin : float
        The relaxation's neighbour-list skin (``sample.relax_skin``).

    Raises
    ------
    InputError
        The target is out of the fill's range (:func:`choose_threshold`), or no shrunk start
        relaxes (the blocks leave too little room even for shrunk soil).
    """
    thr, keep, por = choose_threshold(O, soil_r, block_volume_balls, box_volume, target_porosity)
    pos, r = soil_pos[keep], soil_r[keep]
    if protocol == "paper":
        return ProtocolChoice(thr, keep, por, pos, r.copy(), r.copy())
    if protocol != "compacted":
        raise ValueError(f"protocol_soil handles paper and compacted, not {protocol!r}")
    runs = []
    scale = float(start_scale)
    relax_kw = dict(diameter=diameter, height=height, block_owner=block_owner,
                    block_centres=block_centres, tol=tol, max_iter=max_iter, seed=seed,
                    moving=moving, skin=skin)
    n_trapped = 0
    n_start = len(r)  # the limit is over the whole start, not per scale

    def record(res: RelaxResult, **extra) -> None:
        runs.append({"threshold_pct": 100 * thr, "n_soil": int(keep.sum()), "porosity": por,
                     "start_scale": scale, "converged": bool(res.converged),
                     "max_overlap": float(res.max_overlap), "iterations": int(res.iterations),
                     "reason": res.reason, "n_moving": res.n_moving, **extra})

    while scale >= START_SCALE_MIN - 1e-9:
        res = relax_soil(pos, scale * r, block_pos, block_r,
                         desc=f"relaxing the shrunk soil ({scale:.2f} of its size)", **relax_kw)
        record(res)
        if not res.converged:
            # a few balls caged against blocks that stay fixed here (most often small blocks
            # wedged between soil balls) stall the relaxation however far the soil shrinks:
            # take them out and relax the rest again; nothing takes their room, so the porosity
            # ends above the target by their volume (reported)
            trapped = caged_balls(res, scale * r, block_pos, block_r, diameter=diameter,
                                  height=height, tol=tol)
            runs[-1]["caged"] = int(trapped.sum())
            if may_take_out(int(trapped.sum()), n_start, n_trapped):
                idx = np.flatnonzero(keep)
                keep = keep.copy()
                keep[idx[trapped]] = False
                pos, r = res.pos[~trapped], r[~trapped]
                n_trapped += int(trapped.sum())
                v_soil = float(np.sum(4.0 / 3.0 * np.pi * r ** 3))
                por = 1.0 - (block_volume_balls + v_soil) / box_volume
                res = relax_soil(pos, scale * r, block_pos, block_r,
                                 desc=f"relaxing the shrunk soil without {int(trapped.sum())} "
                                      "trapped balls", **relax_kw)
                record(res, trapped_removed=int(trapped.sum()))
                _log.warning("compacted: %d soil balls trapped against fixed blocks removed "
                             "(%d in all, limit %d); porosity (ball volumes) %.4f instead of the "
                             "target %.4f", int(trapped.sum()), n_trapped, int(caged_limit(n_start)), por,
                             target_porosity)
        if res.converged:
            return ProtocolChoice(thr, keep, por, res.pos, scale * r, r.copy(), scale, res, runs,
                                  trapped_removed=n_trapped)
        _log.info("shrunk soil at %.2f of its size does not relax (%s); shrinking further",
                  scale, res.reason)
        scale = round(scale - START_SCALE_STEP, 6)
    raise InputError(f"compacted protocol: even soil shrunk to {START_SCALE_MIN:g} of its size "
                     f"does not fit between the blocks without overlaps (threshold "
                     f"{100 * thr:.1f} %, target porosity {target_porosity:.3f}); raise "
                     "soil.target_porosity or lower sample.vbp_pct")
