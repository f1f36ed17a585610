# ruff: noqa  -- verbatim minimal reproduction cases for YADE 2023.02a yade.mpy (docs/yade.md, MPI)
"""T2: plate servo with the force by reduction, bonds (cut / not cut by the decomposition),
clump, walls + facets; serial vs MPI.  Env: T_CUT=1 lets the decomposition cut the bonded
cluster (with T_REBOND=1: re-create the lost cross bonds after the split)."""
import faulthandler
import json
import os
import sys

faulthandler.enable()
sys.path.insert(0, os.getcwd())
from mpy_scene import *

sc = build("create")
CUT = os.environ.get("T_CUT", "1") == "1"
REBOND = os.environ.get("T_REBOND", "0") == "1"
if MPI:
    from yade import mpy as mp
    mp.MASTER_UPDATE_STATES = os.environ.get("T_MUS", "1") == "1"
    _orig = mp.sendRecvStates
    def _fixed():
        _orig()
        if mp.rank == 0 and mp.MASTER_UPDATE_STATES:
            mp.comm.barrier()   # 2023.02a: master returns without the workers' barrier
    mp.sendRecvStates = _fixed
    assign_subdomains(sc, mp.numThreads - 1)
    if not CUT:  # whole cluster on worker 1 (no bond crosses a boundary)
        for i in sc["grid"]:
            O.bodies[i].subdomain = 1
    mp.splitScene()
    rank, comm = mp.rank, mp.comm
    if REBOND:
        n = 0
        for a, b in sc["pairs"]:
            if O.bodies[a] is None or O.bodies[b] is None:
                continue
            try:
                O.interactions[a, b]
                continue
            except IndexError:
                pass
            it = utils.createInteraction(a, b)
            it.phys.normalAdhesion = 2e6 * R * R; it.phys.shearAdhesion = 2e6 * R * R
            it.phys.unp = it.geom.penetrationDepth; it.phys.maxRollPl = -1.0
            it.phys.fragile = True; it.phys.cohesionBroken = False
            n += 1
        print("T2 rank", rank, "re-created", n, "cross bonds")
else:
    rank, comm = -1, None
def allsum(v):
    return comm.allreduce(v) if comm is not None else v
def local(i):
    return (not MPI) or O.bodies[i].subdomain == rank
def plate():
    top = sc["top"]
    fn = O.forces.f(top)[2] if (not MPI or rank > 0) else 0.0
    kn = 0.0
    W = os.environ.get("T_WB", "withBody")
    seq = [] if (MPI and rank == 0) or O.bodies[top] is None else (O.interactions.withBody(top) if W == "withBody" else O.interactions)
    for i in seq:
        if top not in (i.id1, i.id2):
            continue
        o = i.id1 if i.id2 == top else i.id2
        if i.isReal and local(o):
            kn += i.phys.kn
    return allsum(fn), allsum(kn)
def intact():
    n = 0
    for a, b in sc["pairs"]:
        if O.bodies[a] is None or not local(a) or O.bodies[b] is None:
            continue
        try:
            i = O.interactions[a, b]
        except IndexError:
            continue
        if i.isReal and not i.phys.cohesionBroken:
            n += 1
    return allsum(n)
def owned():
    return allsum(sum(1 for b in O.bodies if b is not None and local(b.id) and not b.isSubdomain and b.id not in [sc["top"], sc["floor"]] + sc["side"]))
target = 3.0  # N on the plate
vi = 0.0
rows = []
for k in range(1, 3001):
    O.step()
    if k % 5 == 0:
        fn, kn = plate()
        if kn <= 0:
            v = -0.5
        else:
            vp = -0.5 * (target - fn) / (kn * 5 * O.dt); vi += 0.05 * vp
            v = max(-0.5, min(0.5, vp + vi))
        if O.bodies[sc["top"]] is not None:
            O.bodies[sc["top"]].state.vel = (0, 0, v)
    if k % 500 == 0:
        fn, kn = plate()
        c = O.bodies[sc["clump"]]
        cz = c.state.pos[2] if (c is not None and local(c.id)) else 0.0
        rows.append(dict(step=k, plate_N=round(fn, 5), floor_N=round(allsum(O.forces.f(sc["floor"])[2] if (not MPI or rank > 0) else 0.0), 4),
                         plate_z_mm=round(1e3 * O.bodies[sc["top"]].state.pos[2], 5) if O.bodies[sc["top"]] is not None else None, intact=intact(), bodies=owned(),
                         clump_z_mm=round(1e3 * allsum(cz), 5)))
if rank <= 0:
    for r in rows:
        print("T2", json.dumps(r))
sys.stdout.flush()
if MPI:
    comm.barrier()
    mp.MPI.Finalize()
os._exit(0)
