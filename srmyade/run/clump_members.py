"""Which clump members an ``unbreakable`` DST leaves out, and what stands in for them.

In the ``unbreakable`` variant every block is one rigid clump. Members of a clump never interact
with each other, so a ball buried below its block's surface never touches anything; it costs
memory and a body's work in every step (YADE's integrator, force reset and collider handle every
member: ≈ 3x per step for a scene of 69 % buried members, ``benchmarks/bench_clump_buried.py``).
``dst.skip_buried_members`` leaves those balls out (:func:`srmyade.pack.shell.buried_balls`, the
test the balancing uses) and puts, per block, ``6 q`` unbounded stand-in spheres of the left-out
volume in the clump (:func:`srm_contract.clump_ghosts`): YADE sums a clump's mass, centre of mass
and inertia tensor over its member spheres, and the stand-ins give back the whole block's, to
round-off. ``run_dst.py`` checks that against the full member list at the start of every run
(``summary.json`` ``clumps.check``).

Not under MPI: the subdomain split assigns balls and clumps, not stand-ins, so an MPI run sends
every member (``skip_reason``).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from srmyade.pack.shell import buried_balls
from srmyade.yade_scripts import srm_contract as contract

__all__ = ["BURIED_FILE", "clumps_section"]

BURIED_FILE = "buried.npz"


def clumps_section(balls: dict, out: Path, *, variant: str, skip: bool, depth: float, mpi: int) -> dict:
    """Decide and write what the run's clumps leave out; return ``spec.json``'s ``clumps`` section.

    Parameters
    ----------
    balls : dict
        The variant's balls (:func:`srm_contract.select_variant`: ``pos``, ``radius``, ``owner``,
        ``index`` = row in ``sample.npz``).
    out : Path
        Run directory; ``buried.npz`` is written there when members are left out
        (``buried_index``: sample rows; ``ghost_pos``, ``ghost_radius``, ``ghost_owner``).
    variant : str
        Only ``unbreakable`` has clumps.
    skip : bool
        ``dst.skip_buried_members``.
    depth : float
        ``dst.buried_depth_over_rmax``.
    mpi : int
        MPI worker ranks of the run (0 = serial).

    Returns
    -------
    dict
        ``skip_buried_members`` (applied or not), ``buried_depth_over_rmax``, ``n_buried_members``,
        ``n_ghosts``, ``ghost_overhang_m`` (how far a stand-in reaches beyond its block's kept
        members), ``buried_file`` (None when nothing is left out), ``skip_reason`` (None when
        applied). A block whose stand-ins would be no fewer than its buried members keeps them
        all (it would gain nothing).
    """
    section = {"skip_buried_members": False, "buried_depth_over_rmax": float(depth),
               "n_buried_members": 0, "n_ghosts": 0, "ghost_overhang_m": 0.0, "buried_file": None,
               "skip_reason": None}
    (out / BURIED_FILE).unlink(missing_ok=True)
    if variant != "unbreakable":
        section["skip_reason"] = f"variant {variant} has no rigid clumps"
        return section
    if not skip:
        section["skip_reason"] = "dst.skip_buried_members is false"
        return section
    if mpi:
        section["skip_reason"] = (f"{mpi} MPI ranks: the subdomain split takes balls and clumps, "
                                  "not stand-ins, so every member is sent")
        return section
    pos, rad, own = balls["pos"], balls["radius"], balls["owner"]
    mask = buried_balls(pos, rad, own, depth=depth)
    section["skip_buried_members"] = True
    if not mask.any():
        section["skip_reason"] = "no member lies deep enough inside its block"
        return section
    g_pos, g_rad, g_own = contract.clump_ghosts(pos, rad, own, mask)
    # a block whose stand-ins would be no fewer than its buried members keeps them all
    n_blk = int(own.max()) + 1 if np.any(own >= 0) else 0
    n_bur = np.bincount(own[mask], minlength=n_blk)
    n_gho = np.bincount(g_own, minlength=n_blk)
    keep_all = n_gho >= n_bur
    mask &= ~((own >= 0) & keep_all[np.maximum(own, 0)])
    sel = ~keep_all[g_own]
    g_pos, g_rad, g_own = g_pos[sel], g_rad[sel], g_own[sel]
    if not mask.any():
        section["skip_reason"] = "no block has more buried members than the stand-ins they would need"
        return section
    np.savez(out / BURIED_FILE, buried_index=np.asarray(balls["index"])[mask].astype(np.int64),
             ghost_pos=g_pos, ghost_radius=g_rad, ghost_owner=g_own.astype(np.int64))
    section.update(n_buried_members=int(mask.sum()), n_ghosts=int(len(g_rad)), buried_file=BURIED_FILE,
                   ghost_overhang_m=_overhang(pos, rad, own, mask, g_pos, g_rad, g_own))
    return section


def _overhang(pos, rad, own, mask, g_pos, g_rad, g_own) -> float:
    """How far (m) the farthest stand-in sphere of a block reaches beyond the block's kept members
    along any axis (0 when every stand-in lies within their bounding box)."""
    worst = 0.0
    for k in np.unique(g_own):
        kept = (own == k) & ~mask
        lo = (pos[kept] - rad[kept, None]).min(0)
        hi = (pos[kept] + rad[kept, None]).max(0)
        g = g_own == k
        below = lo - (g_pos[g] - g_rad[g, None])
        above = (g_pos[g] + g_rad[g, None]) - hi
        worst = max(worst, float(below.max()), float(above.max()))
    return max(worst, 0.0)
