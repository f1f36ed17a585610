"""YADE balancing of an S-RM assembly: blocks as rigid clumps, soil balls free.

Run by ``srmyade build`` in a work directory holding this script, ``balance_spec.json`` and
``sample.npz`` (the balls sent: the front-end may leave out block balls buried inside their
block, which never touch anything in a rigid clump; then ``block_mass_scale`` gives each clump
its whole block's mass, the inertia scaled alike): ``yade -n -j2 -x balance.py``. Writes
``balanced.npz`` (``ball_pos`` of every ball sent, after relaxation, same order as
``sample.npz``) and ``summary.json``. YADE side: stdlib, numpy and yade only.

Scene: a closed cylinder (facet side wall, floor and lid walls), FrictMat with ``young`` no
softer than the stiffest DST contact (the front-end passes YADE's young for the largest E* of
Tables 3-4), no gravity, local damping. The front-end has already relaxed the overlaps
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
    O.dt = float(spec["timestep_safety"]) * utils.PWaveTimeStep()
    return ids, float(rad.min()), r_final, lid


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


def progress(fraction, message):
    print(contract.format_progress(fraction, message))
    sys.stdout.flush()


# ---------------------------------------------------------------- run
def relax(spec, ids, r_min, *, require_overlap=True):
    """Step until at rest (see the module docstring) or ``max_iter``; return the summary terms.

    ``require_overlap=False`` (``paper`` mode): at rest on the forces or displacements alone."""
    max_iter, chunk = int(spec["max_iter"]), int(spec["check_every"])
    tol, target_unb = float(spec["max_overlap"]), float(spec["unbalanced_force"])
    if not require_overlap:
        tol = float("inf")
    status, unb, moved = "max_iter", float("nan"), float("nan")
    rest_disp = float(spec["rest_displacement"]) * r_min
    O.step()  # build the interactions of the start state
    ov0 = max_overlap()
    ov = ov0
    progress(0.0, "balancing %d balls, max overlap %.4f" % (len(ids), ov0))
    p_prev = positions(ids)
    start = O.iter
    max_iter = start + max_iter
    while O.iter < max_iter:
        O.run(min(chunk, max_iter - O.iter), True)
        unb = utils.unbalancedForce()
        ov = max_overlap()
        p_now = positions(ids)
        moved = float(np.max(np.linalg.norm(p_now - p_prev, axis=1))) if len(p_now) else 0.0
        p_prev = p_now
        progress((O.iter - start) / float(max_iter - start), "iter %d unbalanced %.3g max overlap %.4f max move %.3g m"
                 % (O.iter, unb, ov, moved))
        # at rest: overlaps within the tolerance and either the forces balance (the unbalanced
        # force is nan with no contact) or nothing moves any more (a loose, unconfined packing
        # whose few touching contacts keep the unbalanced-force ratio near 1)
        if ov <= tol and (unb != unb or unb < target_unb or moved <= rest_disp):
            status = "converged"
            break
    return {"status": status, "iterations": int(O.iter - start), "unbalanced_force": unb,
            "max_overlap_start": ov0, "max_overlap": ov,
            "max_overlap_target": float(spec["max_overlap"]) if require_overlap else None,
            "max_move_last_check_m": moved, "rest_displacement_m": rest_disp}


def _set_radius(b, r, density):
    b.shape.radius = r
    m = density * 4.0 / 3.0 * math.pi * r ** 3
    b.state.mass = m
    i = 0.4 * m * r * r
    b.state.inertia = (i, i, i)


def grow(spec, ids, owner, r_final, volume, lid, area):
    """Grow the soil radii to ``r_final`` under the mean-stress limit (``grow`` mode).

    Returns the summary terms: ``alpha_start`` / ``alpha_reached`` (soil radius / final),
    ``jammed``, ``growth_checks``, ``iterations``, the mean stress at the end, the history."""
    soil = [int(i) for i, o in zip(ids, owner) if o < 0]
    r_fin = {int(i): float(r) for i, r, o in zip(ids, r_final, owner) if o < 0}
    rho = float(spec["density_soil"])
    chunk, rate = int(spec["check_every"]), float(spec["grow_rate"])
    p_lim, patience = float(spec["grow_stress_limit"]), int(spec["grow_patience"])
    max_iter = int(spec["grow_max_iter"])
    alpha0 = float(np.median([O.bodies[i].shape.radius / r_fin[i] for i in soil])) if soil else 1.0
    alpha, waited, checks, history = alpha0, 0, 0, []
    alpha_below = alpha0  # the largest size at which the packing was seen below the limit
    O.step()
    while O.iter < max_iter:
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
            if checks % 10 == 0:
                O.dt = float(spec["timestep_safety"]) * utils.PWaveTimeStep()
        else:
            waited += 1
            if waited >= patience:
                break
        if checks % 5 == 0:
            history.append([int(O.iter), alpha, st["mean_stress_pa"]])
            progress(min(alpha, 1.0), "compaction: soil at %.4f of its size, mean stress %.3g kPa"
                     % (alpha, 1e-3 * st["mean_stress_pa"]))
    st = packing_state(volume, lid, area)
    done = alpha >= 1.0 - 1e-12 and alpha_below >= 1.0 - 1e-12
    reason = "full size" if done else ("jammed" if waited >= patience else "grow_max_iter")
    return {"alpha_start": alpha0, "alpha_reached": alpha, "alpha_below_limit": alpha_below,
            "jammed": not done, "grow_reason": reason,
            "growth_checks": checks, "grow_iterations": int(O.iter),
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
    t0 = time.time()
    with open("balance_spec.json") as fh:
        spec = contract.check_spec(json.load(fh))
    ids, r_min, r_final, lid = build_scene(spec)
    D, H = float(spec["box_diameter"]), float(spec["box_height"])
    area = math.pi * 0.25 * D * D
    volume = area * H
    mode = spec["mode"]
    out = {"mode": mode}
    if mode == "grow":
        owner = np.asarray(np.load(spec["sample"])["ball_owner"], int)
        out.update(grow(spec, ids, owner, r_final, volume, lid, area))
        if not out["jammed"]:
            restore_friction(float(spec["friction"]))
            out.update(relax(spec, ids, r_min))
        else:
            out.update(status="jammed", iterations=int(O.iter), max_overlap=max_overlap(),
                       unbalanced_force=utils.unbalancedForce())
    else:
        out.update(relax(spec, ids, r_min, require_overlap=(mode != "paper")))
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
               wall_time_s=time.time() - t0,
               peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
    with open("summary.json", "w") as fh:
        json.dump(out, fh, indent=2)
    progress(1.0, "%s after %d iterations" % (out["status"], O.iter))
    sys.exit(0)


main()
