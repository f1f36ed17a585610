"""Uniaxial compression of one bonded block between two plates (Zhang et al. 2021, Fig. 15b-d).

Run inside a run directory exported by ``srmyade run ucs``::

    yade -n -j2 -x run_ucs.py

The block ``spec["block"]`` of ``sample.npz`` (balls and bonds of ``spec["variant"]``) is
placed on a fixed floor wall; the top wall moves down at ``numerics.rate`` (m/s). Outputs:
``force_displacement.csv`` (``time_s, axial_disp_mm, axial_force_kn, axial_strain,
cracks_tensile, cracks_shear``), ``cracks.csv``, ``summary.json`` (peak force, displacement at
peak, crack counts, status). Stops at ``numerics.max_strain`` or, once a bond has broken, when
the force has stayed below ``(1 - post_peak_drop)`` of the peak for ``post_peak_hold_strain``
of axial strain. Exit code 3 = diverged, 2 = bad run directory.
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np

sys.path.insert(0, os.getcwd())
import srm_common as sc  # noqa: E402
from yade import O, utils  # noqa: E402

RUN_DIR = os.getcwd()
FD_COLUMNS = ["time_s", "step", "axial_disp_mm", "axial_force_kn", "axial_strain",
              "cracks_tensile", "cracks_shear", "kinetic_energy_j"]
CRACK_COLUMNS = ["time_s", "x_mm", "y_mm", "z_mm", "type", "axial_disp_mm", "block", "ball1", "ball2"]


def build(spec):
    """Balls and bonds of the block, two walls, engines; return the state dict."""
    s = sc.load_variant(os.path.join(RUN_DIR, spec["sample"]), spec["variant"])
    k = int(spec["block"])
    sel = np.flatnonzero(s["owner"] == k)
    if not len(sel):
        raise sc.SpecError("block %d has no balls in variant %s" % (k, spec["variant"]))
    new = -np.ones(len(s["radius"]), int)
    new[sel] = np.arange(len(sel))
    bonds = s["bonds"]
    if len(bonds):
        bonds = new[bonds[np.all(np.isin(bonds, sel), axis=1)]]
    pos = s["pos"][sel] - np.array([*np.mean(s["pos"][sel][:, :2], axis=0), 0.0])
    rad = s["radius"][sel]
    pos[:, 2] -= np.min(pos[:, 2] - rad)
    block = {"pos": pos, "radius": rad, "owner": np.full(len(sel), k), "bonds": bonds}
    O.reset()
    mats = sc.make_materials(spec)
    balls = sc.add_balls(block, mats)
    h = float(np.max(pos[:, 2] + rad))
    floor = O.bodies.append(utils.wall(0.0, axis=2, sense=1, material=mats["wall"]))
    top = O.bodies.append(utils.wall(h, axis=2, sense=-1, material=mats["wall"]))
    for i in (floor, top):
        O.bodies[i].state.blockedDOFs = "xyzXYZ"
    O.engines = sc.make_engines(spec, with_facets=False)
    dt_crit = sc.critical_timestep(rad, np.zeros(len(sel), int), spec["materials"], spec["variant"])
    O.dt = float(spec["numerics"]["timestep_safety"]) * dt_crit
    pairs = sc.make_bonds(bonds, balls["ball_ids"], spec, owner=block["owner"],
                          block_size_mm=s.get("block_size_mm")) if len(bonds) else []
    return {"ball_ids": [int(i) for i in balls["ball_ids"]], "floor": floor, "top": top,
            "height": h, "pairs": pairs, "n_balls": len(sel), "dt_crit": dt_crit,
            "r_max": float(np.max(rad)), "width": float(np.ptp(pos[:, 0]) + 2 * np.max(rad))}


def main():
    try:
        spec = sc.read_spec(RUN_DIR)
        if spec["test"] != "ucs":
            raise sc.SpecError("spec.json test = %r: run_ucs.py needs a ucs run directory "
                               "(`srmyade run ucs`)" % spec["test"])
        st = build(spec)
    except sc.SpecError as exc:
        print("srmyade: error: %s" % exc)
        sys.stdout.flush()
        os._exit(sc.contract.EXIT_BAD_RUN_DIR)
    num = spec["numerics"]
    t0 = time.time()
    owner_body = sc.owner_lookup(st["ball_ids"], np.full(st["n_balls"], int(spec["block"])), len(O.bodies))
    law = spec["materials"]["bond_law"]
    tracker = sc.BondTracker(st["pairs"], owner_body, law=law) if st["pairs"] else None
    radius_body = np.zeros(len(O.bodies))
    for bid in st["ball_ids"]:
        radius_body[bid] = O.bodies[bid].shape.radius
    # block-block contacts re-made after a bond broke get PFC's kn of unequal balls
    patcher = sc.ContactPatcher(spec, owner_body, radius_body) if law["pair_stiffness"] == "pfc" else None
    pi_steps = max(1, int(num["patch_interval_steps"]))
    fd = sc.CsvRecorder(os.path.join(RUN_DIR, "force_displacement.csv"), FD_COLUMNS)
    cr = sc.CsvRecorder(os.path.join(RUN_DIR, "cracks.csv"), CRACK_COLUMNS)
    rate = float(num["rate"])
    O.bodies[st["top"]].state.vel = (0, 0, -rate)
    d_max = float(num["max_strain"]) * st["height"]
    rec = max(1, int(num["record_interval_steps"]))
    ci = max(1, int(num["crack_interval_steps"]))
    drop = float(num["post_peak_drop"])
    hold = float(num["post_peak_hold_strain"])
    low_since = None
    w = st["width"]
    limits = {"ke_max": 1e3, "lo": (-2 * w, -2 * w, -2 * st["r_max"]),
              "hi": (2 * w, 2 * w, st["height"] + 2 * st["r_max"])}
    peak, d_peak, status, reason = 0.0, 0.0, "ok", None
    k = 0
    while True:
        O.step()
        k += 1
        d = rate * O.time
        if tracker is not None and k % ci == 0:
            new = tracker.check()
            for row in sc.crack_rows(new, {"time_s": O.time, "axial_disp_mm": 1e3 * d}):
                cr.add(row)
        if patcher is not None and k % pi_steps == 0:
            patcher.patch_all()
        if k % rec == 0:
            f = O.forces.f(st["top"])[2]
            c = tracker.state()["counts"] if tracker is not None else [0, 0]
            fd.add({"time_s": O.time, "step": O.iter, "axial_disp_mm": 1e3 * d,
                    "axial_force_kn": f / 1e3, "axial_strain": d / st["height"],
                    "cracks_tensile": c[0], "cracks_shear": c[1],
                    "kinetic_energy_j": utils.kineticEnergy()})
            if f > peak:
                peak, d_peak = f, d
            why = sc.check_divergence(limits)
            if why:
                status, reason = "diverged", why
                break
            if k % (20 * rec) == 0:
                sc.progress(d / d_max, "ucs %.3f/%.3f mm force %.3f kN" % (1e3 * d, 1e3 * d_max, f / 1e3))
            # the post-peak stop applies once the block has started to fail (a bond broke) and
            # the force has stayed below (1 - drop) of the peak for hold of axial strain: before
            # that the free block's contacts with the plates rattle (single records dip)
            failing = sum(c) > 0 or tracker is None
            low = failing and peak > 0 and d > d_peak and f < (1 - drop) * peak
            low_since = (low_since if low_since is not None else d) if low else None
            if d >= d_max or (low and d - low_since >= hold * st["height"]):
                break
    if tracker is not None:
        for row in sc.crack_rows(tracker.check(), {"time_s": O.time, "axial_disp_mm": 1e3 * rate * O.time}):
            cr.add(row)
    fd.close()
    cr.close()
    c = tracker.state()["counts"] if tracker is not None else [0, 0]
    out = {"status": status, "test": "ucs", "variant": spec["variant"], "block": int(spec["block"]),
           "materials_profile": spec["materials_profile"], "yade_version": sc.yade_version(),
           "n_balls": st["n_balls"], "n_bonds": len(st["pairs"]), "bond_law": law,
           "cracks_by_moment": tracker.n_moment if tracker is not None else 0,
           "contacts_patched": patcher.n_patched if patcher is not None else 0,
           "peak_force_kn": peak / 1e3, "axial_disp_at_peak_mm": 1e3 * d_peak,
           "block_height_mm": 1e3 * st["height"], "cracks_tensile": c[0], "cracks_shear": c[1],
           "steps": int(O.iter), "timestep_s": O.dt, "critical_timestep_s": st["dt_crit"],
           "rate_m_s": rate, "wall_time_s": round(time.time() - t0, 2), "warnings": []}
    if reason:
        out["reason"] = reason
        out["error"] = "simulation diverged: %s; reduce numerics.timestep_safety" % reason
    sc.write_json(os.path.join(RUN_DIR, "summary.json"), out)
    sc.progress(1.0, "done: peak %.3f kN" % (peak / 1e3))
    sys.stdout.flush()
    os._exit(sc.DIVERGED_EXIT_CODE if status == "diverged" else 0)


main()
