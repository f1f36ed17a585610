# ruff: noqa  -- verbatim minimal reproduction cases for YADE 2023.02a yade.mpy (docs/yade.md, MPI)
"""T3: mergeScene() mid-run (checkpoint), O.save on rank 0, then splitScene() again and go on."""
import faulthandler
import os
import sys

faulthandler.enable()
sys.path.insert(0, os.getcwd())
from mpy_scene import *

sc = build("create")
from yade import mpy as mp

mp.MASTER_UPDATE_STATES = True
_orig = mp.sendRecvStates
def _fixed():
    _orig()
    if mp.rank == 0:
        mp.comm.barrier()
mp.sendRecvStates = _fixed
assign_subdomains(sc, mp.numThreads - 1)
for i in sc["grid"]:
    O.bodies[i].subdomain = 1
mp.splitScene()
top = sc["top"]
for k in range(300):
    O.step()
    if O.bodies[top] is not None:
        O.bodies[top].state.vel = (0, 0, -0.2)
mp.mergeScene()
if mp.rank == 0:
    O.save("t3.yade.gz")
    print("T3 merged", len([b for b in O.bodies]), O.interactions.countReal(), O.bodies[sc["clump"]].state.pos[2])
sys.stdout.flush()
mp.splitScene()
for k in range(300):
    O.step()
print("T3 after resplit rank", mp.rank, len([b for b in O.bodies]), O.interactions.countReal())
sys.stdout.flush()
mp.comm.barrier()
mp.MPI.Finalize()
os._exit(0)
