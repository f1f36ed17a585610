"""Shared YADE-side helpers of the srmyade run scripts (``run_dst.py``, ``run_ucs.py``).

Runs inside YADE's own Python (Debian ``/usr/bin/python3.11``): stdlib, numpy and yade only.
The front-end copies this file into every run directory next to the script, so a run
directory is self-contained.

Contents, in the order a script uses them:

* :func:`read_spec`, :func:`load_variant` -- ``spec.json`` and the ball set of a variant;
* :func:`make_materials`, :func:`add_balls`, :func:`make_engines` -- the YADE scene;
* :func:`make_bonds`, :class:`BondTracker` -- bonds inside blocks, tensile/shear cracks;
* :class:`ContactPatcher` -- per-pair stiffness / rolling of soil-block and block-block contacts;
* :class:`CsvRecorder`, :func:`write_json`, :func:`progress` -- outputs;
* :func:`check_divergence` -- NaN, kinetic-energy blow-up, balls leaving the box;
* :func:`save_checkpoint`, :func:`load_checkpoint` -- ``O.save`` + JSON side-car.

The simulation is driven from Python with ``O.step()`` (``O.run(n, True)`` costs ~50 ms per
call in 2023.02a and a ``PyRunner`` ~0.25 ms per call), so all control code runs between
steps, at the intervals given in ``spec["numerics"]``.

Units: SI inside; CSV columns carry their unit (mm, kPa, kN).
"""
from __future__ import annotations

import csv
import json
import math
import os
import sys
import time
import uuid

import numpy as np
import yade
from yade import O, utils  # noqa: F401  (O is the YADE Omega singleton)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import srm_contract as contract  # noqa: E402  (copied beside this file into every run directory)
from srm_contract import (  # noqa: E402,F401
    SOIL,
    SOIL_CAPPED_VARIANTS,
    TIMESTEP_RULES,
    VARIANTS,
    SpecError,
    critical_timestep,
    soil_timestep,
)

DIVERGED_EXIT_CODE = contract.EXIT_DIVERGED


# --------------------------------------------------------------------------- spec and sample
def read_spec(run_dir=".", name="spec.json"):
    """Read ``spec.json`` of a run directory and check it against the contract's schema.

    Raises
    ------
    SpecError
        Missing file, a key missing or unknown (:func:`srm_contract.check_spec`), unknown
        variant, non-positive normal stress, missing sample.
    """
    path = os.path.join(run_dir, name)
    if not os.path.isfile(path):
        raise SpecError("%s not found: export the run directory with `srmyade run dst ... --no-run`"
                        % path)
    with open(path) as fh:
        spec = json.load(fh)
    contract.check_spec(spec)
    sample = os.path.join(run_dir, spec["sample"])
    if not os.path.isfile(sample):
        raise SpecError("sample file %s not found: copy the sample.npz of the sample directory "
                        "into the run directory or re-export it" % sample)
    return spec


def load_variant(path, variant):
    """Ball set of one variant from ``sample.npz`` (:func:`srm_contract.select_variant`)."""
    with np.load(path, allow_pickle=False) as d:
        return contract.select_variant(d, variant, path)


def drop_buried(sample, path):
    """The variant's balls without the clump members ``buried.npz`` lists, and its stand-ins.

    Returns
    -------
    (dict, dict)
        ``sample`` less the buried rows (``pos``, ``radius``, ``owner``, ``index``), and the
        stand-ins (``ghost_pos``, ``ghost_radius``, ``ghost_owner``).

    Raises
    ------
    SpecError
        A listed row that is not a block ball of this variant (a ``buried.npz`` of another sample).
    """
    with np.load(path, allow_pickle=False) as z:
        rows = np.asarray(z["buried_index"], int)
        ghosts = {k: np.asarray(z[k]) for k in ("ghost_pos", "ghost_radius", "ghost_owner")}
    drop = np.isin(sample["index"], rows)
    if int(drop.sum()) != len(rows) or np.any(sample["owner"][drop] < 0):
        raise SpecError("%s lists %d buried clump members, %d of them block balls of this variant: it "
                        "belongs to another sample; re-export the run directory" % (
                            path, len(rows), int((drop & (sample["owner"] >= 0)).sum())))
    kept = dict(sample)
    for key in ("pos", "radius", "owner", "index"):
        kept[key] = np.asarray(sample[key])[~drop]
    return kept, ghosts


# --------------------------------------------------------------------------- materials
def _cohfrict(m, cohesive):
    return yade.wrapper.CohFrictMat(
        young=float(m["young"]), poisson=float(m["poisson"]), density=float(m["density"]),
        frictionAngle=float(m["friction_angle"]), isCohesive=bool(cohesive),
        normalCohesion=float(m["normal_cohesion"]) if cohesive else 0.0,
        shearCohesion=float(m["shear_cohesion"]) if cohesive else 0.0,
        momentRotationLaw=True, etaRoll=float(m["eta_roll"]),
        alphaKr=float(m["alpha_kr"]), alphaKtw=0.0, etaTwist=-1.0, fragile=True,
        label=str(m["label"]))


def make_materials(spec):
    """Append the YADE materials of ``spec["materials"]``; return ``{name: material id}``.

    ``soil``, ``block`` (bond strengths in ``normal_cohesion``/``shear_cohesion``, Pa, used
    only by :func:`make_bonds`), ``clump`` (members of rigid blocks) are ``CohFrictMat`` with
    the moment law on; ``wall`` is a ``FrictMat`` (walls dispatch to FrictPhys).
    """
    mats = spec["materials"]
    ids = {}
    for name in ("soil", "block", "clump"):
        m = dict(mats[name])
        m["label"] = name
        ids[name] = O.materials.append(_cohfrict(m, cohesive=(name == "block")))
    w = mats["wall"]
    ids["wall"] = O.materials.append(yade.wrapper.FrictMat(
        young=float(w["young"]), poisson=float(w["poisson"]),
        density=float(w["density"]), frictionAngle=float(w["friction_angle"]),
        label="wall"))
    return ids


def add_balls(sample, mat_ids, *, clumps=False, ghosts=None):
    """Add the balls of a variant; with ``clumps`` each block becomes one rigid clump.

    ``ghosts`` (``ghost_pos``, ``ghost_radius``, ``ghost_owner``: :func:`srm_contract.clump_ghosts`)
    are unbounded stand-in spheres added to their block's clump for the members left out of
    ``sample``: they carry their volume, so the clump keeps the whole block's mass, centre of mass
    and inertia, and never touch anything.

    Returns
    -------
    dict
        ``ball_ids (n)`` YADE body id of every ball (same order as ``sample``), ``clump_ids``
        (list, one per block when ``clumps``), ``clump_owner`` (the block of each clump),
        ``ghost_ids`` (body ids of the stand-ins).
    """
    pos, rad, own = sample["pos"], sample["radius"], sample["owner"]
    ids = np.zeros(len(rad), int)
    soil = np.flatnonzero(own == SOIL)
    blocks = np.flatnonzero(own >= 0)
    for i in soil:
        ids[i] = O.bodies.append(utils.sphere(tuple(pos[i]), float(rad[i]), material=mat_ids["soil"]))
    clump_ids, clump_owner, ghost_ids = [], [], []
    stand_ins = dict(contract.block_members(ghosts["ghost_owner"])) if ghosts is not None else {}
    if clumps:
        for k, members in contract.block_members(own):
            spheres = [utils.sphere(tuple(pos[i]), float(rad[i]), material=mat_ids["clump"])
                       for i in members]
            for g in stand_ins.get(int(k), ()):
                b = utils.sphere(tuple(ghosts["ghost_pos"][g]), float(ghosts["ghost_radius"][g]),
                                 material=mat_ids["clump"])
                b.bounded = False
                spheres.append(b)
            if len(spheres) == 1:
                ids[members[0]] = O.bodies.append(spheres[0])
                continue
            cid, mids = O.bodies.appendClumped(spheres)
            ids[members] = mids[:len(members)]
            ghost_ids.extend(int(i) for i in mids[len(members):])
            clump_ids.append(int(cid))
            clump_owner.append(int(k))
    else:
        for i in blocks:
            ids[i] = O.bodies.append(utils.sphere(tuple(pos[i]), float(rad[i]), material=mat_ids["block"]))
    return {"ball_ids": ids, "clump_ids": clump_ids, "clump_owner": clump_owner, "ghost_ids": ghost_ids}


def clump_check(clump_ids, clump_owner, pos, rad, owner, density):
    """Largest deviation of the clumps' YADE mass, centre of mass and inertia tensor from the
    whole blocks' (``pos``, ``rad``, ``owner``: every member, the left-out ones included):
    ``{"mass_rel", "centre_m", "inertia_rel", "n_clumps"}``."""
    worst = {"mass_rel": 0.0, "centre_m": 0.0, "inertia_rel": 0.0, "n_clumps": len(clump_ids)}
    rows = dict(contract.block_members(owner))
    for cid, k in zip(clump_ids, clump_owner):
        V, c, S = contract.sphere_moments(pos[rows[k]], rad[rows[k]])
        s = O.bodies[cid].state
        R = np.array(s.ori.toRotationMatrix())
        inertia = R @ np.diag(np.array(s.inertia)) @ R.T
        want = density * contract.inertia_of_moments(S)
        worst["mass_rel"] = max(worst["mass_rel"], abs(float(s.mass) / (density * V) - 1.0))
        worst["centre_m"] = max(worst["centre_m"], float(np.linalg.norm(np.array(s.pos) - c)))
        worst["inertia_rel"] = max(worst["inertia_rel"], float(np.abs(inertia - want).max() / np.abs(want).max()))
    return worst


def owner_lookup(ball_ids, owner, n_bodies):
    """Array indexed by body id: ball owner (-1 soil, k >= 0 block k), -2 for non-balls."""
    look = np.full(int(n_bodies), -2, int)
    look[np.asarray(ball_ids, int)] = owner
    return look


def make_engines(spec, *, with_facets=True, density_scaling=None, stiffness_cap=None):
    """The engine list: collider, dispatch for spheres/facets/walls, the two laws, Newton.

    Ball-ball contacts: ``Ig2_Sphere_Sphere_ScGeom6D`` + ``Ip2_CohFrictMat_CohFrictMat_CohFrictPhys``
    + ``Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=True,
    useIncrementalForm=True)`` (rolling resistance on every ball contact). Ball-boundary:
    FrictPhys + Cundall-Strack. Functors are only added for the body types present.
    ``density_scaling`` (the DST spec's block, ``srm_contract.DENSITY_SCALING``) adds YADE's
    ``GlobalStiffnessTimeStepper`` with density scaling before Newton when enabled;
    ``stiffness_cap`` (s; the ``stiffness`` time-step rule) adds one without density scaling that
    sets ``O.dt`` to ``timestep_safety`` x the step each body's mass and contacts allow (a clump
    as one body), never above the cap, every ``check_interval_steps`` steps (its memory of the
    previous step starts at the cap).
    """
    num = spec["numerics"]
    bounds = [yade.wrapper.Bo1_Sphere_Aabb(aabbEnlargeFactor=1.0, label="bo1s"),
              yade.wrapper.Bo1_Wall_Aabb()]
    ig2 = [yade.wrapper.Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=1.0, label="ig2ss"),
           yade.wrapper.Ig2_Wall_Sphere_ScGeom()]
    if with_facets:
        bounds.append(yade.wrapper.Bo1_Facet_Aabb())
        ig2.append(yade.wrapper.Ig2_Facet_Sphere_ScGeom6D())
    g = float(num["gravity"])
    ds = density_scaling or {"enabled": False}
    stepper = []
    if ds["enabled"]:
        stepper = [yade.wrapper.GlobalStiffnessTimeStepper(
            active=True, densityScaling=True, targetDt=float(ds["target_timestep_s"]),
            timeStepUpdateInterval=int(ds["update_interval_steps"]),
            timestepSafetyCoefficient=float(num["timestep_safety"]), label="timestepper")]
    elif stiffness_cap is not None:
        stepper = [yade.wrapper.GlobalStiffnessTimeStepper(
            active=True, densityScaling=False, timeStepUpdateInterval=int(num["check_interval_steps"]),
            timestepSafetyCoefficient=float(num["timestep_safety"]), defaultDt=float(stiffness_cap),
            maxDt=float(stiffness_cap), previousDt=float(stiffness_cap), label="timestepper")]
    newton = yade.wrapper.NewtonIntegrator(damping=float(num["damping"]), gravity=(0, 0, -g),
                                           label="newton")
    if ds["enabled"]:
        newton.densityScaling = True  # the constructor keyword raises in 2023.02a
    return [
        yade.wrapper.ForceResetter(),
        yade.wrapper.InsertionSortCollider(bounds, label="collider"),
        yade.wrapper.InteractionLoop(
            ig2,
            [yade.wrapper.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(label="ip2coh"),
             yade.wrapper.Ip2_FrictMat_FrictMat_FrictPhys()],
            [yade.wrapper.Law2_ScGeom6D_CohFrictPhys_CohesionMoment(
                always_use_moment_law=True, useIncrementalForm=True, label="law2coh"),
             yade.wrapper.Law2_ScGeom_FrictPhys_CundallStrack()]),
        *stepper,
        newton,
    ]


# --------------------------------------------------------------------------- bonds and cracks
def make_bonds(bonds, ball_ids, spec, owner=None, block_size_mm=None):
    """Create exactly the listed bonded pairs (``utils.createInteraction``), as CohFrictPhys.

    Each bond gets ``normalAdhesion = normal_cohesion * min(R1, R2)**2`` and ``shearAdhesion =
    shear_cohesion * min(R1, R2)**2`` (N; the law's limits), the cohesions of its block's size
    class (``spec["materials"]["block_bond_classes"]``, :func:`srm_contract.bond_cohesions`,
    given ``owner`` of every ball and ``block_size_mm``) or else of the ``block`` material,
    ``unp = penetrationDepth`` so a bond
    made across a gap starts force-free, and an unlimited bending moment while intact
    (``maxRollPl = -1``). The bond law (``spec["materials"]["bond_law"]``) then sets
    ``cohesionDisablesFriction`` (no Fn tan(phi) in the intact bond's shear strength unless
    ``friction_while_bonded``), PFC's kn and ks of unequal balls (``pair_stiffness = "pfc"``) and,
    with ``moment_strength``, the parallel bond's moment stiffnesses kr = kn Rb^2 / 4 and
    ktw = ks Rb^2 / 2 (Rb = lambda min(R1, R2)). Pairs in different blocks never reach here
    (see :func:`load_variant`).

    Returns
    -------
    list of (id1, id2)
        Body-id pairs of the bonds created, in order.
    """
    m = spec["materials"]["block"]
    law = spec["materials"]["bond_law"]
    bond_block = np.asarray(owner, int)[np.asarray(bonds, int).reshape(-1, 2)[:, 0]] \
        if owner is not None else np.zeros(len(bonds), int)
    sn_all, ss_all = contract.bond_cohesions(bond_block, block_size_mm if owner is not None else None,
                                             spec["materials"])
    young, ratio = float(m["young"]), float(m["poisson"])
    lam = float(law["radius_multiplier"])
    pfc, moments = law["pair_stiffness"] == "pfc", bool(law["moment_strength"])
    out = []
    for (a, b), sn, ss in zip(bonds, sn_all, ss_all):
        ia, ib = int(ball_ids[a]), int(ball_ids[b])
        i = utils.createInteraction(ia, ib)
        ph, ge = i.phys, i.geom
        r1, r2 = O.bodies[ia].shape.radius, O.bodies[ib].shape.radius
        rmin = min(r1, r2)
        ph.cohesionBroken = False
        ph.normalAdhesion = float(sn) * rmin ** 2
        ph.shearAdhesion = float(ss) * rmin ** 2
        ph.unp = ge.penetrationDepth
        ph.maxRollPl = -1.0
        ph.fragile = True
        ph.cohesionDisablesFriction = not law["friction_while_bonded"]
        if pfc:
            ph.kn = float(contract.pair_kn(young, r1, r2, "pfc"))
            ph.ks = ratio * ph.kn
        if moments:
            rb = lam * rmin
            ph.kr = 0.25 * ph.kn * rb * rb
            ph.ktw = 0.5 * ph.ks * rb * rb
        out.append((ia, ib))
    return out


def _set_broken(ph):
    """The state of a bond after it broke: no adhesion, no moment (block-block has no rolling)."""
    ph.cohesionBroken = True
    ph.normalAdhesion = 0.0
    ph.shearAdhesion = 0.0
    ph.maxRollPl = 0.0
    ph.ktw = 0.0
    ph.moment_twist = yade.Vector3(0, 0, 0)


class BondTracker:
    """Follows every intact bond; a vanished interaction is a tensile crack, a bond whose
    ``cohesionBroken`` flag is set is a shear crack. Each bond is reported once.

    With the bond law's ``moment_strength`` the check also applies PFC's parallel-bond criterion
    with its moment terms (:func:`srm_contract.parallel_bond_failures`: sigma = -Fn/A + beta |Mb|
    Rb/I against the tensile strength, tau = |Fs|/A + beta |Mt| Rb/J against the shear strength),
    which YADE 2023.02a's law does not: a bond past it is broken here (tensile or shear by the
    criterion that failed) and counted in ``n_moment``.

    A shear-broken bond that also separates within one check interval reads as tensile;
    the interval (``numerics.crack_interval_steps``) is kept short to make that rare.
    """

    def __init__(self, pairs, owner_of_body, law=None):
        self.pairs = [tuple(map(int, p)) for p in pairs]
        self.owner_of_body = owner_of_body
        self.refs = [O.interactions[a, b] for a, b in self.pairs]
        self.alive = list(range(len(self.pairs)))
        self.n_tensile = 0
        self.n_shear = 0
        self._set_law(law, n_moment=0)

    def _set_law(self, law, n_moment):
        """Per-bond radius and strengths (N) of the moment check, from the intact bonds."""
        self.n_moment = int(n_moment)
        self.beta = float(law["moment_factor"]) if law and law["moment_strength"] else 0.0
        n = len(self.pairs)
        self.rbar, self.t_lim, self.s_lim = np.zeros(n), np.zeros(n), np.zeros(n)
        if not self.beta:
            return
        lam = float(law["radius_multiplier"])
        for k in self.alive:
            a, b = self.pairs[k]
            self.rbar[k] = lam * min(O.bodies[a].shape.radius, O.bodies[b].shape.radius)
            ref = self.refs[k]
            if ref is not None and ref.isReal:
                self.t_lim[k], self.s_lim[k] = ref.phys.normalAdhesion, ref.phys.shearAdhesion

    @classmethod
    def restore(cls, pairs, alive, counts, owner_of_body, law=None, n_moment=0):
        """Rebuild after ``O.load`` from the side-car (pairs still intact, counters)."""
        t = cls.__new__(cls)
        t.pairs = [tuple(map(int, p)) for p in pairs]
        t.owner_of_body = owner_of_body
        t.refs = [None] * len(t.pairs)
        t.alive = list(map(int, alive))
        for k in t.alive:
            a, b = t.pairs[k]
            try:
                t.refs[k] = O.interactions[a, b]
            except IndexError:  # erased between the last check and the save: tensile
                t.refs[k] = None
        t.n_tensile, t.n_shear = int(counts[0]), int(counts[1])
        t._set_law(law, n_moment)
        return t

    def _moment_failures(self, intact):
        """Indices (into ``intact``) failing the parallel-bond criterion, and their kinds."""
        fn, fs, mb, mt = (np.empty(len(intact)) for _ in range(4))
        for j, k in enumerate(intact):
            ref = self.refs[k]
            ph = ref.phys
            fn[j] = ph.normalForce.dot(ref.geom.normal)
            fs[j] = ph.shearForce.norm()
            mb[j] = ph.moment_bending.norm()
            mt[j] = ph.moment_twist.norm()
        idx = np.asarray(intact, int)
        tens, shear = contract.parallel_bond_failures(fn, fs, mb, mt, self.rbar[idx], self.t_lim[idx],
                                                      self.s_lim[idx], self.beta)
        return np.flatnonzero(tens | shear), tens

    def check(self):
        """Return the new cracks as ``[(type, id1, id2, block)]`` and drop them from the set."""
        new, keep = [], []
        for k in self.alive:
            ref = self.refs[k]
            if ref is None or not ref.isReal:
                kind = "tensile"
            elif ref.phys.cohesionBroken:
                kind = "shear"
                _set_broken(ref.phys)
            else:
                keep.append(k)
                continue
            a, b = self.pairs[k]
            new.append((kind, a, b, int(self.owner_of_body[a])))
        if self.beta and keep:
            fail, tens = self._moment_failures(keep)
            for j in fail:
                k = keep[j]
                _set_broken(self.refs[k].phys)
                a, b = self.pairs[k]
                new.append(("tensile" if tens[j] else "shear", a, b, int(self.owner_of_body[a])))
            self.n_moment += len(fail)
            if len(fail):
                gone = set(int(j) for j in fail)
                keep = [k for j, k in enumerate(keep) if j not in gone]
        self.alive = keep
        for kind, *_ in new:
            if kind == "tensile":
                self.n_tensile += 1
            else:
                self.n_shear += 1
        return new

    def state(self):
        """JSON-able state for checkpoints."""
        return {"alive": self.alive, "counts": [self.n_tensile, self.n_shear],
                "moment_breaks": self.n_moment}


def crack_rows(cracks, extra):
    """Rows for ``cracks.csv``: mid-point of the two balls at detection, in mm."""
    rows = []
    for kind, a, b, blk in cracks:
        pa, pb = O.bodies[a].state.pos, O.bodies[b].state.pos
        rows.append(dict(extra, x_mm=500.0 * (pa[0] + pb[0]), y_mm=500.0 * (pa[1] + pb[1]),
                         z_mm=500.0 * (pa[2] + pb[2]), type=kind, block=blk, ball1=a, ball2=b))
    return rows


# --------------------------------------------------------------------------- soil-block pairs
class ContactPatcher:
    """Give ball contacts the stiffness and rolling of Table 3's meaning, pair by pair.

    ``Ip2_CohFrictMat_CohFrictMat_CohFrictPhys`` mixes materials (kn = 2E1R1E2R2/(E1R1+E2R2),
    rolling limit min(etaRoll_i R_i)). Every ``interval`` steps the new contacts are found and
    patched:

    * soil-block (and soil-clump) contacts get E_sb, mu_r,sb: ``kn`` by :func:`srm_contract.pair_kn`
      (``bond_law.pair_stiffness``: PFC's pi E* r_min^2/(R1+R2), or YADE's 2 E R1R2/(R1+R2)),
      ``ks = (ks/kn)_sb kn``, rolling stiffness ``kr = ks Rr^2`` (PFC's rolling resistance,
      Rr = R1R2/(R1+R2); ``"yade"``: alpha_kr ks R1 R2) and ``maxRollPl = mu_r,sb Rr``;
    * with ``pair_stiffness = "pfc"``, block-block contacts that are not intact bonds (between
      blocks, or re-made after a bond broke) get PFC's kn of their block material; bonds already
      carry it (:func:`make_bonds`). Soil-soil contacts keep YADE's kn (radii within 4 %: < 4 %).

    The current normal force is kept when kn changes (``unp = un - kn_old/kn_new (un - unp)``);
    shear force and moment are incremental and kept as they are. A patched contact is
    recognised by its ``kn``.
    """

    def __init__(self, spec, owner_of_body, radius_of_body, block_material="block"):
        mats = spec["materials"]
        sb = mats["soil_block"]
        self.mode = mats["bond_law"]["pair_stiffness"]
        self.E = float(sb["young"])
        self.ratio = float(sb["poisson"])
        self.mu_r = float(sb["rolling"])
        self.alpha_kr = float(sb["alpha_kr"])
        bm = mats[block_material]
        self.E_block, self.ratio_block = float(bm["young"]), float(bm["poisson"])
        self.owner = [int(v) for v in owner_of_body]  # lists index faster than numpy
        self.radius = [float(v) for v in radius_of_body]
        self.n_patched = 0

    def _patch_soil_block(self, i, ph, r1, r2):
        kn = float(contract.pair_kn(self.E, r1, r2, self.mode))
        if abs(ph.kn - kn) <= 1e-9 * kn:
            return 0
        un = i.geom.penetrationDepth
        ph.unp = un - (ph.kn / kn) * (un - ph.unp)
        ph.kn = kn
        ph.ks = self.ratio * kn
        rr = r1 * r2 / (r1 + r2)
        ph.kr = ph.ks * rr * rr if self.mode == "pfc" else self.alpha_kr * ph.ks * r1 * r2
        ph.ktw = 0.0
        ph.maxRollPl = self.mu_r * rr
        return 1

    def _patch_block_block(self, i, ph, r1, r2):
        kn = float(contract.pair_kn(self.E_block, r1, r2, "pfc"))
        if abs(ph.kn - kn) <= 1e-9 * kn or (not ph.cohesionBroken and ph.normalAdhesion > 0):
            return 0
        un = i.geom.penetrationDepth
        ph.unp = un - (ph.kn / kn) * (un - ph.unp)
        ph.kn = kn
        ph.ks = self.ratio_block * kn
        return 1

    def patch_all(self):
        """Scan the interactions and patch the unpatched ones; return how many."""
        own, rad = self.owner, self.radius
        block_block = self.mode == "pfc"
        n = 0
        for i in O.interactions:
            if not i.isReal:
                continue
            a, b = i.id1, i.id2
            oa, ob = own[a], own[b]
            if oa < -1 or ob < -1:
                continue
            soil_a, soil_b = oa == SOIL, ob == SOIL
            if soil_a != soil_b:
                n += self._patch_soil_block(i, i.phys, rad[a], rad[b])
            elif block_block and not soil_a:
                n += self._patch_block_block(i, i.phys, rad[a], rad[b])
        self.n_patched += n
        return n


def soil_block_friction(ip2, mat_ids, spec):
    """Set the soil-block (and soil-clump) friction angle on the Ip2 with a MatchMaker."""
    phi = float(spec["materials"]["soil_block"]["friction_angle"])
    ip2.frictAngle = yade.wrapper.MatchMaker(
        matches=((mat_ids["soil"], mat_ids["block"], phi), (mat_ids["soil"], mat_ids["clump"], phi)),
        algo="min")


# --------------------------------------------------------------------------- outputs
class CsvRecorder:
    """Append rows to a CSV with fixed columns (flushed each row, so a kill loses nothing)."""

    def __init__(self, path, columns, *, keep_rows=None):
        self.path, self.columns = path, list(columns)
        if keep_rows is None or not os.path.isfile(path):
            with open(path, "w", newline="") as fh:
                csv.writer(fh).writerow(self.columns)
            self.n = 0
        else:  # resume: keep the first keep_rows data rows
            with open(path) as fh:
                lines = fh.read().splitlines()
            lines = lines[:1 + int(keep_rows)]
            with open(path, "w") as fh:
                fh.write("\n".join(lines) + "\n")
            self.n = len(lines) - 1
        self.fh = open(path, "a", newline="")
        self.w = csv.DictWriter(self.fh, fieldnames=self.columns, extrasaction="ignore")

    def add(self, row):
        out = {}
        for k in self.columns:
            v = row.get(k, "")
            out[k] = ("%.10g" % v) if isinstance(v, float) else v
        self.w.writerow(out)
        self.fh.flush()
        self.n += 1

    def close(self):
        self.fh.close()


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def write_json(path, data, replace=True):
    """Write JSON atomically (temp file + rename); return the temporary file's path.

    ``replace=False`` leaves the data in ``path + ".tmp"`` for the caller to rename (a pair of
    files replaced together: :func:`save_checkpoint`)."""
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(_jsonable(data), fh, indent=2)
        fh.write("\n")
    if replace:
        os.replace(tmp, path)
    return tmp


def yade_version() -> str | None:
    """The running YADE's version string (``yade.config.version``, e.g. ``2023.02a``), recorded in
    the DST and UCS ``summary.json``; None if this build does not expose it."""
    try:
        import yade.config as ycfg
    except ImportError:
        return None
    return str(getattr(ycfg, "version", None) or getattr(ycfg, "revision", None) or "") or None


def progress(fraction, message):
    """One progress line for the runner (:func:`srm_contract.format_progress`)."""
    print(contract.format_progress(fraction, message))
    sys.stdout.flush()


# --------------------------------------------------------------------------- numerics
def overlap_area(radius, d):
    """Area of the overlap of two circles of equal ``radius`` offset by ``d`` (m^2).

    A = 2 R^2 acos(d / 2R) - (d / 2) sqrt(4 R^2 - d^2); A(0) = pi R^2.
    """
    d = abs(float(d))
    if d >= 2 * radius:
        return 0.0
    return 2 * radius ** 2 * math.acos(d / (2 * radius)) - 0.5 * d * math.sqrt(4 * radius ** 2 - d * d)


def check_divergence(limits, ke=None, extrema=None):
    """Return a reason string if the scene diverged, else ``None``.

    ``limits``: ``ke_max`` (J), ``lo``/``hi`` (3-vectors, m) bounding every ball centre.
    ``ke`` (J) and ``extrema`` (``(lo, hi)`` of the ball bounding box) default to this
    process's scene; an MPI run passes its all-rank values (``srm_mpi.check_divergence``).
    """
    ke = utils.kineticEnergy() if ke is None else ke
    if not math.isfinite(ke):
        return "kinetic energy is not finite (NaN/inf)"
    if ke > limits["ke_max"]:
        return "kinetic energy %.3g J exceeds %.3g J" % (ke, limits["ke_max"])
    lo, hi = utils.aabbExtrema(0.0, True) if extrema is None else extrema
    for k in range(3):
        if not (math.isfinite(lo[k]) and math.isfinite(hi[k])):
            return "ball positions are not finite"
        if lo[k] < limits["lo"][k] or hi[k] > limits["hi"][k]:
            return ("balls left the box (axis %s: %.4g..%.4g m, allowed %.4g..%.4g m)"
                    % ("xyz"[k], lo[k], hi[k], limits["lo"][k], limits["hi"][k]))
    return None


def elastic_energy():
    """Elastic energy stored in every contact (J): sum of Fn^2/2kn + Fs^2/2ks (+ M^2/2kr).

    Computed here because ``O.energy['elastPotential']`` of 2023.02a only holds the
    Cundall-Strack (wall) contacts, not the CohFrict ones.
    """
    e = 0.0
    for i in O.interactions:
        if not i.isReal:
            continue
        p = i.phys
        e += 0.5 * p.normalForce.squaredNorm() / p.kn if p.kn > 0 else 0.0
        e += 0.5 * p.shearForce.squaredNorm() / p.ks if p.ks > 0 else 0.0
        kr = getattr(p, "kr", 0.0)
        if kr > 0:
            e += 0.5 * p.moment_bending.squaredNorm() / kr
    return e


class EnergyBook:
    """Energy bookkeeping: work of the moving boundaries against stored + dissipated energy.

    Boundary work W = sum_k -F_k . v_k dt over the kinematic bodies (integrated every step);
    YADE's tracker (``O.trackEnergy``) supplies kinetic energy, gravity work, friction
    (``shearDissip``), rolling (``bendingDissip``) and local-damping (``nonviscDamp``) terms.
    """

    def __init__(self, bodies):
        self.bodies = list(bodies)
        self.work = 0.0
        O.trackEnergy = True
        for law in O.engines[2].lawDispatcher.functors:
            law.traceEnergy = True

    def step(self):
        """Add this step's boundary work (call right after ``O.step()``)."""
        dt = O.dt
        for b in self.bodies:
            f = O.forces.f(b)
            v = O.bodies[b].state.vel
            self.work -= (f[0] * v[0] + f[1] * v[1] + f[2] * v[2]) * dt

    def balance(self):
        """Dict of the terms (J) and the relative error |W - (stored + dissipated)| / W."""
        e = dict(O.energy.items())
        el = elastic_energy()
        out = {"boundary_work_j": self.work, "gravity_work_j": -e.get("gravWork", 0.0),
               "kinetic_j": e.get("kinetic", 0.0), "elastic_j": el,
               "friction_dissipation_j": e.get("shearDissip", 0.0) + e.get("plastDissip", 0.0),
               "rolling_dissipation_j": e.get("bendingDissip", 0.0) + e.get("twistDissip", 0.0),
               "damping_dissipation_j": e.get("nonviscDamp", 0.0)}
        win = out["boundary_work_j"] + out["gravity_work_j"]
        used = (out["kinetic_j"] + el + out["friction_dissipation_j"] + out["rolling_dissipation_j"]
                + out["damping_dissipation_j"])
        out["input_j"], out["stored_plus_dissipated_j"] = win, used
        out["relative_error"] = abs(win - used) / abs(win) if win else float("nan")
        return out


# --------------------------------------------------------------------------- checkpoints
#: one rank's part of a checkpoint written under MPI (:func:`write_replay_part`): new names at
#: every checkpoint (the run's step, the rank), so that checkpoint.json never names a newer one
REPLAY_PART = "checkpoint_replay_%09d_r%03d.pkl"
CHECKPOINT_TAG = "srm_checkpoint"  # O.tags key of the checkpoint id (save_checkpoint)


def _remove_replays(run_dir, keep=()):
    """Remove every replay part (and a part's temporary file) not in ``keep``."""
    for name in os.listdir(run_dir):
        if name.startswith("checkpoint_replay_") and (name.endswith(".pkl") or name.endswith(".pkl.tmp")) \
                and name not in keep:
            os.remove(os.path.join(run_dir, name))


def save_checkpoint(run_dir, state, sim_iter=None, sim_time=None):
    """``O.save`` the scene and write the JSON side-car (Python state); return the scene path.

    ``sim_iter``, ``sim_time``: the run's step and time for the side-car (default YADE's
    ``O.iter``, ``O.time``; they differ after a resume from a replay)."""
    scene = os.path.join(run_dir, "checkpoint.yade.gz")
    tmp = os.path.join(run_dir, "checkpoint.tmp.yade.gz")
    side = os.path.join(run_dir, "checkpoint.json")
    token = "%d-%s" % (O.iter, uuid.uuid4().hex)  # the pair's id: in the scene's tags and the side-car
    O.tags[CHECKPOINT_TAG] = token
    O.save(tmp)
    state = dict(state, scene="checkpoint.yade.gz", iter=int(O.iter if sim_iter is None else sim_iter),
                 time=float(O.time if sim_time is None else sim_time), scene_token=token,
                 saved_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
    # both written in full before either replaces the last pair: a kill while writing leaves the
    # last checkpoint whole, a kill between the two renames is finished by load_checkpoint
    pending = write_json(side, state, replace=False)
    os.replace(tmp, scene)
    os.replace(pending, side)
    _remove_replays(run_dir)  # replays (MPI) of an older checkpoint
    return scene


def scene_token():
    """The checkpoint id :func:`save_checkpoint` put in this scene's tags (None: none)."""
    return O.tags[CHECKPOINT_TAG] if CHECKPOINT_TAG in O.tags.keys() else None


def scene_replay(n_bodies, owns=None):
    """The dynamic state this process holds, for :func:`write_replay_part` / :func:`apply_replay`.

    Parameters
    ----------
    n_bodies : int
        Bodies with ids below this are the serial scene's (under MPI, the subdomain bodies
        come after them and are not saved).
    owns : callable(body) -> bool, optional
        Which bodies this process owns (under MPI: ``body.subdomain == rank``); None: all.

    Returns
    -------
    dict
        ``bodies``: ``[(id, state.dict())]`` of the owned bodies; ``interactions``: ``[(id1,
        id2, geom.dict(), phys.dict(), age in steps)]`` of the real interactions with an owned
        body (an interaction between two subdomains can come from both).
    """
    bodies, inters = [], []
    for b in O.bodies:
        if b is None or b.id >= n_bodies or (owns is not None and not owns(b)):
            continue
        bodies.append((b.id, b.state.dict()))
    for i in O.interactions:
        if not i.isReal or i.id1 >= n_bodies or i.id2 >= n_bodies:
            continue
        if owns is not None and not any(O.bodies[k] is not None and owns(O.bodies[k]) for k in (i.id1, i.id2)):
            continue
        inters.append((i.id1, i.id2, i.geom.dict(), i.phys.dict(), int(O.iter - i.iterMadeReal)))
    return {"bodies": bodies, "interactions": inters}


def write_replay_part(run_dir, part, sim_iter, rank):
    """Write one rank's :func:`scene_replay` as ``checkpoint_replay_<step>_r<rank>.pkl``
    (temporary file + rename); return its name. Each rank writes its own part: no gather of
    the scene through rank 0 (mpi4py's pickled messages stop at 2 GiB)."""
    import pickle

    name = REPLAY_PART % (int(sim_iter), int(rank))
    path = os.path.join(run_dir, name)
    tmp = path + ".tmp"
    with open(tmp, "wb") as fh:
        pickle.dump(dict(part, dt=float(O.dt)), fh, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)
    return name


def write_replay_index(run_dir, names, state, sim_iter, sim_time):
    """After every rank wrote its part: ``checkpoint.json`` (``state``, ``replay`` = the parts'
    names), atomically, then the older parts are removed; return the side-car's path.

    ``checkpoint.yade.gz`` stays the scene of the start (written before the MPI split):
    :func:`apply_replay` puts every body and interaction of the parts back into it. A run
    killed at any point leaves a checkpoint.json whose parts all exist.
    """
    side = dict(state, scene="checkpoint.yade.gz", replay=list(names), iter=int(sim_iter),
                time=float(sim_time), scene_token=scene_token(),  # the start scene's
                saved_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
    path = os.path.join(run_dir, "checkpoint.json")
    write_json(path, side)
    _remove_replays(run_dir, keep=set(names))
    return path


def read_replay(run_dir, names):
    """The merged parts of a replay checkpoint (:func:`write_replay_part`): ``bodies``,
    ``interactions`` (an interaction between two subdomains, saved by both, once) and ``dt``."""
    import pickle

    bodies, inters, seen, dt = {}, [], set(), None
    for name in names:
        path = os.path.join(run_dir, name)
        if not os.path.isfile(path):
            raise SpecError("checkpoint.json names %s, which is missing: the checkpoint is incomplete; "
                            "resume from an earlier copy of the run directory or start afresh" % path)
        with open(path, "rb") as fh:
            part = pickle.load(fh)
        dt = part["dt"]
        for bid, st in part["bodies"]:
            bodies.setdefault(int(bid), st)
        for id1, id2, g, ph, age in part["interactions"]:
            key = (min(id1, id2), max(id1, id2))
            if key not in seen:
                seen.add(key)
                inters.append((int(id1), int(id2), g, ph, int(age)))
    return {"bodies": sorted(bodies.items()), "interactions": inters, "dt": dt}


def _restore_interaction(id1, id2, g, ph, age):
    i = utils.createInteraction(id1, id2)
    i.geom.updateAttrs(g)
    i.phys.updateAttrs(ph)
    # not "fresh": YADE's cohesive law zeroes the shear force of an interaction made real at
    # the current step (measured: every restored shear force was lost at the first step)
    i.iterMadeReal = int(O.iter) - max(1, int(age))


def apply_replay(data):
    """Put a replay (:func:`read_replay`) into the loaded start scene.

    Every saved body gets its state back (position, orientation, velocities, reference
    state); the interactions are rebuilt from the saved list only (``utils.createInteraction``
    at the saved positions, then the saved geometry and physics: forces, moments, bond
    strengths, broken flags) and their age, so a bond broken before the save stays broken
    and a contact keeps its shear history. ``O.iter`` and ``O.time`` cannot be set in YADE:
    the caller keeps the offsets (checkpoint.json has the run's step and time).
    """
    for bid, st in data["bodies"]:
        O.bodies[bid].state.updateAttrs(st)
    O.interactions.clear()
    for rec in data["interactions"]:
        _restore_interaction(*rec)
    O.dt = data["dt"]


def restore_split_interactions(data, is_local):
    """After an MPI split: put back the replay's interactions the split dropped (a local body
    with a body of another subdomain that this rank still holds); return how many.

    ``is_local(body) -> bool``. The collider would make them again, but fresh: without their
    shear force and moments.
    """
    n = 0
    for rec in data["interactions"]:
        b1, b2 = O.bodies[rec[0]], O.bodies[rec[1]]
        if b1 is None or b2 is None or not (is_local(b1) or is_local(b2)):
            continue
        try:
            if O.interactions[rec[0], rec[1]].isReal:
                continue  # kept by the split
            O.interactions.erase(rec[0], rec[1])  # only the collider's potential pair
        except IndexError:
            pass
        _restore_interaction(*rec)
        n += 1
    return n


def load_checkpoint(run_dir):
    """``O.load`` the last checkpoint; return its side-car dict.

    Raises
    ------
    SpecError
        No checkpoint in the run directory.
    """
    side = os.path.join(run_dir, "checkpoint.json")
    if not os.path.isfile(side):
        raise SpecError("no checkpoint.json in %s: the run never reached its first checkpoint; "
                        "start it afresh" % os.path.abspath(run_dir))
    with open(side) as fh:
        state = json.load(fh)
    O.load(os.path.join(run_dir, state["scene"]))
    have = scene_token()
    pending = side + ".tmp"
    if os.path.isfile(pending):  # a save killed before its side-car's rename: finish it if whole
        try:
            with open(pending) as fh:
                nxt = json.load(fh)
        except ValueError:
            nxt = None
        if nxt is not None and have is not None and nxt.get("scene_token") == have:
            os.replace(pending, side)
            state = nxt
        else:
            os.remove(pending)
    want = state.get("scene_token")
    if want is not None and have != want:
        raise SpecError("checkpoint.yade.gz (%s) and checkpoint.json (%s) are not a pair: the scene "
                        "is not the one the side-car was written with; start the run afresh (delete "
                        "checkpoint.*)" % (have, want))
    return state


# --------------------------------------------------------------------------- serial world (MPI hook)
def mpi_world_size():
    """Number of MPI processes this YADE was started in (1 without ``mpiexec``)."""
    for key in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"):
        if os.environ.get(key):
            return int(os.environ[key])
    return 1


class SerialWorld:
    """Whole-scene measurements and collectives of one process (``run_dst.py``'s ``WORLD``).

    The YADE calls the serial script always made; ``srm_mpi.Parallel`` (copied into a run
    directory only for ``--mpi`` runs) overrides each of them for ``yade.mpy`` subdomains.
    """

    active = False
    rank = 0
    size = 1
    is_root = True

    def comm_time(self):
        return 0.0

    def allsum(self, value):
        return value

    def bcast(self, value):
        return value

    def gather(self, items):
        return list(items)

    def owns(self, body_id):
        return True

    def force(self, body_id, axis):
        """Total force on a boundary body along ``axis`` (N)."""
        return O.forces.f(body_id)[axis]

    def sum_forces(self, ids, direction):
        return utils.sumForces(ids, direction)

    def kn_sum(self, body_id):
        """Sum of ``phys.kn`` over the real contacts of a boundary body."""
        kn = 0.0
        for i in O.interactions.withBody(body_id):
            if i.isReal:
                kn += i.phys.kn
        return kn

    def unbalanced_force(self):
        return utils.unbalancedForce()

    def kinetic_energy(self):
        return utils.kineticEnergy()

    def coordination(self):
        return utils.avgNumInteractions()

    def aabb_extrema(self):
        return utils.aabbExtrema(0.0, True)

    def abort(self, code):
        sys.stdout.flush()
        os._exit(code)
