# -*- coding: utf-8 -*-
"""YADE relaxation ("balancing") of an S-RM assembly: blocks as rigid clumps, soil balls free.

Run by ``srmyade build`` in a work directory holding this script, ``balance_spec.json`` and
``sample.npz``:  ``yade -n -j2 -x balance.py``.  Writes ``balanced.npz`` (``ball_pos`` of every
ball after relaxation, same order as ``sample.npz``) and ``summary.json``. YADE side: stdlib,
numpy and yade only.

Scene: a closed cylinder (facet side wall, floor and lid walls), FrictMat everywhere (a soft
linear contact for relaxation only: the test materials are applied by the DST script), no
gravity, local damping. The run stops when the unbalanced force falls below the target or at
the iteration limit. Progress lines: ``SRMYADE_PROGRESS <fraction> <message>``.
"""
import json
import math
import sys
import time

import numpy as np
from yade import O, utils, geom
from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, Bo1_Facet_Aabb,
                          Bo1_Wall_Aabb, InteractionLoop, Ig2_Sphere_Sphere_ScGeom,
                          Ig2_Facet_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
                          Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack,
                          NewtonIntegrator, FrictMat, PyRunner)

# ---------------------------------------------------------------- parameters
with open("balance_spec.json") as fh:
    spec = json.load(fh)
D = float(spec["box_diameter"])
H = float(spec["box_height"])
young = float(spec["young"])
density_soil = float(spec["density_soil"])
density_block = float(spec["density_block"])
friction = float(spec["friction"])
damping = float(spec["damping"])
max_iter = int(spec["max_iter"])
target_unb = float(spec["unbalanced_force"])
chunk = int(spec.get("check_every", 200))
dt_safety = float(spec.get("timestep_safety", 0.5))
segments = int(spec.get("wall_segments", 48))

z = np.load("sample.npz")
pos = np.asarray(z["ball_pos"], float)
rad = np.asarray(z["ball_radius"], float)
owner = np.asarray(z["ball_owner"], int)

# ---------------------------------------------------------------- materials and bodies
soil_mat = O.materials.append(FrictMat(young=young, poisson=0.5, density=density_soil,
                                       frictionAngle=math.atan(friction), label="soil"))
block_mat = O.materials.append(FrictMat(young=young, poisson=0.5, density=density_block,
                                        frictionAngle=math.atan(friction), label="block"))
wall_mat = O.materials.append(FrictMat(young=10 * young, poisson=0.5, density=1000,
                                       frictionAngle=0.0, label="wall"))

ids = np.zeros(len(rad), int)
for k in np.unique(owner[owner >= 0]):
    members = np.flatnonzero(owner == k)
    spheres = [utils.sphere(tuple(pos[i]), float(rad[i]), material=block_mat) for i in members]
    cid, mids = O.bodies.appendClumped(spheres)
    ids[members] = mids
soil = np.flatnonzero(owner < 0)
for i in soil:
    ids[i] = O.bodies.append(utils.sphere(tuple(pos[i]), float(rad[i]), material=soil_mat))
grow_start = float(spec.get("soil_growth_start", 0.7))
grow_iter = int(spec.get("soil_growth_iter", 0.25 * max_iter))
soil_ids = [int(ids[i]) for i in soil]
soil_r = [float(rad[i]) for i in soil]


def grow_soil():
    """Soil radii grow from grow_start x to full size over grow_iter steps, so that the large
    initial soil-block overlaps (Eq. 20, up to the threshold) are released gradually."""
    f = min(1.0, grow_start + (1.0 - grow_start) * O.iter / float(max(grow_iter, 1)))
    for b, r in zip(soil_ids, soil_r):
        O.bodies[b].shape.radius = f * r


grow_soil()

R_facets = 0.5 * D / math.cos(math.pi / segments)  # facet mid-lines on the box radius
O.bodies.append(geom.facetCylinder(center=(0, 0, 0.5 * H), radius=R_facets, height=H,
                                   segmentsNumber=segments, wallMask=4, material=wall_mat))
O.bodies.append(utils.wall(0.0, axis=2, sense=1, material=wall_mat))
O.bodies.append(utils.wall(H, axis=2, sense=-1, material=wall_mat))

# ---------------------------------------------------------------- engines
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=damping, gravity=(0, 0, 0)),
    PyRunner(command="grow_soil()", iterPeriod=10, label="grower"),
]
O.dt = dt_safety * utils.PWaveTimeStep()


def escaped():
    """Balls whose centre left the box."""
    n = 0
    for i in ids:
        p = O.bodies[int(i)].state.pos
        if math.hypot(p[0], p[1]) > 0.5 * D or p[2] < 0 or p[2] > H:
            n += 1
    return n


# ---------------------------------------------------------------- run
t0 = time.time()
status, unb = "max_iter", float("nan")
print("SRMYADE_PROGRESS 0.0 balancing %d balls" % len(rad))
sys.stdout.flush()
grow_soil()
while O.iter < max_iter:
    O.run(min(chunk, max_iter - O.iter), True)
    unb = utils.unbalancedForce()
    print("SRMYADE_PROGRESS %.4f iter %d unbalanced %.3g" % (O.iter / float(max_iter), O.iter, unb))
    sys.stdout.flush()
    if O.iter >= grow_iter:
        grower.dead = True
    if O.iter >= grow_iter and unb == unb and unb < target_unb:
        status = "converged"
        break
    if unb != unb and O.iter > max(chunk, grow_iter):  # nan: no contact left at all
        status = "converged"
        break

new_pos = np.array([list(O.bodies[int(i)].state.pos) for i in ids]).reshape(-1, 3)
if not np.all(np.isfinite(new_pos)):
    with open("summary.json", "w") as fh:
        json.dump({"status": "diverged", "reason": "NaN ball position"}, fh)
    sys.exit(3)
n_out = escaped()
np.savez("balanced.npz", ball_pos=new_pos)
with open("summary.json", "w") as fh:
    json.dump({"status": status, "iterations": int(O.iter), "unbalanced_force": unb,
               "n_escaped": int(n_out), "dt": O.dt, "n_balls": int(len(rad)),
               "wall_time_s": time.time() - t0}, fh, indent=2)
print("SRMYADE_PROGRESS 1.0 %s after %d iterations" % (status, O.iter))
sys.stdout.flush()
sys.exit(0)
