# ruff: noqa  -- verbatim minimal reproduction cases for YADE 2023.02a yade.mpy (docs/yade.md, MPI)
"""Scene shared by the docs/mpi scripts (YADE 2023.02a, yade.mpy): a bonded CohFrict cluster cut by x = 0,
floor + top plate walls, 4 side facets, plate moving down.  Run serial or under mpiexec."""
import os

import yade.wrapper as w
from yade import O, geom, utils

MPI = os.environ.get("OMPI_COMM_WORLD_SIZE") is not None
R = 1e-3
def build(bond_mode="create"):
    O.reset()
    coh = O.materials.append(w.CohFrictMat(young=1e8, poisson=0.5, density=2600, frictionAngle=0.5,
          isCohesive=True, normalCohesion=2e6, shearCohesion=2e6, momentRotationLaw=True,
          etaRoll=0.05, alphaKr=0.25, fragile=True, label="coh"))
    cl = O.materials.append(w.CohFrictMat(young=1e8, poisson=0.5, density=2600, frictionAngle=0.5,
          isCohesive=False, momentRotationLaw=True, etaRoll=0.05, alphaKr=0.25, label="clump"))
    wall = O.materials.append(w.FrictMat(young=1e8, poisson=0.5, density=2600, frictionAngle=0.0, label="wall"))
    nx, ny, nz = 10, 5, 5
    grid = {}
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                p = ((i - nx / 2 + 0.5) * 2 * R, (j - ny / 2 + 0.5) * 2 * R, R + k * 2 * R)
                grid[i, j, k] = O.bodies.append(utils.sphere(p, R, material=coh))
    # clump of 4 balls straddling x = 0 on top of the cluster
    z = R + nz * 2 * R + 0.2 * R
    balls4 = [utils.sphere((x, 0, z), R, material=cl) for x in (-3 * R, -R, R, 3 * R)]
    if os.environ.get("T_NOCLUMP") == "1":  # the same 4 balls, free
        mids = O.bodies.append(balls4); cid = mids[0]
    else:
        cid, mids = O.bodies.appendClumped(balls4)
    top_z = z + R + 0.02 * R
    floor = O.bodies.append(utils.wall(0, axis=2, sense=1, material=wall))
    top = O.bodies.append(utils.wall(top_z, axis=2, sense=-1, material=wall))
    side = O.bodies.append(geom.facetBox((0, 0, top_z / 2), (nx * R + 0.1 * R, ny * R + 0.1 * R, top_z / 2),
                                         wallMask=15, material=wall))
    for i in [floor, top] + list(side):
        O.bodies[i].state.blockedDOFs = "xyzXYZ"
    O.engines = [w.ForceResetter(),
                 w.InsertionSortCollider([w.Bo1_Sphere_Aabb(), w.Bo1_Wall_Aabb(), w.Bo1_Facet_Aabb()], label="collider"),
                 w.InteractionLoop([w.Ig2_Sphere_Sphere_ScGeom6D(), w.Ig2_Wall_Sphere_ScGeom(), w.Ig2_Facet_Sphere_ScGeom6D()],
                                   [w.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(label="ip2"), w.Ip2_FrictMat_FrictMat_FrictPhys()],
                                   [w.Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=True, useIncrementalForm=True),
                                    w.Law2_ScGeom_FrictPhys_CundallStrack()]),
                 w.NewtonIntegrator(damping=0.2, gravity=(0, 0, -9.81), label="newton")]
    O.dt = 0.3 * utils.PWaveTimeStep()
    pairs = []
    if bond_mode == "create":
        for (i, j, k), a in grid.items():
            for di, dj, dk in ((1, 0, 0), (0, 1, 0), (0, 0, 1)):
                b = grid.get((i + di, j + dj, k + dk))
                if b is None:
                    continue
                it = utils.createInteraction(a, b)
                it.phys.normalAdhesion = 2e6 * R * R
                it.phys.shearAdhesion = 2e6 * R * R
                it.phys.unp = it.geom.penetrationDepth
                it.phys.maxRollPl = -1.0
                it.phys.fragile = True
                it.phys.cohesionBroken = False
                pairs.append((a, b))
    return dict(grid=list(grid.values()), clump=cid, members=list(mids), floor=floor, top=top,
                side=list(side), pairs=pairs)

def assign_subdomains(sc, nworkers, by="x"):
    """balls by x (cut at x = 0 for 2 workers), clump + members with its centre, boundaries on 0."""
    xs = sorted(O.bodies[i].state.pos[0] for i in sc["grid"])
    def sd_of(x):
        k = int(sum(1 for q in xs if q < x) * nworkers / len(xs))
        return 1 + min(nworkers - 1, k)
    for i in sc["grid"]:
        O.bodies[i].subdomain = sd_of(O.bodies[i].state.pos[0])
    s = sd_of(O.bodies[sc["clump"]].state.pos[0] + 1e-9)
    O.bodies[sc["clump"]].subdomain = s
    for m in sc["members"]:
        O.bodies[m].subdomain = s
    for i in [sc["floor"], sc["top"]] + sc["side"]:
        O.bodies[i].subdomain = 0
