"""Benchmark 2 of issue 12: block resolution r_max/D vs ball count, build time and the
single-block UCS peak (Zhang et al. 2021, Fig. 15b-d).

A 60 mm block (the first ``builtin:vcctl`` entry scaled so its intermediate extent is
D = 60 mm, as in ``bench_pack.py``) is filled with bonded balls at several r_max/D
(``srmyade.pack.block_balls``, paper preset ``block_balls`` otherwise), written as a one-block
``sample.npz`` and crushed between two plates with ``srmyade.run.run_ucs`` (Table 3 block
materials of the paper preset). The block rests on its flat side: its short principal axis is
vertical (the loading axis). Optionally three random cuboid fractures (sizes and orientations
from the paper's Eqs. 7-11 via ``srmyade.generate.fractures``) are cut into the same ball set,
and the ``fractured`` variant is run too.

Peak stress = peak force / (pi (D/2)^2), D = 60 mm (the sieve size), as a nominal UCS of the
irregular block. The quasi-static check halves the plate rate at the coarsest resolution.

Peak: :func:`srmyade.calibrate.block.first_peak` -- the largest force before the force stays
below 50 % of its running maximum for 0.5 % of axial strain after the first bond broke (the
script stops on the same rule); the table in docs/benchmarks.md (benchmark 2) was measured with
the earlier single-record rule and Table 3's bond law. A run ended by a fragment flying off the
frictionless plates ("balls left the box") keeps its records; the peak comes long before.

Usage::

    python benchmarks/bench_ucs_resolution.py [--k 10 15 20 30] [--rate 0.05] [--threads 1]
        [--max-strain 0.3] [--fractured [--fractured-k 10 15]] [--scatter-k 15 --scatter-n 2]
        [--no-rate-check] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

D = 0.060  # block size (m)
AREA_M2 = np.pi * (0.5 * D) ** 2  # nominal loaded area of the peak stress


def block_shape():
    """The 60 mm library block: ``(RadialShape, basis, name)`` (:mod:`srmyade.calibrate.specimen`)."""
    from srmyade.calibrate.specimen import library_shape

    return library_shape(D)


def random_fractures(shape, basis, n: int, seed: int) -> list:
    """``n`` cuboid fractures of the paper's laws inside the block."""
    from srmyade.calibrate.specimen import specimen_fractures
    from srmyade.config import load_config

    return specimen_fractures(shape, basis, load_config("paper"), seed, n=n)


def build_block(shape, basis, k: int, fractures, *, seed: int = 1):
    """Ball model at r_max = D/k (paper preset otherwise); ``(Specimen, build s)``."""
    from srmyade.calibrate.specimen import build_specimen
    from srmyade.config import load_config

    sp = build_specimen(shape, basis, D, 1.0 / k, load_config("paper"), seed=seed, fractures=fractures)
    return sp, sp.build_s


def ucs(sample_dir: Path, out_dir: Path, *, variant: str, rate: float, threads: int,
        max_strain: float) -> dict:
    """One test (:func:`srmyade.calibrate.block.run_block_test`), plus the nominal peak stress."""
    from srmyade.calibrate.block import run_block_test
    from srmyade.config import load_config

    s = run_block_test(sample_dir, out_dir, load_config("paper"), variant=variant, rate_m_s=rate,
                       max_strain=max_strain, threads=threads)
    fd = s.pop("curve")
    s["axial_strain_end"] = float(fd.axial_strain.iloc[-1])
    s.setdefault("note", "")
    s["stress_mpa"] = s["peak_force_kn"] * 1e3 / AREA_M2 / 1e6
    return s


COLS = ["r_max/D", "variant", "balls", "bonds", "build s", "solid frac", "peak kN", "peak MPa",
        "strain at peak", "cracks t/s at peak", "steps", "run s", "vs finer %"]


def print_table(rows: list[dict]) -> None:
    print("| " + " | ".join(COLS) + " |")
    print("|" + "---|" * len(COLS))
    for r in rows:
        d = r.get("vs_finer")
        cells = [f"1/{r['k']}", r["variant"], str(r["balls"]), str(r["bonds"]), f"{r['build_s']:.1f}",
                 f"{r['solid_fraction']:.3f}", f"{r['peak_force_kn']:.3f}", f"{r['stress_mpa']:.3f}",
                 f"{r['strain_at_peak']:.4f}", f"{r['cracks_tensile']}/{r['cracks_shear']}",
                 str(r["steps"]), f"{r['wall_s']:.0f}", "—" if d is None else f"{d:+.1f}"]
        print("| " + " | ".join(cells) + " |", flush=True)


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--k", type=int, nargs="+", default=[10, 15, 20],
                    help="resolutions: r_max = D/k (default 10 15 20)")
    ap.add_argument("--rate", type=float, default=0.05, help="top-plate speed, m/s")
    ap.add_argument("--max-strain", type=float, default=0.3,
                    help="axial strain at which each test stops (the peak must come before it)")
    ap.add_argument("--threads", type=int, default=1, help="YADE -j")
    ap.add_argument("--fractured", action="store_true",
                    help="also cut 3 random fractures and run the fractured variant")
    ap.add_argument("--fractured-k", type=int, nargs="+", default=None,
                    help="resolutions that also run the fractured variant (default: all of --k)")
    ap.add_argument("--scatter-k", type=int, nargs="*", default=[],
                    help="resolutions at which --scatter-n more ball-model seeds run (intact)")
    ap.add_argument("--scatter-n", type=int, default=2)
    ap.add_argument("--rate-check-k", type=int, nargs="*", default=None,
                    help="resolutions of the half-rate check (default: the coarsest)")
    ap.add_argument("--no-rate-check", action="store_true", help="skip the half-rate run")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=None, help="keep the run directories here")
    a = ap.parse_args(argv)
    t_start = time.time()
    base = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="bench_ucs_"))
    from srmyade.calibrate.specimen import write_specimen_sample

    shape, basis, name = block_shape()
    fr = random_fractures(shape, basis, 3, a.seed) if a.fractured else None
    variants = ["intact"] + (["fractured"] if a.fractured else [])
    print(f"60 mm block ({name}), short axis vertical, rate {a.rate} m/s, -j{a.threads}, "
          f"area pi (D/2)^2 = {AREA_M2 * 1e6:.0f} mm^2; runs in {base}", flush=True)
    if fr:
        print("fractures (mm, l_fa x l_fb x l_fc): "
              + ", ".join(" x ".join(f"{2e3 * h:.1f}" for h in f[1]) for f in fr), flush=True)
    ks = sorted(set(a.k))
    rows: list[dict] = []
    rc_k = [] if a.no_rate_check else (ks[:1] if a.rate_check_k is None else a.rate_check_k)
    checks = []
    for k in ks:
        sp, t_build = build_block(shape, basis, k, fr, seed=a.seed)
        m = sp.model
        sd = write_specimen_sample(base / f"k{k}" / "sample", sp)
        for v in variants:
            if v == "fractured" and a.fractured_k is not None and k not in a.fractured_k:
                continue
            s = ucs(sd, base / f"k{k}" / f"ucs_{v}", variant=v, rate=a.rate, threads=a.threads,
                    max_strain=a.max_strain)
            bonds = len(m.bonds_intact) if v == "intact" else len(m.bonds)
            balls = m.n if v == "intact" else int(np.sum(~m.in_void))
            sf = m.stats["solid_fraction"] if v == "intact" else m.stats.get(
                "solid_fraction_fractured", float("nan"))
            rows.append(dict(s, k=k, variant=v, balls=balls, bonds=bonds, build_s=t_build,
                             solid_fraction=sf))
            print(f"  1/{k} {v}: {balls} balls, peak {s['peak_force_kn']:.3f} kN, "
                  f"{s['wall_s']:.0f} s", flush=True)
        if k in rc_k:
            s2 = ucs(sd, base / f"k{k}" / "ucs_intact_half_rate", variant="intact", rate=0.5 * a.rate,
                     threads=a.threads, max_strain=a.max_strain)
            p1 = next(r["peak_force_kn"] for r in rows if r["k"] == k and r["variant"] == "intact")
            rate_check = {"k": k, "rate": a.rate, "peak_kn": p1, "half_rate_peak_kn": s2["peak_force_kn"],
                          "change_pct": 100 * (p1 - s2["peak_force_kn"]) / s2["peak_force_kn"],
                          "half_rate_wall_s": s2["wall_s"], "half_rate_steps": s2["steps"],
                          "half_rate_strain_at_peak": s2["strain_at_peak"]}
            checks.append(rate_check)
            print(f"  rate check 1/{k}: {a.rate} m/s -> {p1:.3f} kN, {0.5 * a.rate} m/s -> "
                  f"{s2['peak_force_kn']:.3f} kN ({rate_check['change_pct']:+.2f} %)", flush=True)
    scatter = {}
    for k in a.scatter_k:
        peaks = [r["peak_force_kn"] for r in rows if r["k"] == k and r["variant"] == "intact"]
        for j in range(1, a.scatter_n + 1):
            sp, _ = build_block(shape, basis, k, fr, seed=a.seed + j)
            m = sp.model
            sd = write_specimen_sample(base / f"k{k}_seed{a.seed + j}" / "sample", sp)
            s = ucs(sd, base / f"k{k}_seed{a.seed + j}" / "ucs_intact", variant="intact",
                    rate=a.rate, threads=a.threads, max_strain=a.max_strain)
            peaks.append(s["peak_force_kn"])
            print(f"  1/{k} intact seed {a.seed + j}: {m.n} balls, peak {s['peak_force_kn']:.3f} kN, "
                  f"strain {s['strain_at_peak']:.3f}, {s['wall_s']:.0f} s", flush=True)
        scatter[k] = peaks
    for r in rows:
        finer = [q for q in rows if q["variant"] == r["variant"] and q["k"] > r["k"]]
        if finer:
            q = min(finer, key=lambda q: q["k"])
            r["vs_finer"] = 100 * (r["peak_force_kn"] - q["peak_force_kn"]) / q["peak_force_kn"]
    print()
    print_table(rows)
    for r in rows:
        if r["note"] or not r["post_peak_drop_seen"]:
            print(f"note 1/{r['k']} {r['variant']}: "
                  + ("no 50 % post-peak drop before max strain (peak = largest force); "
                     if not r["post_peak_drop_seen"] else "")
                  + (f"stopped at {r['axial_strain_end']:.3f} strain: {r['note']}" if r["note"] else ""))
    for k, p in scatter.items():
        p = np.asarray(p)
        print(f"ball-model seed scatter at 1/{k} (intact, seeds {a.seed}..{a.seed + len(p) - 1}): "
              f"peaks {', '.join(f'{x:.3f}' for x in p)} kN, mean {p.mean():.3f} kN "
              f"({p.mean() * 1e3 / AREA_M2 / 1e6:.3f} MPa), sd {p.std(ddof=1):.3f} kN "
              f"(CV {100 * p.std(ddof=1) / p.mean():.0f} %)")
    for c in checks:
        print(f"quasi-static check at r_max/D = 1/{c['k']}: peak at {c['rate']} m/s is "
              f"{c['change_pct']:+.2f} % of the peak at half that rate ({c['half_rate_peak_kn']:.3f} kN "
              f"at strain {c['half_rate_strain_at_peak']:.3f}, {c['half_rate_steps']} steps, "
              f"{c['half_rate_wall_s']:.0f} s)")
    print(f"total wall time {time.time() - t_start:.0f} s")
    (base / "results.json").write_text(json.dumps({"rows": rows, "rate_checks": checks,
                                                   "scatter_kn": scatter},
                                                  indent=1, default=float))
    return rows


if __name__ == "__main__":
    main()
