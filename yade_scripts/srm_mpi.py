"""Rank-aware measurements for ``run_dst.py`` under YADE's MPI mode (``yade.mpy``).

``run_dst.py`` asks one object, :data:`WORLD`, for every quantity that needs all bodies or
interactions (plate force, ring forces, unbalanced force, kinetic energy, coordination, the
balls' bounding box) and for the collectives of its control loop (sums, broadcasts, gathers).
Serial runs get :class:`srm_common.SerialWorld`, which calls exactly the YADE functions the serial script always
called (results stay bit-identical); ``mpiexec -n N+1 yade -n -x run_dst.py`` gets
:class:`Parallel`, which does the same over the subdomains with ``mpi4py`` reductions.

The MPI layout (docs/yade.md, *MPI*): rank 0 ("master") holds the boundary bodies (walls,
ring facets) and integrates them; ranks 1..N hold the balls. Blocks are never cut: every ball
of a block (and a rigid clump with its members) lives in the subdomain of the block's centroid,
soil balls are split into N slabs along x with equal counts. This is a workaround for YADE
2023.02a, whose ``mpy.splitScene`` drops every interaction between bodies of different
subdomains (a bond cut by a subdomain boundary is lost; see docs/mpi/).

Two more 2023.02a issues are patched or avoided here: ``MASTER_UPDATE_STATES = True`` (needed
so that the workers see the servo-driven plate and the moving ring) deadlocks because the master
skips the closing barrier of ``sendRecvStates`` (:func:`_patch_master_barrier`), and
``O.interactions.withBody(id)`` aborts the process when ``id`` is not present on that rank
(every call here checks ``O.bodies[id]`` first).

Standard library, numpy, yade and (under MPI) mpi4py only.
"""
from __future__ import annotations

import os
import sys
import time
import traceback

import numpy as np
from yade import O, utils

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import srm_common as sc  # noqa: E402


class Parallel(sc.SerialWorld):
    """``yade.mpy`` subdomains: rank 0 = boundary bodies, ranks 1..N = balls.

    Every method is collective: all ranks call it at the same step, in the same order (the
    control loop of ``run_dst.py`` is identical on every rank; its branch decisions use only
    reduced or broadcast values).
    """

    active = True

    def __init__(self):
        from yade import mpy
        self.mp = mpy
        self.comm = mpy.comm
        self.rank = int(mpy.rank)
        self.size = int(mpy.numThreads)
        self.is_root = self.rank == 0
        self.MPI = mpy.MPI
        self.t_comm = 0.0  # wall time in our own collectives
        self.n_bodies_serial = 0
        _patch_master_barrier(mpy)

    # ---------------------------------------------------------------- collectives
    def _timed(self, fn, *args, **kw):
        t0 = time.time()
        out = fn(*args, **kw)
        self.t_comm += time.time() - t0
        return out

    def allsum(self, value):
        return self._timed(self.comm.allreduce, value, op=self.MPI.SUM)

    def allmin(self, values):
        """Element-wise minimum of a float array over the ranks."""
        parts = self._timed(self.comm.allgather, np.asarray(values, float))
        return np.min(parts, axis=0)

    def allmax(self, values):
        """Element-wise maximum of a float array over the ranks."""
        parts = self._timed(self.comm.allgather, np.asarray(values, float))
        return np.max(parts, axis=0)

    def bcast(self, value):
        return self._timed(self.comm.bcast, value, root=0)

    def gather(self, items: list) -> list:
        parts = self._timed(self.comm.gather, list(items), root=0)
        return [x for p in parts for x in p] if self.is_root else []

    def comm_time(self) -> float:
        """Wall time (s) spent in mpy's engines (state/force exchange, collider sync) and in
        our collectives on this rank (``O.timingEnabled`` is on under MPI)."""
        t = self.t_comm
        for e in O.engines:
            if getattr(e, "label", "") in ("sendRecvStatesRunner", "isendRecvForcesRunner",
                                           "waitForcesRunner", "collisionChecker"):
                t += e.execTime * 1e-9
        return t

    # ---------------------------------------------------------------- ownership
    def owns(self, body_id: int) -> bool:
        b = O.bodies[body_id]
        return b is not None and b.subdomain == self.rank

    # ---------------------------------------------------------------- measurements
    def force(self, body_id: int, axis: int) -> float:
        """Sum of the workers' partial contact forces on a boundary body (the master's
        accumulated copy is left out so nothing counts twice)."""
        part = O.forces.f(body_id)[axis] if self.rank > 0 and O.bodies[body_id] is not None else 0.0
        return self.allsum(part)

    def sum_forces(self, ids: list, direction: tuple) -> float:
        part = 0.0
        if self.rank > 0:
            present = [i for i in ids if O.bodies[i] is not None]
            part = utils.sumForces(present, direction) if present else 0.0
        return self.allsum(part)

    def kn_sum(self, body_id: int) -> float:
        kn = 0.0
        if self.rank > 0 and O.bodies[body_id] is not None:
            for i in O.interactions.withBody(body_id):
                other = i.id1 if i.id2 == body_id else i.id2
                if i.isReal and self.owns(other):
                    kn += i.phys.kn
        return self.allsum(kn)

    def _own_interactions(self):
        """Real interactions counted once: by the rank owning ``id1`` (balls have the
        smaller ids, boundary bodies are appended after them)."""
        for i in O.interactions:
            if i.isReal and self.owns(i.id1):
                yield i

    def unbalanced_force(self) -> float:
        """``utils.unbalancedForce`` over the subdomains (mean body force / mean contact force)."""
        g = None
        for e in O.engines:
            if type(e).__name__ == "NewtonIntegrator":
                g = e.gravity
        sf = nb = 0.0
        if self.rank > 0:
            for b in O.bodies:
                if b is None or b.subdomain != self.rank or b.isSubdomain or b.isClumpMember \
                        or not b.dynamic:
                    continue
                f = O.forces.f(b.id) + b.state.mass * g
                sf += f.norm()
                nb += 1
        si = ni = 0.0
        if self.rank > 0:
            for i in self._own_interactions():
                si += (i.phys.normalForce + i.phys.shearForce).norm()
                ni += 1
        sf, nb, si, ni = self.allsum(np.array([sf, nb, si, ni]))
        if nb == 0 or ni == 0 or si == 0:
            return float("nan")
        return (sf / nb) / (si / ni)

    def kinetic_energy(self) -> float:
        """Translational + rotational kinetic energy of the owned dynamic bodies, summed."""
        e = 0.0
        if self.rank > 0:
            for b in O.bodies:
                if b is None or b.subdomain != self.rank or b.isSubdomain or b.isClumpMember \
                        or not b.dynamic:
                    continue
                s = b.state
                e += 0.5 * s.mass * s.vel.squaredNorm()
                w = s.ori.conjugate() * s.angVel
                e += 0.5 * (s.inertia[0] * w[0] ** 2 + s.inertia[1] * w[1] ** 2
                            + s.inertia[2] * w[2] ** 2)
        return self.allsum(e)

    def coordination(self) -> float:
        """``2 C / N`` as ``utils.avgNumInteractions`` (N = bodies of the serial scene)."""
        c = sum(1 for _ in self._own_interactions()) if self.rank > 0 else 0
        return 2.0 * self.allsum(c) / max(1, self.n_bodies_serial)

    def aabb_extrema(self):
        """Bounding box of the owned sphere centres +- radius, over all ranks."""
        lo = np.full(3, np.inf)
        hi = np.full(3, -np.inf)
        if self.rank > 0:
            for b in O.bodies:
                if b is None or b.subdomain != self.rank or b.isSubdomain:
                    continue
                r = getattr(b.shape, "radius", None)
                if r is None:
                    continue
                p = b.state.pos
                for k in range(3):
                    lo[k] = min(lo[k], p[k] - r)
                    hi[k] = max(hi[k], p[k] + r)
        lo = self.allmin(lo)
        hi = self.allmax(hi)
        return tuple(lo), tuple(hi)

    def count_owned_balls(self, ball_ids: list) -> int:
        """How many of ``ball_ids`` exist on their owning rank (a lost body lowers it)."""
        n = 0
        if self.rank > 0:
            for i in ball_ids:
                b = O.bodies[i]
                if b is not None and b.subdomain == self.rank:
                    n += 1
        return self.allsum(n)

    def abort(self, code: int) -> None:
        """Leave every rank with ``code`` (a collective decision: all ranks call it)."""
        sys.stdout.flush()
        try:
            self.comm.barrier()
            self.MPI.Finalize()
        finally:
            os._exit(code)

    def fail(self, exc: BaseException) -> None:
        """One rank hit an error: print it and abort the whole MPI job (no rank hangs)."""
        print("srmyade: error on MPI rank %d: %s" % (self.rank, exc))
        traceback.print_exc(file=sys.stdout)
        sys.stdout.flush()
        self.MPI.COMM_WORLD.Abort(1)


def _patch_master_barrier(mpy) -> None:
    """2023.02a: with ``MASTER_UPDATE_STATES`` the master returns from ``sendRecvStates``
    before the barrier the workers wait in; add it (mpy's PyRunner looks the function up in
    the module at every call, so replacing the attribute is enough)."""
    if getattr(mpy, "_srmyade_patched", False):
        return
    original = mpy.sendRecvStates

    def send_recv_states():
        original()
        if mpy.rank == 0 and mpy.MASTER_UPDATE_STATES:
            mpy.comm.barrier()

    mpy.sendRecvStates = send_recv_states
    mpy.MASTER_UPDATE_STATES = True
    mpy._srmyade_patched = True


def make_world():
    """:class:`Parallel` under ``mpiexec`` with more than one process, else
    :class:`srm_common.SerialWorld`.

    Raises
    ------
    RuntimeError
        Started by ``mpiexec`` but ``mpi4py`` (Debian ``python3-mpi4py``) is missing.
    """
    if sc.mpi_world_size() <= 1:
        return sc.SerialWorld()
    try:
        import mpi4py  # noqa: F401
    except ImportError as exc:
        raise RuntimeError("mpi4py is missing in YADE's Python: apt-get install python3-mpi4py "
                           "openmpi-bin") from exc
    return Parallel()


# --------------------------------------------------------------------------- decomposition
def slab_edges(x: np.ndarray, n: int) -> np.ndarray:
    """``n - 1`` interior x positions splitting ``x`` into ``n`` slabs of equal counts."""
    if n <= 1 or len(x) == 0:
        return np.zeros(0)
    return np.quantile(np.asarray(x, float), np.arange(1, n) / n)


def assign_subdomains(world: Parallel, ball_ids: list, owner: list, clump_ids: list,
                      boundary_ids: list) -> dict:
    """Set ``body.subdomain`` before the split: boundaries on 0, balls on 1..N.

    Soil balls go to x-slabs of equal counts; each block (all its balls, and its clump body)
    goes, whole, to the slab of its centroid, so no bond and no clump crosses a subdomain
    boundary (2023.02a loses cross-boundary interactions at the split).

    Returns
    -------
    dict
        ``edges`` (x of the slab boundaries, m), ``balls_per_rank`` (list, index = rank).
    """
    n = world.size - 1
    ids = np.asarray(ball_ids, int)
    own = np.asarray(owner, int)
    pos = np.array([tuple(O.bodies[int(i)].state.pos) for i in ids]).reshape(-1, 3)
    soil = own < 0
    edges = slab_edges(pos[soil, 0] if np.any(soil) else pos[:, 0], n)
    sd = 1 + np.searchsorted(edges, pos[:, 0])
    for k in np.unique(own[~soil]):
        m = own == k
        sd[m] = 1 + int(np.searchsorted(edges, float(np.mean(pos[m, 0]))))
    for i, s in zip(ids, sd):
        O.bodies[int(i)].subdomain = int(s)
    for cid in clump_ids:
        members = [int(m) for m in O.bodies[cid].shape.members.keys()]
        O.bodies[cid].subdomain = O.bodies[members[0]].subdomain
    for i in boundary_ids:
        O.bodies[int(i)].subdomain = 0
    counts = [0] * (n + 1)
    for s in sd:
        counts[int(s)] += 1
    return {"edges": [float(e) for e in edges], "balls_per_rank": counts}


def split(world: Parallel, verlet_dist: float) -> None:
    """Distribute the scene (``mpy.splitScene``); every rank calls it after building the
    same scene. ``verlet_dist`` (m) is set explicitly: the master has no spheres, and YADE's
    relative default (-0.5) would make its collider run, and all ranks sync, every step."""
    world.n_bodies_serial = len(O.bodies)
    for e in O.engines:
        if type(e).__name__ == "InsertionSortCollider":
            e.verletDist = float(verlet_dist)
    O.timingEnabled = True
    world.mp.splitScene()


class NullRecorder:
    """Stands in for a :class:`srm_common.CsvRecorder` on the ranks that write nothing."""

    def __init__(self, n: int = 0):
        self.n = int(n)

    def add(self, row: dict) -> None:
        self.n += 1

    def close(self) -> None:
        pass


def check_divergence(world, limits: dict):
    """:func:`srm_common.check_divergence` with the kinetic energy and the bounding box taken
    over all subdomains (same limits, same messages); every rank gets the same answer."""
    return sc.check_divergence(limits, ke=world.kinetic_energy(), extrema=world.aabb_extrema())
