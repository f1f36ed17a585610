"""``srmyade calibrate block``: the paper's block crushing test, turned into a bond strength.

Section 4.3.2 of Zhang et al. (2021) crushed one 64 mm CT block between two platens and tuned
the parallel-bond parameters until the DEM force-displacement curve matched the lab's. Here the
target is the shale's UCS (``paper.block_ucs_mpa``, 4.3 +- 1.5 MPa) read through the ISRM
irregular-lump point-load rule (:mod:`srmyade.calibrate.point_load`): the bond strength
(tensile and shear together, in Table 3's ratio) is root-found
(:mod:`srmyade.calibrate.strength_search`) so that the mean UCS equivalent of the peak force over
several ball-model seeds matches it.

Outputs in ``out_dir``: ``block_calibration.yaml`` (the calibrated ``block`` and ``bond_law``
sections; the ``calibrated`` materials profile reads it), ``evaluations.csv`` (one row per
test), ``summary.json``, ``calibration.png``, and ``specimens/`` + ``runs/`` (the YADE run
directories). A killed calibration resumes: finished tests are read back from
``evaluations.csv`` and not run again.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import time
from pathlib import Path

import numpy as np
import yaml

from srmyade.calibrate import point_load
from srmyade.calibrate.specimen import (
    build_specimen,
    library_shape,
    mesh_shape,
    min_width,
    specimen_fractures,
    upright_positions,
    write_specimen_sample,
)
from srmyade.calibrate.strength_search import find_strength
from srmyade.config import Config, config_to_dict
from srmyade.errors import DivergenceError, InputError, SrmyadeError
from srmyade.provenance import provenance, write_json

__all__ = ["calibrate_block", "first_peak", "run_block_test", "EVAL_COLUMNS", "CalibrationFailed"]

EVAL_COLUMNS = ["bond_strength_mpa", "seed", "rmax_over_D", "variant", "rate_m_s", "purpose",
                "peak_force_kn", "De_mm", "ucs_eq_mpa", "width_mm", "height_mm", "strain_at_peak",
                "cracks_tensile", "cracks_shear", "cracks_by_moment", "n_balls", "n_bonds",
                "steps", "wall_s", "post_peak_drop_seen", "status", "run_dir"]


class CalibrationFailed(SrmyadeError):
    """The calibration ended outside its tolerance; the message gives what was reached."""


def first_peak(fd, drop: float = 0.5, hold_strain: float = 0.005) -> tuple[int, bool]:
    """Row of the crushing peak in a ``force_displacement.csv`` table; True if the drop was seen.

    The peak is the largest force before the block fails: the first time, *after the first bond
    has broken*, that the force stays below ``(1 - drop)`` of its running maximum for at least
    ``hold_strain`` of axial strain. A failure drop persists (the fragments unload the platen);
    the platen contacts' rattle while the free block seats and loads (single records dipping
    for a few hundred steps) does not. Later maxima (the crushed block compacted between the
    platens) are not the strength.
    """
    f = fd["axial_force_kn"].to_numpy()
    e = fd["axial_strain"].to_numpy()
    cracked = (fd["cracks_tensile"] + fd["cracks_shear"]).to_numpy() > 0
    run_max = np.maximum.accumulate(f)
    low = cracked & (f < (1.0 - drop) * run_max)
    end = len(f)
    i = 0
    while i < len(f):
        if not low[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(f) and low[j + 1]:
            j += 1
        if e[j] - e[i] >= hold_strain:
            end = i
            break
        i = j + 1
    return int(np.argmax(f[:end])), end < len(f)


def with_bond_strength(cfg: Config, strength_mpa: float) -> Config:
    """``cfg`` with the block bonds' tensile strength ``strength_mpa`` and the shear strength in
    Table 3's shear/tensile ratio."""
    b = cfg.materials.block
    ratio = b.bond_shear_mpa / b.bond_tensile_mpa if b.bond_tensile_mpa > 0 else 1.0
    block = dataclasses.replace(b, bond_tensile_mpa=float(strength_mpa),
                                bond_shear_mpa=float(strength_mpa) * ratio)
    return dataclasses.replace(cfg, materials=dataclasses.replace(cfg.materials, block=block))


def run_block_test(sample_dir: Path, run_dir: Path, cfg: Config, *, variant: str, rate_m_s: float,
                   max_strain: float, threads: int) -> dict:
    """One crushing test, to ``max_strain`` or the script's post-peak stop (the same sustained-drop
    rule as :func:`first_peak`, which finds the peak in the records). Returns the summary plus
    ``peak_force_kn``, ``strain_at_peak``, the crack counts at the peak, ``post_peak_drop_seen``,
    ``wall_s`` and ``curve`` (the table)."""
    import pandas as pd

    from srmyade.run import run_ucs
    from srmyade.run.yade_runner import run_yade

    rd, _ = run_ucs(sample_dir, run_dir, cfg=cfg, variant=variant, rate_m_s=rate_m_s,
                    max_strain=max_strain, threads=threads, run=False)
    t0 = time.time()
    try:
        s = run_yade(rd, "run_ucs.py", threads=threads, show_progress=False)
    except DivergenceError as exc:  # a crushed fragment left the frictionless platens, long after the peak
        s = json.loads((rd / "summary.json").read_text())
        s["note"] = s.get("reason", str(exc).splitlines()[0])
    s["wall_s"] = time.time() - t0
    fd = pd.read_csv(rd / "force_displacement.csv")
    if fd.empty:
        raise CalibrationFailed(f"{rd}: the test wrote no force record; see {rd / 'yade.log'}")
    i, dropped = first_peak(fd)
    s.update(peak_force_kn=float(fd.axial_force_kn[i]), strain_at_peak=float(fd.axial_strain[i]),
             cracks_tensile=int(fd.cracks_tensile[i]), cracks_shear=int(fd.cracks_shear[i]),
             post_peak_drop_seen=dropped, run_dir=str(rd), curve=fd)
    return s


# --------------------------------------------------------------------------- bookkeeping
def _key(row: dict) -> tuple:
    return (round(float(row["bond_strength_mpa"]), 9), int(row["seed"]),
            round(float(row["rmax_over_D"]), 9), str(row["variant"]), round(float(row["rate_m_s"]), 12))


def read_evaluations(path: Path) -> dict:
    """Finished tests of ``evaluations.csv`` by key (strength, seed, resolution, variant, rate)."""
    if not path.is_file():
        return {}
    with open(path, newline="") as fh:
        return {_key(r): r for r in csv.DictReader(fh)}


def _append(path: Path, row: dict) -> None:
    new = not path.is_file()
    with open(path, "a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=EVAL_COLUMNS, extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerow(row)


class _Bench:
    """The calibration's state: specimens per (seed, resolution), finished tests, progress."""

    def __init__(self, cfg: Config, out: Path, shape, basis, size_m: float, threads: int, log):
        self.cfg, self.out, self.shape, self.basis, self.size = cfg, out, shape, basis, size_m
        self.threads, self.log = threads, log
        self.csv = out / "evaluations.csv"
        self.done = read_evaluations(self.csv)
        self.specimens: dict = {}
        self.fractures = specimen_fractures(shape, basis, cfg, seed=cfg.seed,
                                            n=cfg.calibrate_block.n_fractures)

    def specimen(self, seed: int, k: float):
        key = (seed, round(k, 9))
        if key not in self.specimens:
            sp = build_specimen(self.shape, self.basis, self.size, k, self.cfg, seed=seed,
                                fractures=self.fractures)
            d = self.out / "specimens" / f"D{1 / k:.0f}_seed{seed}"
            write_specimen_sample(d, sp)
            pos = upright_positions(sp)
            w = min_width(pos[:, :2], sp.model.radius)
            h = float(np.max(pos[:, 2] + sp.model.radius))
            self.specimens[key] = (sp, d, w, h)
            self.log(f"  specimen D/{1 / k:.0f} seed {seed}: {sp.model.n} balls, "
                     f"{len(sp.model.bonds_intact)} bonds, W {1e3 * w:.1f} mm, height {1e3 * h:.1f} mm, "
                     f"void ratio {sp.model.stats.get('void_volume_ratio', float('nan')):.2f}, "
                     f"{sp.build_s:.1f} s")
        return self.specimens[key]

    def test(self, strength: float, seed: int, k: float, variant: str, rate: float,
             purpose: str) -> dict:
        row = {"bond_strength_mpa": strength, "seed": seed, "rmax_over_D": k, "variant": variant,
               "rate_m_s": rate}
        if _key(row) in self.done:
            return self.done[_key(row)]
        sp, d, w, h = self.specimen(seed, k)
        name = f"s{strength:.5g}_D{1 / k:.0f}_seed{seed}_{variant}_v{rate:g}"
        cb = self.cfg.calibrate_block
        s = run_block_test(d, self.out / "runs" / name, with_bond_strength(self.cfg, strength),
                           variant=variant, rate_m_s=rate, max_strain=cb.max_strain,
                           threads=self.threads)
        pl = point_load.point_load_ucs(s["peak_force_kn"], 1e3 * w, 1e3 * h, cb.point_load_k)
        row.update(purpose=purpose, peak_force_kn=s["peak_force_kn"], De_mm=pl["De_mm"],
                   ucs_eq_mpa=pl["ucs_eq_mpa"], width_mm=1e3 * w, height_mm=1e3 * h,
                   strain_at_peak=s["strain_at_peak"], cracks_tensile=s["cracks_tensile"],
                   cracks_shear=s["cracks_shear"], cracks_by_moment=s.get("cracks_by_moment", 0),
                   n_balls=s.get("n_balls"), n_bonds=s.get("n_bonds"), steps=s.get("steps"),
                   wall_s=round(s["wall_s"], 1), post_peak_drop_seen=s["post_peak_drop_seen"],
                   status=s.get("status", "ok"), run_dir=str(Path(s["run_dir"]).relative_to(self.out)))
        _append(self.csv, row)
        self.done[_key(row)] = {k_: str(v) for k_, v in row.items()}
        self.log(f"  {variant} {strength:.4g} MPa seed {seed} D/{1 / k:.0f}: peak "
                 f"{s['peak_force_kn']:.3f} kN -> UCS_eq {pl['ucs_eq_mpa']:.2f} MPa "
                 f"({s['wall_s']:.0f} s)")
        return self.done[_key(row)]


# --------------------------------------------------------------------------- main entry
def calibrate_block(cfg: Config, out_dir: str | Path, *, mesh: str | Path | None = None,
                    quick: bool = False, threads: int = 1, log=print) -> dict:
    """Root-find the block bond strength whose crushing test matches the shale's UCS.

    Parameters
    ----------
    cfg : Config
        ``calibrate_block`` section (size, seeds, resolution, rate, k, tolerances), the block
        materials and bond law (``materials.block``, ``materials.bond_law``), the ball-model
        settings (``block_balls``), the fracture laws and ``paper.block_ucs_mpa``.
    out_dir : path
        Output directory (created; an existing one resumes).
    mesh : path, optional
        A closed block mesh to crush instead of the library shape (scaled to ``size_mm``).
    quick : bool
        One seed at ``quick_rmax_over_D``, ``quick_max_evaluations``, no rate check (for CI).
    threads : int
        YADE threads per test.

    Returns
    -------
    dict
        The summary written to ``summary.json``.

    Raises
    ------
    InputError
        Bad mesh (not watertight, not star-shaped), bad seeds.
    UnreachableTarget
        The allowed strength range cannot reach the target (the range reached is named).
    CalibrationFailed
        The budget ran out outside the tolerance.
    """
    t_start = time.time()
    cb = cfg.calibrate_block
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    size = cb.size_mm * 1e-3
    seeds = list(cb.seeds[:1] if quick else cb.seeds)
    if not seeds or len(set(seeds)) != len(seeds):
        raise InputError(f"calibrate_block.seeds = {cb.seeds}: give distinct seeds (>= 3 for the "
                         "seed scatter)")
    k = cb.quick_rmax_over_D if quick else (cb.rmax_over_D or cfg.block_balls.rmax_over_D)
    budget = cb.quick_max_evaluations if quick else cb.max_evaluations
    if mesh is not None:
        shape, basis, name = mesh_shape(mesh, size)
    else:
        shape, basis, name = library_shape(size, library=cb.library, entry=cb.entry)
    target, spread = (float(v) for v in cfg.paper.block_ucs_mpa)
    log(f"calibrate block: {name} at D = {cb.size_mm:g} mm, r_max = D/{1 / k:.0f}, seeds {seeds}, "
        f"target UCS {target} +- {spread} MPa (k = {cb.point_load_k:g}), bond law "
        f"{dataclasses.asdict(cfg.materials.bond_law)}; output {out}")
    bench = _Bench(cfg, out, shape, basis, size, threads, log)
    rate = cb.rate_m_s

    stat = np.median if cb.statistic == "median" else np.mean

    def seed_ucs(strength: float) -> float:
        """UCS_eq of a bond strength over the seeds: their mean, or median (``statistic``)."""
        rows = [bench.test(strength, s, k, cb.variant, rate, "search") for s in seeds]
        return float(stat([float(r["ucs_eq_mpa"]) for r in rows]))

    prior = sorted({float(r["bond_strength_mpa"]) for r in bench.done.values()
                    if r.get("purpose") == "search" and float(r["rmax_over_D"]) == k})
    history = [(x, seed_ucs(x)) for x in prior
               if all(_key({"bond_strength_mpa": x, "seed": s, "rmax_over_D": k, "variant": cb.variant,
                            "rate_m_s": rate}) in bench.done for s in seeds)]
    lo, hi = (float(v) for v in cb.strength_range_mpa)
    x0 = cfg.materials.block.bond_tensile_mpa
    res = find_strength(seed_ucs, target, x0, bounds=(lo, hi), tolerance=cb.search_tolerance,
                        max_evaluations=budget, history=history)
    err = res.y / target - 1.0
    seed_rows = [bench.test(res.x, s, k, cb.variant, rate, "search") for s in seeds]
    ucs_seeds = np.array([float(r["ucs_eq_mpa"]) for r in seed_rows])
    other = "fractured" if cb.variant == "intact" else "intact"
    other_rows = [bench.test(res.x, s, k, other, rate, "companion") for s in seeds]
    rate_check = None
    if cb.rate_check and not quick:
        half = bench.test(res.x, seeds[0], k, cb.variant, 0.5 * rate, "rate_check")
        p1, p2 = float(seed_rows[0]["peak_force_kn"]), float(half["peak_force_kn"])
        rate_check = {"rate_m_s": rate, "half_rate_m_s": 0.5 * rate, "peak_kn": p1,
                      "half_rate_peak_kn": p2, "change_pct": 100.0 * (p1 - p2) / p2}
    w, h = float(seed_rows[0]["width_mm"]), float(seed_rows[0]["height_mm"])
    band = {f"k{kk:g}": float(stat(ucs_seeds)) * kk / cb.point_load_k for kk in cb.point_load_k_band}
    bond = with_bond_strength(cfg, res.x).materials.block
    summary = {
        "target_ucs_mpa": target, "target_spread_mpa": spread, "achieved_ucs_mpa": float(stat(ucs_seeds)),
        "statistic": cb.statistic, "ucs_eq_mean_mpa": float(np.mean(ucs_seeds)),
        "ucs_eq_median_mpa": float(np.median(ucs_seeds)),
        "relative_error": float(err), "within_tolerance": bool(abs(err) <= cb.tolerance),
        "tolerance": cb.tolerance, "k": cb.point_load_k, "ucs_at_k_band_mpa": band,
        "bond_tensile_mpa": bond.bond_tensile_mpa, "bond_shear_mpa": bond.bond_shear_mpa,
        "variant": cb.variant, "seeds": seeds, "ucs_eq_by_seed_mpa": ucs_seeds.tolist(),
        "seed_cv": float(np.std(ucs_seeds, ddof=1) / np.mean(ucs_seeds)) if len(seeds) > 1 else None,
        "peak_force_by_seed_kn": [float(r["peak_force_kn"]) for r in seed_rows],
        "target_force_kn": point_load.force_for_ucs_kn(target, w, h, cb.point_load_k),
        f"{other}_ucs_eq_mpa": float(stat([float(r["ucs_eq_mpa"]) for r in other_rows])),
        f"{other}_peak_force_kn": [float(r["peak_force_kn"]) for r in other_rows],
        "rmax_over_D": k, "size_mm": cb.size_mm, "shape": name, "width_mm": w, "height_mm": h,
        "De_mm": float(seed_rows[0]["De_mm"]), "n_fractures": len(bench.fractures),
        "rate_m_s": rate, "rate_check": rate_check, "quick": quick,
        "search": [{"bond_strength_mpa": x, "mean_ucs_eq_mpa": y} for x, y in res.history],
        "bond_law": dataclasses.asdict(cfg.materials.bond_law),
        "void_rule": cfg.block_balls.fracture_void_rule,
        "wall_time_s": round(time.time() - t_start, 1),
        "n_tests": len(bench.done),
        "tests_wall_time_s": round(sum(float(r.get("wall_s") or 0) for r in bench.done.values()), 1),
        "provenance": provenance(cfg),
    }
    write_json(out / "summary.json", summary)
    write_calibration_yaml(out / "block_calibration.yaml", cfg, bond, summary)
    from srmyade.calibrate.block_plots import plot_block_calibration

    plot_block_calibration(out / "calibration.png", out, summary, [*seed_rows, *other_rows], cfg)
    log(f"calibrated bond strength {res.x:.4g} MPa: UCS_eq {summary['achieved_ucs_mpa']:.2f} MPa "
        f"({100 * err:+.1f} % of {target}); {other} {summary[f'{other}_ucs_eq_mpa']:.2f} MPa; "
        f"{summary['wall_time_s']:.0f} s")
    if not summary["within_tolerance"] and quick:
        log(f"warning: --quick ended {100 * err:+.1f} % from the target after {len(res.history)} "
            "evaluations (a smoke test of the chain, not a calibration)")
    elif not summary["within_tolerance"]:
        raise CalibrationFailed(
            f"after {len(res.history)} evaluations the closest bond strength {res.x:.4g} MPa gives "
            f"UCS_eq {res.y:.3g} MPa, {100 * err:+.1f} % from {target} MPa (tolerance "
            f"{100 * cb.tolerance:.0f} %): raise calibrate_block.max_evaluations; results so far "
            f"are in {out}")
    return summary


def write_calibration_yaml(path: Path, cfg: Config, block, summary: dict) -> None:
    """The ``calibrated`` profile's block file: ``block`` (Material), ``bond_law``, ``calibration``."""
    data = {
        "block": dataclasses.asdict(block),
        "bond_law": dataclasses.asdict(cfg.materials.bond_law),
        "calibration": {
            "test": "block_point_load", "target_ucs_mpa": summary["target_ucs_mpa"],
            "achieved_ucs_mpa": round(summary["achieved_ucs_mpa"], 4),
            "relative_error": round(summary["relative_error"], 4), "k": summary["k"],
            "seeds": summary["seeds"], "seed_cv": summary["seed_cv"],
            **({"statistic": summary["statistic"]} if summary["statistic"] != "mean" else {}),
            "rmax_over_D": summary["rmax_over_D"], "size_mm": summary["size_mm"],
            "shape": summary["shape"], "variant": summary["variant"],
            "void_rule": summary["void_rule"], "quick": summary["quick"],
            "created_utc": summary["provenance"]["created_utc"],
            "srmyade_version": summary["provenance"]["versions"]["srmyade"],
            "block_balls": config_to_dict(cfg)["block_balls"],
        },
    }
    path.write_text("# srmyade calibrate block: the calibrated block materials (docs/calibration.md)\n"
                    + yaml.safe_dump(data, sort_keys=False))

