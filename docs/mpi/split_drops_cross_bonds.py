# ruff: noqa  -- verbatim minimal reproduction cases for YADE 2023.02a yade.mpy (docs/yade.md, MPI)
"""T1: do bonds made by utils.createInteraction before the split survive it on every rank?"""
import json
import os
import sys

sys.path.insert(0, os.getcwd())
from mpy_scene import *

sc = build("create")
nb0 = len(sc["pairs"])
if MPI:
    from yade import mpy as mp
    mp.MASTER_UPDATE_STATES = os.environ.get("T_MUS", "1") == "1"
    mp.VERBOSE_OUTPUT = os.environ.get("T_VERB") == "1"
    assign_subdomains(sc, mp.numThreads - 1)
    mp.splitScene()
    rank = mp.rank
else:
    rank = -1
def bond_report():
    n_here = n_coh = n_cross = 0
    for a, b in sc["pairs"]:
        ba, bb = O.bodies[a], O.bodies[b]
        if ba is None or bb is None:
            continue
        n_here += 1
        try:
            i = O.interactions[a, b]
        except IndexError:
            i = None
        if i is not None and i.isReal and i.phys.normalAdhesion > 0 and not i.phys.cohesionBroken:
            n_coh += 1
            if ba.subdomain != bb.subdomain:
                n_cross += 1
    return dict(rank=rank, bodies=len([b for b in O.bodies]), pairs_with_both_bodies=n_here,
                cohesive_bonds=n_coh, cohesive_cross=n_cross, n_intrs=O.interactions.countReal())
print("T1 after split", json.dumps(bond_report()))
MODE = os.environ.get('T_MODE', 'step')
if MPI and MODE == 'mpirun':
    mp.mpirun(200)
else:
    for k in range(200):
        O.step()
print("T1 after 200 steps", json.dumps(bond_report()), "iter", O.iter)
sys.stdout.flush()
if MPI:
    mp.MPI.COMM_WORLD.Barrier()
os._exit(0)
