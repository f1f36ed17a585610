"""YADE balancing of an S-RM assembly: blocks as rigid clumps, soil balls free.

Run by ``srmyade build`` in a work directory holding this script, ``balance_spec.json`` and
``sample.npz``:  ``yade -n -j2 -x balance.py``.  Writes ``balanced.npz`` (``ball_pos`` of every
ball after relaxation, same order as ``sample.npz``) and ``summary.json``. YADE side: stdlib,
numpy and yade only.

Scene: a closed cylinder (facet side wall, floor and lid walls), FrictMat with ``young`` no
softer than the stiffest DST contact (the front-end passes YADE's young for the largest E* of
Tables 3-4), no gravity, local damping. The front-end has already relaxed the overlaps
geometrically; this run checks that the sample rests under the test stiffness. It stops when the
largest overlap (``penetrationDepth`` / smaller radius, over every interaction; the ball radius
for walls and facets) is at most ``max_overlap`` AND either the unbalanced force is below the
target (nan: no contacts) or no ball moved more than ``rest_displacement`` x the smallest radius
over the last ``check_every`` steps; or at the iteration limit. Progress lines:
``SRMYADE_PROGRESS <fraction> <message>``.
"""
import json
import math
import os
import sys
import time

import numpy as np
from yade import O, geom, utils
from yade.wrapper import (
    Bo1_Facet_Aabb,
    Bo1_Sphere_Aabb,
    Bo1_Wall_Aabb,
    ForceResetter,
    FrictMat,
    Ig2_Facet_Sphere_ScGeom,
    Ig2_Sphere_Sphere_ScGeom,
    Ig2_Wall_Sphere_ScGeom,
    InsertionSortCollider,
    InteractionLoop,
    Ip2_FrictMat_FrictMat_FrictPhys,
    Law2_ScGeom_FrictPhys_CundallStrack,
    NewtonIntegrator,
)

sys.path.insert(0, os.getcwd())
import srm_contract as contract  # noqa: E402  (copied beside this script by srmyade.run.balance)


# ---------------------------------------------------------------- scene
def build_scene(spec):
    """Materials, clumped blocks, free soil balls, the closed cylinder and the engines.

    Returns the YADE body id of every ball (``sample.npz`` order) and the smallest radius.
    """
    D, H = float(spec["box_diameter"]), float(spec["box_height"])
    young, friction = float(spec["young"]), float(spec["friction"])
    segments = int(spec["wall_segments"])
    z = np.load(spec["sample"])
    pos = np.asarray(z["ball_pos"], float)
    rad = np.asarray(z["ball_radius"], float)
    owner = np.asarray(z["ball_owner"], int)
    soil_mat = O.materials.append(FrictMat(young=young, poisson=0.5, density=float(spec["density_soil"]),
                                           frictionAngle=math.atan(friction), label="soil"))
    block_mat = O.materials.append(FrictMat(young=young, poisson=0.5, density=float(spec["density_block"]),
                                            frictionAngle=math.atan(friction), label="block"))
    wall_mat = O.materials.append(FrictMat(young=float(spec["wall_young"]), poisson=0.5, density=1000,
                                           frictionAngle=0.0, label="wall"))
    ids = np.zeros(len(rad), int)
    for k in np.unique(owner[owner >= 0]):
        members = np.flatnonzero(owner == k)
        spheres = [utils.sphere(tuple(pos[i]), float(rad[i]), material=block_mat) for i in members]
        _cid, mids = O.bodies.appendClumped(spheres)
        ids[members] = mids
    for i in np.flatnonzero(owner < 0):
        ids[i] = O.bodies.append(utils.sphere(tuple(pos[i]), float(rad[i]), material=soil_mat))
    R_facets = 0.5 * D / math.cos(math.pi / segments)  # facet mid-lines on the box radius
    O.bodies.append(geom.facetCylinder(center=(0, 0, 0.5 * H), radius=R_facets, height=H,
                                       segmentsNumber=segments, wallMask=4, material=wall_mat))
    O.bodies.append(utils.wall(0.0, axis=2, sense=1, material=wall_mat))
    O.bodies.append(utils.wall(H, axis=2, sense=-1, material=wall_mat))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb(), Bo1_Wall_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                        [Ip2_FrictMat_FrictMat_FrictPhys()],
                        [Law2_ScGeom_FrictPhys_CundallStrack()]),
        NewtonIntegrator(damping=float(spec["damping"]), gravity=(0, 0, 0)),
    ]
    O.dt = float(spec["timestep_safety"]) * utils.PWaveTimeStep()
    return ids, float(rad.min())


# ---------------------------------------------------------------- measurements
def escaped(ids, D, H):
    """Balls whose centre left the box."""
    n = 0
    for i in ids:
        p = O.bodies[int(i)].state.pos
        if math.hypot(p[0], p[1]) > 0.5 * D or p[2] < 0 or p[2] > H:
            n += 1
    return n


def max_overlap():
    """Largest penetrationDepth / smaller radius over the real interactions (0 if none)."""
    worst = 0.0
    for it in O.interactions:
        if not it.isReal:
            continue
        pd = it.geom.penetrationDepth
        if pd <= 0:
            continue
        r = [getattr(O.bodies[b].shape, "radius", None) for b in (it.id1, it.id2)]
        r = [x for x in r if x is not None]
        if r:
            worst = max(worst, pd / min(r))
    return worst


def positions(ids):
    return np.array([list(O.bodies[int(i)].state.pos) for i in ids]).reshape(-1, 3)


def progress(fraction, message):
    print(contract.format_progress(fraction, message))
    sys.stdout.flush()


# ---------------------------------------------------------------- run
def relax(spec, ids, r_min):
    """Step until at rest (see the module docstring) or ``max_iter``; return the summary terms."""
    max_iter, chunk = int(spec["max_iter"]), int(spec["check_every"])
    tol, target_unb = float(spec["max_overlap"]), float(spec["unbalanced_force"])
    status, unb, moved = "max_iter", float("nan"), float("nan")
    rest_disp = float(spec["rest_displacement"]) * r_min
    O.step()  # build the interactions of the start state
    ov0 = max_overlap()
    ov = ov0
    progress(0.0, "balancing %d balls, max overlap %.4f" % (len(ids), ov0))
    p_prev = positions(ids)
    while O.iter < max_iter:
        O.run(min(chunk, max_iter - O.iter), True)
        unb = utils.unbalancedForce()
        ov = max_overlap()
        p_now = positions(ids)
        moved = float(np.max(np.linalg.norm(p_now - p_prev, axis=1))) if len(p_now) else 0.0
        p_prev = p_now
        progress(O.iter / float(max_iter), "iter %d unbalanced %.3g max overlap %.4f max move %.3g m"
                 % (O.iter, unb, ov, moved))
        # at rest: overlaps within the tolerance and either the forces balance (the unbalanced
        # force is nan with no contact) or nothing moves any more (a loose, unconfined packing
        # whose few touching contacts keep the unbalanced-force ratio near 1)
        if ov <= tol and (unb != unb or unb < target_unb or moved <= rest_disp):
            status = "converged"
            break
    return {"status": status, "iterations": int(O.iter), "unbalanced_force": unb,
            "max_overlap_start": ov0, "max_overlap": ov, "max_overlap_target": tol,
            "max_move_last_check_m": moved, "rest_displacement_m": rest_disp}


def main():
    t0 = time.time()
    with open("balance_spec.json") as fh:
        spec = contract.check_spec(json.load(fh))
    ids, r_min = build_scene(spec)
    out = relax(spec, ids, r_min)
    new_pos = positions(ids)
    if not np.all(np.isfinite(new_pos)):
        with open("summary.json", "w") as fh:
            json.dump({"status": "diverged", "reason": "NaN ball position"}, fh)
        sys.exit(contract.EXIT_DIVERGED)
    n_out = escaped(ids, float(spec["box_diameter"]), float(spec["box_height"]))
    np.savez("balanced.npz", ball_pos=new_pos)
    out.update(young=float(spec["young"]), n_escaped=int(n_out), dt=O.dt, n_balls=int(len(ids)),
               wall_time_s=time.time() - t0)
    with open("summary.json", "w") as fh:
        json.dump(out, fh, indent=2)
    progress(1.0, "%s after %d iterations" % (out["status"], O.iter))
    sys.exit(0)


main()
