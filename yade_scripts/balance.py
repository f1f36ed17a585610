"""YADE balancing of an S-RM assembly: blocks as rigid clumps, soil balls free.

Run by ``srmyade build`` in a work directory holding this script, ``balance_spec.json`` and
``sample.npz`` (the balls sent: the front-end may leave out block balls buried inside their
block, which never touch anything in a rigid clump; then ``block_mass_scale`` gives each clump
its whole block's mass, the inertia scaled alike): ``yade -n -j2 -x balance.py``. Writes
``balanced.npz`` (``ball_pos`` of every ball sent, after relaxation, same order as
``sample.npz``) and ``summary.json``. YADE side: stdlib, numpy and yade only.

Scene: a closed cylinder (facet side wall, floor and lid walls), FrictMat with ``young`` no
softer than the stiffest DST contact (the front-end passes YADE's young for the largest E* of
Tables 3-4), no gravity, local damping; the time step by ``timestep_rule`` (:func:`timestep_rule`).
The front-end has already relaxed the overlaps
geometrically; this run checks that the sample rests under the test stiffness. It stops when the
largest overlap (``penetrationDepth`` / smaller radius, over every interaction; the ball radius
for walls and facets) is at most ``max_overlap`` AND either the unbalanced force is below the
target (nan: no contacts) or no ball moved more than ``rest_displacement`` x the smallest radius
over the last ``check_every`` steps; or at the iteration limit. Progress lines:
``SRMYADE_PROGRESS <fraction> <message>``.

Modes (``mode`` in ``balance_spec.json``, the sample's ``soil.protocol``; docs/pack.md):

* ``check`` -- the above (protocol ``relaxed``: the geometric relaxation already removed the
  overlaps);
* ``paper`` -- the paper's balancing of an overlapping assembly (protocol ``paper``): the same
  cycling, at rest on the unbalanced force or the displacement alone, whatever overlap is left
  (the soil material gets ``young_soil``, the DST's soil stiffness);
* ``grow`` -- compaction (protocol ``compacted``): the soil starts shrunk (``sample.npz`` holds
  ``ball_radius_final``), soil and blocks frictionless; every ``check_every`` steps the soil radii
  grow by ``grow_rate`` (4x while the stress is below a tenth of the limit) while the mean
  stress of the packing is below ``grow_stress_limit`` (otherwise growth waits;
  ``grow_patience`` checks without growth = jammed; ``grow_max_iter`` steps at most); at full
  size it waits (frictionless) for the stress to fall below the limit, then the
  friction is restored and the ``check`` rest rule follows.

Checkpoints (a paper-box compaction runs for hours): every ``checkpoint_minutes`` of wall time,
at a check, ``balance_checkpoint.npz`` gets the state of every body (position, orientation,
velocities; the soil radii), the loop's state, the run's step and wall time and
:func:`srm_contract.balance_digest` of the spec and ``sample.npz``. ``yade -x balance.py --resume``
rebuilds the scene from ``sample.npz``, puts that state back and goes on (a digest that does not
match is refused). The contacts are saved too (body ids, the stiffnesses taken at first contact,
friction coefficient, shear force) and rebuilt with that physics at the restored positions, so
neither the compaction's stiffnesses nor the frictional shear history restart. After
``wall_minutes`` of this leg's wall time the run checkpoints and
exits with ``srm_contract.EXIT_STOPPED`` (a cluster's wall-time limit; run it again with ``--resume``).

Every mode reports the mean stress of the packing (Love-Weber over the ball-ball contacts,
compression positive, over the box volume), the lid pressure and the coordination number.
"""
import json
import math
import os
import resource
import sys
import time

import numpy as np
from yade import O, geom, utils
from yade.minieigenHP import Quaternion
from yade.wrapper import (
    Bo1_Facet_Aabb,
    Bo1_Sphere_Aabb,
    Bo1_Wall_Aabb,
    ForceResetter,
    FrictMat,
    GlobalStiffnessTimeStepper,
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

    Returns the YADE body id of every ball (``sample.npz`` order), the smallest radius, the
    final soil radii (``grow`` mode; else None) and the lid's body id.
    """
    D, H = float(spec["box_diameter"]), float(spec["box_height"])
    young, friction = float(spec["young"]), float(spec["friction"])
    mode = spec["mode"]
    if mode == "grow":
        friction = 0.0  # frictionless compaction; restored by restore_friction()
    segments = int(spec["wall_segments"])
    z = np.load(spec["sample"])
    pos = np.asarray(z["ball_pos"], float)
    rad = np.asarray(z["ball_radius"], float)
    owner = np.asarray(z["ball_owner"], int)
    r_final = np.asarray(z["ball_radius_final"], float) if mode == "grow" else None
    young_soil = float(spec["young_soil"])
    soil_mat = O.materials.append(FrictMat(young=young_soil, poisson=0.5, density=float(spec["density_soil"]),
                                           frictionAngle=math.atan(friction), label="soil"))
    block_mat = O.materials.append(FrictMat(young=young, poisson=0.5, density=float(spec["density_block"]),
                                            frictionAngle=math.atan(friction), label="block"))
    wall_mat = O.materials.append(FrictMat(young=float(spec["wall_young"]), poisson=0.5, density=1000,
                                           frictionAngle=0.0, label="wall"))
    # buried block balls may be left out by the front-end (srmyade.pack.shell): the clump of the
    # balls sent gets its whole block's mass and inertia back (block_mass_scale, per owner)
    mass_scale = np.asarray(z["block_mass_scale"], float) if "block_mass_scale" in z.files else None
    ids = np.zeros(len(rad), int)
    for k, members in contract.block_members(owner):
        spheres = [utils.sphere(tuple(pos[i]), float(rad[i]), material=block_mat) for i in members]
        cid, mids = O.bodies.appendClumped(spheres)
        ids[members] = mids
        if mass_scale is not None and mass_scale[k] != 1.0:
            st = O.bodies[cid].state
            st.mass = st.mass * float(mass_scale[k])
            st.inertia = st.inertia * float(mass_scale[k])
    for i in np.flatnonzero(owner < 0):
        ids[i] = O.bodies.append(utils.sphere(tuple(pos[i]), float(rad[i]), material=soil_mat))
    R_facets = 0.5 * D / math.cos(math.pi / segments)  # facet mid-lines on the box radius
    O.bodies.append(geom.facetCylinder(center=(0, 0, 0.5 * H), radius=R_facets, height=H,
                                       segmentsNumber=segments, wallMask=4, material=wall_mat))
    O.bodies.append(utils.wall(0.0, axis=2, sense=1, material=wall_mat))
    lid = O.bodies.append(utils.wall(H, axis=2, sense=-1, material=wall_mat))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb(), Bo1_Wall_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                        [Ip2_FrictMat_FrictMat_FrictPhys()],
                        [Law2_ScGeom_FrictPhys_CundallStrack()]),
        NewtonIntegrator(damping=float(spec["damping"]), gravity=(0, 0, 0)),
    ]
    safety = float(spec["timestep_safety"])
    if timestep_rule(spec) == "stiffness":
        soil = owner < 0
        r_soil = float(rad[soil].min()) if soil.any() else float(rad.min())
        # no larger than a soil ball's P-wave step against the stiffest material: the step of a
        # ball that has no contact yet (the stepper's own estimate needs contacts)
        cap = safety * r_soil * math.sqrt(float(spec["density_soil"]) / max(young, young_soil))
        O.engines = O.engines[:-1] + [GlobalStiffnessTimeStepper(
            timestepSafetyCoefficient=safety, timeStepUpdateInterval=max(1, int(spec["check_every"]) // 10),
            defaultDt=cap, maxDt=cap, label="stepper"), O.engines[-1]]
        O.dt = cap
    else:
        O.dt = safety * utils.PWaveTimeStep()
    return ids, float(rad.min()), r_final, lid


def timestep_rule(spec):
    """``pwave``: ``timestep_safety`` x YADE's PWaveTimeStep over every
    sphere, the clump members' included; ``stiffness``: YADE's GlobalStiffnessTimeStepper
    (``timestep_safety`` x the step each body's mass and contact stiffnesses allow; a clump moves
    as one body of its whole mass, so its small member balls no longer set the step), capped at a
    contact-free soil ball's P-wave step."""
    rule = spec["timestep_rule"]
    if rule not in ("pwave", "stiffness"):
        raise contract.SpecError("balance_spec.json timestep_rule = %r: must be pwave or stiffness "
                                 "(sample.balance_timestep)" % (rule,))
    return rule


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


def packing_state(volume, lid, area):
    """Mean stress (Pa, compression positive; Love-Weber sum f x l over ball-ball contacts / V),
    lid pressure (Pa) and coordination number (ball-ball contacts x 2 / balls)."""
    sig = np.zeros((3, 3))
    n_c = 0
    balls = set()
    for it in O.interactions:
        if not it.isReal:
            continue
        b1, b2 = O.bodies[it.id1], O.bodies[it.id2]
        if not (hasattr(b1.shape, "radius") and hasattr(b2.shape, "radius")):
            continue
        f = it.phys.normalForce + it.phys.shearForce  # force on body 2
        branch = b2.state.pos - b1.state.pos
        sig += np.outer([f[0], f[1], f[2]], [branch[0], branch[1], branch[2]])
        n_c += 1
        balls.update((it.id1, it.id2))
    p = float(np.trace(sig)) / (3.0 * volume)  # f (on 2) . (x2 - x1) > 0 for repulsion
    lid_p = abs(float(O.forces.f(lid)[2])) / area
    return {"mean_stress_pa": p, "lid_pressure_pa": lid_p,
            "coordination": 2.0 * n_c / max(len(balls), 1), "n_ball_contacts": n_c}


def positions(ids):
    return np.array([list(O.bodies[int(i)].state.pos) for i in ids]).reshape(-1, 3)


# ---------------------------------------------------------------- checkpoints
CHECKPOINT = "balance_checkpoint.npz"
#: this leg of the run: steps and wall seconds of the legs before it (a resume), its start, the
#: last checkpoint's wall time, how many checkpoints it wrote
LEG = {"iter0": 0, "wall0_s": 0.0, "t0": time.time(), "saved_at": time.time(), "saves": 0, "resumed": 0,
       "contacts_not_rebuilt": 0}


def run_iter():
    """The run's step: YADE's ``O.iter`` (which restarts at 0 in a resumed scene) plus the
    steps of the legs before."""
    return int(O.iter) + LEG["iter0"]


def run_wall_s():
    return LEG["wall0_s"] + time.time() - LEG["t0"]


def _dynamic_state(bodies):
    pos = np.array([tuple(b.state.pos) for b in bodies], float).reshape(-1, 3)
    vel = np.array([tuple(b.state.vel) for b in bodies], float).reshape(-1, 3)
    ang = np.array([tuple(b.state.angVel) for b in bodies], float).reshape(-1, 3)
    # a clump (aspherical) is integrated on its angular momentum, not on angVel
    mom = np.array([tuple(b.state.angMom) for b in bodies], float).reshape(-1, 3)
    aa = [b.state.ori.toAxisAngle() for b in bodies]
    axis = np.array([tuple(a[0]) for a in aa], float).reshape(-1, 3)
    angle = np.array([float(a[1]) for a in aa], float)
    return {"pos": pos, "vel": vel, "angvel": ang, "angmom": mom, "axis": axis, "angle": angle}


def _put_state(bodies, z, prefix):
    # each array read once: z[name] of an npz decompresses the whole array again at every access
    pos, vel, ang, mom, axis, angle = (np.asarray(z[prefix + k]) for k in
                                       ("pos", "vel", "angvel", "angmom", "axis", "angle"))
    for k, b in enumerate(bodies):
        b.state.pos = tuple(pos[k])
        b.state.vel = tuple(vel[k])
        b.state.angVel = tuple(ang[k])
        b.state.angMom = tuple(mom[k])
        b.state.ori = Quaternion(tuple(axis[k]), float(angle[k]))


def _contacts():
    """The touching contacts: body ids, stiffnesses (taken at first contact), friction
    coefficient and shear force (the frictional history)."""
    ids, phys = [], []
    for it in O.interactions:
        if not it.isReal or it.geom.penetrationDepth <= 0:
            continue
        ph = it.phys
        f = ph.shearForce
        ids.append((it.id1, it.id2))
        phys.append((ph.kn, ph.ks, ph.tangensOfFrictionAngle, f[0], f[1], f[2]))
    return {"contact_ids": np.array(ids, int).reshape(-1, 2), "contact_phys": np.array(phys, float).reshape(-1, 6)}


def _put_contacts(ids, phys):
    """Rebuild the saved interactions at the restored positions with their saved physics, so
    that neither the stiffness nor the shear history restarts (as the DST replay does); return
    how many YADE would not rebuild (a facet contact its functor no longer sees: the collider
    makes it afresh)."""
    lost = 0
    for (a, b), (kn, ks, tan, fx, fy, fz) in zip(ids, phys):
        try:
            it = utils.createInteraction(int(a), int(b))
        except RuntimeError:
            lost += 1
            continue
        it.phys.kn, it.phys.ks, it.phys.tangensOfFrictionAngle = float(kn), float(ks), float(tan)
        it.phys.shearForce = (float(fx), float(fy), float(fz))
        it.iterMadeReal = int(O.iter) - 1  # not made at this step
    return lost


def save_checkpoint(spec, ids, phase, loop, done):
    """Write ``balance_checkpoint.npz`` (temporary file + rename: a kill leaves the last one
    whole). ``phase``: ``grow`` or ``relax``; ``loop``: that loop's state; ``done``: the summary
    terms of the phases already finished."""
    balls = [O.bodies[int(i)] for i in ids]
    clumps = [b for b in O.bodies if b is not None and b.isClump]
    arrays = {"ball_" + k: v for k, v in _dynamic_state(balls).items()}
    arrays.update({"clump_" + k: v for k, v in _dynamic_state(clumps).items()})
    arrays["clump_id"] = np.array([b.id for b in clumps], int)
    arrays["ball_radius"] = np.array([b.shape.radius for b in balls], float)
    arrays.update(_contacts())
    LEG["saves"] += 1
    state = {"phase": phase, "loop": loop, "done": done, "iter": run_iter(), "wall_s": run_wall_s(),
             "dt": float(O.dt), "digest": spec["_digest"], "resumed": LEG["resumed"],
             "checkpoints": LEG["saves"], "saved_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    arrays["state_json"] = np.array(json.dumps(state))
    np.savez("balance_checkpoint.tmp.npz", **arrays)
    os.replace("balance_checkpoint.tmp.npz", CHECKPOINT)
    LEG["saved_at"] = time.time()


def load_checkpoint(spec, ids, soil_density):
    """Put the state of ``balance_checkpoint.npz`` into the freshly built scene; return its
    JSON state (phase, loop, done, ...). SpecError when it is missing or another run's."""
    if not os.path.isfile(CHECKPOINT):
        raise contract.SpecError("--resume: no %s in %s; run without --resume to start afresh"
                                 % (CHECKPOINT, os.getcwd()))
    with np.load(CHECKPOINT) as z:
        state = json.loads(str(z["state_json"]))
        if state["digest"] != spec["_digest"]:
            raise contract.SpecError("--resume: %s was written for another balance_spec.json or sample.npz "
                                     "(digest differs); delete it to start afresh" % CHECKPOINT)
        balls = [O.bodies[int(i)] for i in ids]
        clumps = [O.bodies[int(i)] for i in z["clump_id"]]
        if len(z["ball_pos"]) != len(balls) or not all(b is not None and b.isClump for b in clumps):
            raise contract.SpecError("--resume: %s does not fit the scene built from sample.npz; delete it "
                                     "to start afresh" % CHECKPOINT)
        _put_state(clumps, z, "clump_")
        _put_state(balls, z, "ball_")
        r = z["ball_radius"]
        for k, b in enumerate(balls):
            if b.clumpId < 0 and r[k] != b.shape.radius:  # soil grown by the compaction
                _set_radius(b, float(r[k]), soil_density)
        lost = _put_contacts(z["contact_ids"], z["contact_phys"])
        n_contacts = len(z["contact_ids"])
    O.dt = float(state["dt"])
    for e in O.engines:  # the stepper's own memory: its 1.05x growth limit starts from the saved step
        if isinstance(e, GlobalStiffnessTimeStepper):
            e.previousDt = float(state["dt"])
    LEG.update(iter0=int(state["iter"]), wall0_s=float(state["wall_s"]), resumed=int(state["resumed"]) + 1,
               saves=int(state["checkpoints"]))
    LEG["contacts_not_rebuilt"] += lost
    progress(0.0, "resumed from %s at step %d (%s phase, %.0f s of wall time before; %d of %d contacts rebuilt)"
             % (CHECKPOINT, LEG["iter0"], state["phase"], LEG["wall0_s"], n_contacts - lost, n_contacts))
    return state


def stop_stopped(summary):
    """Write the summary of a run stopped at its wall budget and exit with EXIT_STOPPED."""
    with open("summary.json", "w") as fh:
        json.dump(dict(summary, status="stopped", iterations_run=run_iter(), wall_time_s=run_wall_s(),
                       checkpoint=CHECKPOINT), fh, indent=2)
    progress(1.0, "stopped at the wall budget after step %d; run again with --resume" % run_iter())
    sys.exit(contract.EXIT_STOPPED)


def maybe_checkpoint(spec, ids, phase, loop, done):
    """At a check: checkpoint every ``checkpoint_minutes``; at ``wall_minutes`` checkpoint and stop."""
    every, budget = spec["checkpoint_minutes"], spec["wall_minutes"]
    leg_min = (time.time() - LEG["t0"]) / 60.0
    if budget is not None and leg_min >= float(budget):
        save_checkpoint(spec, ids, phase, loop, done)
        stop_stopped({"phase": phase})
    if every is not None and (time.time() - LEG["saved_at"]) / 60.0 >= float(every):
        save_checkpoint(spec, ids, phase, loop, done)


def progress(fraction, message):
    print(contract.format_progress(fraction, message))
    sys.stdout.flush()


# ---------------------------------------------------------------- run
def relax(spec, ids, r_min, *, require_overlap=True, resume=None, done=None):
    """Step until at rest (see the module docstring) or ``max_iter``; return the summary terms.

    ``require_overlap=False`` (``paper`` mode): at rest on the forces or displacements alone.
    ``resume``: the loop state of a checkpoint taken in this phase; ``done``: the summary terms
    of the phases before (kept in every checkpoint)."""
    chunk = int(spec["check_every"])
    tol, target_unb = float(spec["max_overlap"]), float(spec["unbalanced_force"])
    if not require_overlap:
        tol = float("inf")
    rest_disp = float(spec["rest_displacement"]) * r_min
    if resume is None:
        status, unb, moved = "max_iter", float("nan"), float("nan")
        O.step()  # build the interactions of the start state
        ov0 = max_overlap()
        ov = ov0
        start = run_iter()
        progress(0.0, "balancing %d balls, max overlap %.4f" % (len(ids), ov0))
    else:
        status, unb, moved, ov0, ov, start = (resume[k] for k in ("status", "unb", "moved", "ov0", "ov", "start"))
    p_prev = positions(ids)
    max_iter = start + int(spec["max_iter"])
    while run_iter() < max_iter:
        O.run(min(chunk, max_iter - run_iter()), True)
        unb = utils.unbalancedForce()
        ov = max_overlap()
        p_now = positions(ids)
        moved = float(np.max(np.linalg.norm(p_now - p_prev, axis=1))) if len(p_now) else 0.0
        p_prev = p_now
        progress((run_iter() - start) / float(max_iter - start), "iter %d unbalanced %.3g max overlap %.4f max "
                 "move %.3g m" % (run_iter(), unb, ov, moved))
        # at rest: overlaps within the tolerance and either the forces balance (the unbalanced
        # force is nan with no contact) or nothing moves any more (a loose, unconfined packing
        # whose few touching contacts keep the unbalanced-force ratio near 1)
        if ov <= tol and (unb != unb or unb < target_unb or moved <= rest_disp):
            status = "converged"
            break
        maybe_checkpoint(spec, ids, "relax", {"status": status, "unb": unb, "moved": moved, "ov0": ov0,
                                              "ov": ov, "start": start}, done or {})
    return {"status": status, "iterations": int(run_iter() - start), "unbalanced_force": unb,
            "max_overlap_start": ov0, "max_overlap": ov,
            "max_overlap_target": float(spec["max_overlap"]) if require_overlap else None,
            "max_move_last_check_m": moved, "rest_displacement_m": rest_disp}


def _set_radius(b, r, density):
    b.shape.radius = r
    m = density * 4.0 / 3.0 * math.pi * r ** 3
    b.state.mass = m
    i = 0.4 * m * r * r
    b.state.inertia = (i, i, i)


def grow(spec, ids, owner, r_final, volume, lid, area, resume=None):
    """Grow the soil radii to ``r_final`` under the mean-stress limit (``grow`` mode).

    Returns the summary terms: ``alpha_start`` / ``alpha_reached`` (soil radius / final),
    ``jammed``, ``growth_checks``, ``iterations``, the mean stress at the end, the history.
    ``resume``: the loop state of a checkpoint taken in this phase."""
    soil = [int(i) for i, o in zip(ids, owner) if o < 0]
    r_fin = {int(i): float(r) for i, r, o in zip(ids, r_final, owner) if o < 0}
    rho = float(spec["density_soil"])
    chunk, rate = int(spec["check_every"]), float(spec["grow_rate"])
    p_lim, patience = float(spec["grow_stress_limit"]), int(spec["grow_patience"])
    max_iter = int(spec["grow_max_iter"])
    if resume is None:
        alpha0 = float(np.median([O.bodies[i].shape.radius / r_fin[i] for i in soil])) if soil else 1.0
        alpha, waited, checks, history = alpha0, 0, 0, []
        alpha_below = alpha0  # the largest size at which the packing was seen below the limit
        O.step()
    else:
        alpha0, alpha, alpha_below, waited, checks, history = (
            resume[k] for k in ("alpha0", "alpha", "alpha_below", "waited", "checks", "history"))
    while run_iter() < max_iter:
        O.run(chunk, True)
        st = packing_state(volume, lid, area)
        checks += 1
        below = st["mean_stress_pa"] < p_lim
        if below:
            alpha_below = alpha
        if below and alpha >= 1.0 - 1e-12:
            break  # full size and at rest under the limit
        if below:
            # far below the limit the packing is loose: grow faster
            fast = 4.0 if st["mean_stress_pa"] < 0.1 * p_lim else 1.0
            m = min(1.0 + fast * rate, 1.0 / alpha)
            alpha = alpha * m
            if alpha >= 1.0 - 1e-12:  # alpha * (1 / alpha) can round to 1 - 1e-16: full size
                alpha = 1.0
            for i in soil:
                _set_radius(O.bodies[i], r_fin[i] if alpha >= 1.0 else
                            min(O.bodies[i].shape.radius * m, r_fin[i]), rho)
            waited = 0
            if checks % 10 == 0 and timestep_rule(spec) == "pwave":  # the stepper engine updates itself
                O.dt = float(spec["timestep_safety"]) * utils.PWaveTimeStep()
        else:
            waited += 1
            if waited >= patience:
                break
        if checks % 5 == 0:
            history.append([run_iter(), alpha, st["mean_stress_pa"]])
            progress(min(alpha, 1.0), "compaction: soil at %.4f of its size, mean stress %.3g kPa"
                     % (alpha, 1e-3 * st["mean_stress_pa"]))
        maybe_checkpoint(spec, ids, "grow", {"alpha0": alpha0, "alpha": alpha, "alpha_below": alpha_below,
                                             "waited": waited, "checks": checks, "history": history}, {})
    st = packing_state(volume, lid, area)
    done = alpha >= 1.0 - 1e-12 and alpha_below >= 1.0 - 1e-12
    reason = "full size" if done else ("jammed" if waited >= patience else "grow_max_iter")
    return {"alpha_start": alpha0, "alpha_reached": alpha, "alpha_below_limit": alpha_below,
            "jammed": not done, "grow_reason": reason,
            "growth_checks": checks, "grow_iterations": run_iter(),
            "grow_end_mean_stress_pa": st["mean_stress_pa"], "grow_history": history}


def restore_friction(friction):
    """Give the soil and block materials and every existing contact the friction back."""
    tan = float(friction)
    for m in O.materials:
        if m.label in ("soil", "block"):
            m.frictionAngle = math.atan(friction)
    for it in O.interactions:
        if it.isReal and hasattr(it.phys, "tangensOfFrictionAngle"):
            b1, b2 = O.bodies[it.id1], O.bodies[it.id2]
            if b1.material.label != "wall" and b2.material.label != "wall":
                it.phys.tangensOfFrictionAngle = tan


def main():
    with open("balance_spec.json") as fh:
        spec = contract.check_spec(json.load(fh))
    spec["_digest"] = contract.balance_digest(spec, spec["sample"])
    ids, r_min, r_final, lid = build_scene(spec)
    D, H = float(spec["box_diameter"]), float(spec["box_height"])
    area = math.pi * 0.25 * D * D
    volume = area * H
    mode = spec["mode"]
    out = {"mode": mode}
    ck = load_checkpoint(spec, ids, float(spec["density_soil"])) if "--resume" in sys.argv[1:] else None
    relax_resume = ck["loop"] if ck is not None and ck["phase"] == "relax" else None
    if mode == "grow":
        owner = np.asarray(np.load(spec["sample"])["ball_owner"], int)
        if relax_resume is not None:
            out.update(ck["done"])
        else:
            out.update(grow(spec, ids, owner, r_final, volume, lid, area,
                            resume=ck["loop"] if ck is not None else None))
        if not out["jammed"]:
            restore_friction(float(spec["friction"]))
            out.update(relax(spec, ids, r_min, resume=relax_resume, done=dict(out)))
        else:
            out.update(status="jammed", iterations=run_iter(), max_overlap=max_overlap(),
                       unbalanced_force=utils.unbalancedForce())
    else:
        out.update(relax(spec, ids, r_min, require_overlap=(mode != "paper"), resume=relax_resume))
    out.update({k: v for k, v in packing_state(volume, lid, area).items()})
    new_pos = positions(ids)
    new_rad = np.array([O.bodies[int(i)].shape.radius for i in ids])
    if not np.all(np.isfinite(new_pos)):
        with open("summary.json", "w") as fh:
            json.dump({"status": "diverged", "reason": "NaN ball position"}, fh)
        sys.exit(contract.EXIT_DIVERGED)
    n_out = escaped(ids, float(spec["box_diameter"]), float(spec["box_height"]))
    np.savez("balanced.npz", ball_pos=new_pos, ball_radius=new_rad)
    out.update(young=float(spec["young"]), n_escaped=int(n_out), dt=O.dt, n_balls=int(len(ids)),
               digest=spec["_digest"],
               wall_time_s=run_wall_s(), resumed=LEG["resumed"], checkpoints_written=LEG["saves"],
               contacts_not_rebuilt=LEG["contacts_not_rebuilt"],
               iterations_run=run_iter(),
               peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
    with open("summary.json", "w") as fh:
        json.dump(out, fh, indent=2)
    if os.path.isfile(CHECKPOINT):
        os.remove(CHECKPOINT)  # the run is complete: balanced.npz and summary.json hold it
    progress(1.0, "%s after %d iterations" % (out["status"], run_iter()))
    sys.exit(0)


main()
