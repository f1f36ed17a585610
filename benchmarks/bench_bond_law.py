"""Issue 15: each point of the bond law with and without it, on the calibration's crushing test.

The 64 mm calibration block (``calibrate_block`` of the paper preset: library entry, short axis
vertical, r_max = D/k) is crushed once per bond-law case at one bond strength (default: the
shipped calibration's), and the fractured variant once per void rule:

* ``default``: the paper-faithful law (``materials.bond_law`` of the paper preset);
* ``friction_while_bonded``: YADE's Fn tan(phi) term kept in the intact bond's shear strength;
* ``no_moment``: YADE's bending stiffness, no twist, no moment terms in the failure criterion;
* ``yade_stiffness``: YADE's kn = 2 E R1 R2 / (R1 + R2) for unequal balls;
* ``table3_raw``: all three YADE choices together (what srmyade ran before issue 15);
* ``fractured_<rule>``: the fractured variant with each fracture void rule.

Printed: peak force, UCS equivalent (ISRM point load, k = 22), change against ``default``,
cracks at the peak (tensile/shear, by the moment terms), steps, wall time and wall time per
step (the moment check's cost is ``default`` against ``no_moment``).

Usage::

    python benchmarks/bench_bond_law.py [--strength-mpa S] [--k 20] [--seed 1] [--threads 1]
        [--cases default no_moment ...] [--out DIR]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
import time
from pathlib import Path

CASES = {
    "default": {},
    "friction_while_bonded": {"friction_while_bonded": True},
    "no_moment": {"moment_strength": False},
    "yade_stiffness": {"pair_stiffness": "yade"},
    "table3_raw": {"friction_while_bonded": True, "moment_strength": False, "pair_stiffness": "yade"},
    "fractured_volume": {"void_rule": "volume"},
    "fractured_centre": {"void_rule": "centre"},
    "fractured_touch": {"void_rule": "touch"},
}


def case_config(cfg, strength_mpa: float, changes: dict):
    """``cfg`` with the bond strength and one case's bond-law / void-rule changes."""
    from srmyade.calibrate.block import with_bond_strength

    cfg = with_bond_strength(cfg, strength_mpa)
    law = {k: v for k, v in changes.items() if k != "void_rule"}
    mats = dataclasses.replace(cfg.materials, bond_law=dataclasses.replace(cfg.materials.bond_law, **law))
    bb = cfg.block_balls
    if "void_rule" in changes:
        bb = dataclasses.replace(bb, fracture_void_rule=changes["void_rule"])
    return dataclasses.replace(cfg, materials=mats, block_balls=bb)


def main(argv=None) -> list[dict]:
    from srmyade.calibrate import point_load
    from srmyade.calibrate.block import run_block_test
    from srmyade.calibrate.specimen import (
        build_specimen,
        library_shape,
        min_width,
        specimen_fractures,
        upright_positions,
        write_specimen_sample,
    )
    from srmyade.config import load_config

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--strength-mpa", type=float, default=None,
                    help="bond strength (default: the calibrated profile's)")
    ap.add_argument("--k", type=float, default=20.0, help="r_max = D/k")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    base = load_config("paper")
    if a.strength_mpa is None:
        a.strength_mpa = load_config({"materials": {"profile": "calibrated"}}).materials.block.bond_tensile_mpa
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="bench_bond_law_"))
    cb = base.calibrate_block
    size = cb.size_mm * 1e-3
    shape, basis, name = library_shape(size, library=cb.library, entry=cb.entry)
    frs = specimen_fractures(shape, basis, base, seed=base.seed, n=cb.n_fractures)
    print(f"{cb.size_mm:g} mm block ({name}), r_max = D/{a.k:g}, seed {a.seed}, bond strength "
          f"{a.strength_mpa:.4g} MPa, {len(frs)} fractures; runs in {out}", flush=True)
    rows, t0 = [], time.time()
    for case in a.cases:
        ch = CASES[case]
        cfg = case_config(base, a.strength_mpa, ch)
        sp = build_specimen(shape, basis, size, 1.0 / a.k, cfg, seed=a.seed, fractures=frs)
        sd = write_specimen_sample(out / case / "sample", sp)
        pos = upright_positions(sp)
        w = 1e3 * min_width(pos[:, :2], sp.model.radius)
        h = 1e3 * float((pos[:, 2] + sp.model.radius).max())
        variant = "fractured" if case.startswith("fractured") else "intact"
        s = run_block_test(sd, out / case / "run", cfg, variant=variant, rate_m_s=cb.rate_m_s,
                           max_strain=cb.max_strain, threads=a.threads)
        pl = point_load.point_load_ucs(s["peak_force_kn"], w, h, cb.point_load_k)
        row = {"case": case, "variant": variant, "peak_kn": s["peak_force_kn"], "ucs_eq_mpa": pl["ucs_eq_mpa"],
               "strain_at_peak": s["strain_at_peak"], "cracks_t": s["cracks_tensile"],
               "cracks_s": s["cracks_shear"], "by_moment_end": s.get("cracks_by_moment", 0),
               "steps": s["steps"], "wall_s": s["wall_s"], "ms_per_step": 1e3 * s["wall_s"] / s["steps"],
               "void_volume_ratio": sp.model.stats.get("void_volume_ratio")}
        rows.append(row)
        print(f"  {case}: peak {row['peak_kn']:.3f} kN, UCS_eq {row['ucs_eq_mpa']:.2f} MPa, "
              f"{row['steps']} steps, {row['wall_s']:.0f} s", flush=True)
    ref = {r["variant"]: r for r in rows if r["case"] in ("default", "fractured_volume")}
    print("\n| case | variant | peak kN | UCS_eq MPa | vs default | strain at peak | cracks t/s at peak "
          "| moment breaks (test) | steps | wall s | ms/step |")
    print("|" + "---|" * 11)
    for r in rows:
        d = ref.get(r["variant"])
        rel = "—" if d is None or d is r else f"{100 * (r['peak_kn'] / d['peak_kn'] - 1):+.1f} %"
        print(f"| {r['case']} | {r['variant']} | {r['peak_kn']:.3f} | {r['ucs_eq_mpa']:.2f} | {rel} | "
              f"{r['strain_at_peak']:.3f} | {r['cracks_t']}/{r['cracks_s']} | {r['by_moment_end']} | "
              f"{r['steps']} | {r['wall_s']:.0f} | {r['ms_per_step']:.2f} |")
    print(f"total {time.time() - t0:.0f} s")
    (out / "results.json").write_text(json.dumps(rows, indent=1, default=float))
    return rows


if __name__ == "__main__":
    main()
