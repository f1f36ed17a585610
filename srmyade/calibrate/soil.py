"""Soil calibration (Section 4.3.1, Fig. 15a): soil-only direct shear tests at the normal
stresses, a Mohr-Coulomb fit of their peaks, and the soil friction and rolling-resistance
coefficients tuned until c and phi match the lab (20.8 kPa, 29.6 deg).

Pieces (functions, each usable alone):

* :func:`tune` -- a bounded secant / linear response-surface search on two parameters for two
  targets (few evaluations: a start, two finite-difference points, then Newton steps on the
  local linear model refitted to every evaluation, inside a trust region);
* :func:`evaluate_envelope` -- the DSTs of one parameter set on the soil-only samples, cached in
  ``evaluations.csv`` (a killed calibration continues from its finished DSTs; a DST killed
  midway resumes from its checkpoint);
* :func:`calibrate_soil` -- the whole calibration, writing ``soil_calibration.yaml``,
  ``evaluations.csv``, ``summary.json`` and ``calibration.png``.

Units: friction and rolling coefficients are dimensionless, stresses kPa, lengths mm in the
files (SI inside the DST run directories).
"""
from __future__ import annotations

import copy
import csv
import math
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from srmyade.errors import InputError
from srmyade.post.mohr_coulomb import fit_mohr_coulomb
from srmyade.progress import get_logger, progress
from srmyade.provenance import provenance, software_versions, write_json

__all__ = ["EVAL_COLUMNS", "tune", "box_geometry", "calibration_plan", "fit_fields", "soil_sample", "evaluate_envelope",
           "read_evaluations", "run_soil_dst", "calibrate_soil", "plot_calibration",
           "soil_calibration_yaml"]

_log = get_logger("calibrate.soil")

EVAL_COLUMNS = ("friction", "rolling", "box_diameter_mm", "normal_stress_kpa", "peak_kpa",
                "disp_at_peak_mm", "seed", "wall_s", "peak_at_end", "status", "run_dir",
                "young_mpa")
SECOND_PARAMETERS = ("rolling", "young_mpa")  # tuned with the friction (calibrate_soil.second_parameter)
_KEY_DIGITS = 6
Runner = Callable[[Path, Path, object, float], dict]


# --------------------------------------------------------------------------- the tuner
def _residual(y: np.ndarray, target: np.ndarray, tol: np.ndarray) -> np.ndarray:
    return (y - target) / tol


def tune(evaluate: Callable[[np.ndarray], tuple[float, float]], *, target: tuple[float, float],
         tol: tuple[float, float], start: tuple[float, float], step: tuple[float, float],
         bounds: tuple[tuple[float, float], tuple[float, float]], max_evaluations: int,
         trust_radius: float = 0.5, log: Callable[[str], None] | None = None) -> dict:
    """Find ``x`` (two parameters) with ``|evaluate(x) - target| <= tol`` in few evaluations.

    Parameters
    ----------
    evaluate : callable
        ``x (2,) -> (y0, y1)``, e.g. (friction, rolling) -> (c kPa, phi deg). Deterministic
        given ``x`` (a resumed calibration replays the same sequence from its cache).
    target, tol : (float, float)
        Wanted responses and the accepted distance of each.
    start : (float, float)
        First point (clipped into ``bounds``).
    step : (float, float)
        Finite-difference steps of the first two points (taken downwards at an upper bound).
    bounds : ((lo, hi), (lo, hi))
        Range of each parameter; no point outside is evaluated.
    max_evaluations : int
        Evaluations at most.
    trust_radius : float
        Largest move per Newton step, as a fraction of each range.
    log : callable, optional
        Receives one line per evaluation.

    Returns
    -------
    dict
        ``converged`` (bool), ``reason`` (``converged``, ``unreachable``: the local linear model
        puts the target outside the ranges and the bounded step no longer moves or improves,
        ``insensitive``: the responses do not depend on the parameters, ``stalled``: the next
        point repeats an evaluated one although the model puts the target in reach (noise),
        ``max_evaluations``),
        ``best`` (``x``, ``y``, ``residual`` in tolerance units, ``distance`` = its norm),
        ``history`` (every ``x``, ``y``, ``residual``, ``kind``: start / fd / newton),
        ``range_tried`` (min and max of each parameter over the evaluations), ``bounds``,
        ``predicted`` (the model's responses at its last proposal), ``evaluations``.

    Notes
    -----
    Parameters are scaled to [0, 1] by ``bounds`` and responses divided by ``tol``. After the
    start and the two finite-difference points the local model ``y = a + J u`` is fitted by
    least squares to every evaluation, weighted by ``1 / (1 + (d / h)^2)`` (``d`` the distance
    to the best point, ``h`` the mean first step), and the bounded linear least-squares problem
    ``min |a + J u - target|`` over the trust box around the best point gives the next point
    (``scipy.optimize.lsq_linear``): a Newton step with the secant Jacobian. For a linear
    response this is exact after three evaluations.
    """
    from scipy.optimize import lsq_linear

    lo = np.array([b[0] for b in bounds], float)
    hi = np.array([b[1] for b in bounds], float)
    if np.any(hi <= lo):
        raise InputError(f"tuner bounds {bounds}: each range needs low < high")
    if max_evaluations < 1:
        raise InputError(f"max_evaluations = {max_evaluations}: must be >= 1")
    span = hi - lo
    yt, tl = np.asarray(target, float), np.asarray(tol, float)
    h = np.clip(np.asarray(step, float) / span, 1e-6, 0.5)
    hist: list[dict] = []

    def run(u: np.ndarray, kind: str) -> dict:
        x = lo + np.clip(u, 0.0, 1.0) * span
        y = np.asarray(evaluate(x.copy()), float)
        res = _residual(y, yt, tl)
        rec = {"x": x.tolist(), "u": np.clip(u, 0, 1).tolist(), "y": y.tolist(),
               "residual": res.tolist(), "distance": float(np.linalg.norm(res)), "kind": kind}
        hist.append(rec)
        if log:
            log(f"evaluation {len(hist)} ({kind}): x = ({x[0]:.4f}, {x[1]:.4f}) -> "
                f"y = ({y[0]:.2f}, {y[1]:.2f}), {rec['distance']:.2f} tolerances off")
        return rec

    def ok(rec: dict) -> bool:
        return bool(np.all(np.abs(rec["residual"]) <= 1.0 + 1e-12))

    def best() -> dict:
        return min(hist, key=lambda r: r["distance"])

    def finish(reason: str, predicted=None) -> dict:
        xs = np.array([r["x"] for r in hist])
        b = best()
        return {"converged": reason == "converged", "reason": reason,
                "best": {k: b[k] for k in ("x", "y", "residual", "distance")},
                "history": hist, "evaluations": len(hist),
                "range_tried": [[float(xs[:, k].min()), float(xs[:, k].max())] for k in range(2)],
                "bounds": [[float(lo[k]), float(hi[k])] for k in range(2)],
                "predicted": None if predicted is None else [float(v) for v in predicted]}

    u0 = np.clip((np.asarray(start, float) - lo) / span, 0.0, 1.0)
    if ok(run(u0, "start")):
        return finish("converged")
    for k in range(2):
        if len(hist) >= max_evaluations:
            return finish("max_evaluations")
        u = u0.copy()
        u[k] = u0[k] + h[k] if u0[k] + h[k] <= 1.0 else u0[k] - h[k]
        if ok(run(u, "fd")):
            return finish("converged")
    strikes, predicted = 0, None
    while len(hist) < max_evaluations:
        U = np.array([r["u"] for r in hist])
        Y = np.array([r["y"] for r in hist]) / tl
        ub = np.array(best()["u"])
        w = 1.0 / (1.0 + (np.linalg.norm(U - ub, axis=1) / float(h.mean())) ** 2)
        A = np.column_stack([np.ones(len(U)), U]) * np.sqrt(w)[:, None]
        coef, *_ = np.linalg.lstsq(A, Y * np.sqrt(w)[:, None], rcond=None)
        a, J = coef[0], coef[1:].T  # y/tol = a + J u
        if np.linalg.norm(J) < 1e-9 or np.linalg.cond(J) > 1e9:
            return finish("insensitive")
        lb = np.maximum(0.0, ub - trust_radius)
        hb = np.minimum(1.0, ub + trust_radius)
        sol = lsq_linear(J, yt / tl - a, bounds=(lb, hb))
        u_new = sol.x
        pred = a + J @ u_new
        predicted = pred * tl
        pred_off = float(np.linalg.norm(pred - yt / tl))
        at_range = bool(np.any((u_new <= 1e-9) | (u_new >= 1 - 1e-9)))
        if np.min(np.linalg.norm(U - u_new, axis=1)) < 1e-3:
            return finish("unreachable" if pred_off > 1.0 else "stalled", predicted)
        before = best()["distance"]
        rec = run(u_new, "newton")
        if ok(rec):
            return finish("converged", predicted)
        if at_range and pred_off > 1.0 and rec["distance"] >= 0.9 * before:
            strikes += 1
            if strikes >= 2:
                return finish("unreachable", predicted)
        else:
            strikes = 0
    return finish("max_evaluations", predicted)


# --------------------------------------------------------------------------- plan and samples
def box_geometry(cfg, diameter_mm: float) -> dict:
    """A soil-only box of diameter ``diameter_mm``: ``box_diameter_mm``, ``height_mm``
    (``calibrate_soil.height_over_diameter``) and ``box_diameters`` (in mean soil-ball
    diameters)."""
    D = float(diameter_mm)
    d_ball = 2.0 * float(np.mean(cfg.soil.radius_mm))
    return {"box_diameter_mm": D, "height_mm": round(D * cfg.calibrate_soil.height_over_diameter, 3),
            "box_diameters": D / d_ball}


def calibration_plan(cfg, *, quick: bool = False) -> dict:
    """Box, stresses, seeds, ranges and targets of a soil calibration from ``cfg``.

    Returns
    -------
    dict
        ``box_diameter_mm``, ``height_mm``, ``normal_stresses_kpa``, ``seeds``,
        ``max_evaluations``, ``parameters`` (``("friction", second)``, the second being
        ``calibrate_soil.second_parameter``: ``rolling`` or ``young_mpa``), ``bounds``
        ((friction lo, hi), (second lo, hi)), ``start`` (``materials.soil``'s values, clipped),
        ``step``, ``target``, ``tol``, ``quick``, ``workers``.
    """
    c = cfg.calibrate_soil
    D = c.quick_box_diameter_mm if quick else c.box_diameter_mm
    stresses = list(c.quick_normal_stresses_kpa if quick else cfg.dst.normal_stresses_kpa)
    if len(set(stresses)) < 3:
        raise InputError(f"the soil calibration needs >= 3 different normal stresses for c and phi "
                         f"with confidence intervals, got {stresses}; set dst.normal_stresses_kpa "
                         "(or calibrate_soil.quick_normal_stresses_kpa)")
    second = c.second_parameter
    young = second == "young_mpa"
    bounds = (tuple(c.friction_range), tuple(c.young_range_mpa if young else c.rolling_range))
    s = cfg.materials.soil
    start = (min(max(s.friction, bounds[0][0]), bounds[0][1]),
             min(max(s.young_mpa if young else s.rolling, bounds[1][0]), bounds[1][1]))
    step = (c.initial_step[0], c.young_step_mpa if young else c.initial_step[1])
    return {"quick": bool(quick), **box_geometry(cfg, D),
            "normal_stresses_kpa": [float(v) for v in stresses],
            "seeds": [int(v) for v in (c.seeds[:1] if quick else c.seeds)],
            "max_evaluations": int(c.quick_max_evaluations if quick else c.max_evaluations),
            "parameters": ("friction", second), "bounds": bounds, "start": start, "step": step,
            "trust_radius": c.trust_radius, "workers": int(c.workers),
            "target": (cfg.paper.soil_lab_cohesion_kpa, cfg.paper.soil_lab_friction_deg),
            "tol": (c.cohesion_tol_kpa, c.friction_tol_deg)}


def _box_cfg(cfg, diameter_mm: float, height_mm: float, friction: float | None = None,
             rolling: float | None = None, young_mpa: float | None = None):
    """A copy of ``cfg`` for a soil-only box (``sample.kind: soil``) and given soil coefficients."""
    out = copy.deepcopy(cfg)
    out.sample.kind = "soil"
    out.box.diameter_mm = float(diameter_mm)
    out.box.height_mm = float(height_mm)
    out.box.split_height_mm = None
    out.dst.record_interval_mm = cfg.calibrate_soil.record_interval_mm
    soil, changed = out.materials.soil, []
    for key, value in (("friction", friction), ("rolling", rolling), ("young_mpa", young_mpa)):
        if value is not None and float(value) != getattr(soil, key):
            setattr(soil, key, float(value))
            changed.append(f"materials.soil.{key}")
    if changed and out.materials.profile == "calibrated":  # the label says the tuner set them
        out.materials.calibration_overrides = sorted(set(out.materials.calibration_overrides) | set(changed))
    return out


def soil_sample(cfg, samples_dir: str | Path, *, diameter_mm: float, height_mm: float,
                seed: int) -> Path:
    """The soil-only sample of a box and seed under ``samples_dir`` (built once, then reused)."""
    from srmyade.pack.soil_only import build_soil_sample

    d = Path(samples_dir) / f"d{diameter_mm:g}mm_s{seed}"
    if not (d / "sample.npz").is_file():
        _log.info("building the soil-only sample %s", d)
        build_soil_sample(_box_cfg(cfg, diameter_mm, height_mm), d, seed=seed)
    return d


# --------------------------------------------------------------------------- DSTs and the cache
def run_soil_dst(sample_dir: Path, run_dir: Path, cfg, normal_stress_kpa: float) -> dict:
    """One soil DST (YADE, 1 thread): reuse a finished run directory, resume a killed one from
    its checkpoint, or export and run a new one. Returns ``summary.json``."""
    import json

    from srmyade.run.dst import resume_dst
    from srmyade.run.export import export_dst
    from srmyade.run.yade_runner import run_yade

    run_dir = Path(run_dir)
    summ = run_dir / "summary.json"
    if summ.is_file():
        s = json.loads(summ.read_text())
        if s.get("status") == "ok":
            return s
    if (run_dir / "checkpoint.json").is_file() and (run_dir / "spec.json").is_file():
        _log.info("resuming %s from its checkpoint", run_dir)
        return resume_dst(run_dir, threads=1, timeout_s=cfg.dst.timeout_s, show_progress=False)
    export_dst(sample_dir, run_dir, variant="soil", normal_stress_kpa=normal_stress_kpa, cfg=cfg,
               threads=1)
    return run_yade(run_dir, "run_dst.py", threads=1, timeout_s=cfg.dst.timeout_s,
                    show_progress=False)


def _key(friction, rolling, young_mpa, box_mm, stress, seed) -> tuple:
    return (round(float(friction), _KEY_DIGITS), round(float(rolling), _KEY_DIGITS),
            round(float(young_mpa), _KEY_DIGITS), round(float(box_mm), 3), round(float(stress), 3),
            int(seed))


def read_evaluations(path: str | Path) -> list[dict]:
    """Rows of ``evaluations.csv`` (numbers parsed; [] when absent)."""
    p = Path(path)
    if not p.is_file():
        return []
    rows = []
    with p.open(newline="") as fh:
        for r in csv.DictReader(fh):
            try:
                rows.append({**r, **{k: float(r[k]) for k in EVAL_COLUMNS[:8]},
                             "seed": int(float(r["seed"])),
                             "peak_at_end": str(r.get("peak_at_end")).lower() == "true",
                             # files written before the modulus could be tuned have no young_mpa
                             "young_mpa": float(r["young_mpa"]) if r.get("young_mpa") else None})
            except (KeyError, ValueError):
                raise InputError(f"{p}: row {len(rows) + 1} is not an evaluation row (columns "
                                 f"{', '.join(EVAL_COLUMNS)}); delete the file to start again") from None
    return rows


def _read_cache(path: Path, young_mpa: float) -> list[dict]:
    """The rows of ``evaluations.csv``; a file written before the ``young_mpa`` column existed
    (its DSTs ran at the config's modulus ``young_mpa``) gets the column, in memory and on disk."""
    rows = read_evaluations(path)
    if not rows or all(r["young_mpa"] is not None for r in rows):
        return rows
    rows = [dict(r, young_mpa=young_mpa if r["young_mpa"] is None else r["young_mpa"]) for r in rows]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(EVAL_COLUMNS))
        w.writeheader()
        w.writerows({k: r.get(k) for k in EVAL_COLUMNS} for r in rows)
    return rows


def _append_row(path: Path, row: dict) -> None:
    new = not path.is_file()
    with path.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(EVAL_COLUMNS))
        if new:
            w.writeheader()
        w.writerow({k: row[k] for k in EVAL_COLUMNS})


def evaluate_envelope(cfg, out_dir: str | Path, friction: float, rolling: float, plan: dict, *,
                      young_mpa: float | None = None, runner: Runner | None = None,
                      bar=None) -> dict:
    """The DSTs of one (friction, rolling[, young_mpa]) on the plan's samples and the
    Mohr-Coulomb fit.

    DSTs already in ``out_dir/evaluations.csv`` are not run again; new ones are appended as
    they finish (run directories ``out_dir/runs/f<friction>_r<rolling>[_E<young>]/d<D>mm_s<seed>/
    soil_<σ>kpa``; ``_E`` when the modulus is given, i.e. tuned). ``young_mpa`` None =
    ``materials.soil.young_mpa``.

    Returns
    -------
    dict
        ``friction``, ``rolling``, ``young_mpa``, ``rows`` (the DSTs), ``fit`` (:func:`fit_mohr_coulomb` of
        every peak), ``n_peak_at_end`` (DSTs whose maximum is at the end of the test: τ was still
        rising, so that value is a lower bound of the peak), ``run_dirs``.
    """
    runner = runner or run_soil_dst
    out = Path(out_dir)
    csv_path = out / "evaluations.csv"
    E0 = float(cfg.materials.soil.young_mpa)
    E = E0 if young_mpa is None else float(young_mpa)
    done = {_key(r["friction"], r["rolling"], r["young_mpa"], r["box_diameter_mm"],
                 r["normal_stress_kpa"], r["seed"]): r for r in _read_cache(csv_path, E0)}
    D, H = plan["box_diameter_mm"], plan["height_mm"]
    ecfg = _box_cfg(cfg, D, H, friction, rolling, E)
    name = f"f{friction:.4f}_r{rolling:.4f}" + ("" if young_mpa is None else f"_E{E:.3f}")
    jobs, run_dirs = [], []
    for seed in plan["seeds"]:
        for sigma in plan["normal_stresses_kpa"]:
            rd = out / "runs" / name / f"d{D:g}mm_s{seed}" / f"soil_{sigma:g}kpa"
            run_dirs.append(rd)
            jobs.append((seed, sigma, rd, _key(friction, rolling, E, D, sigma, seed)))
    todo = [j for j in jobs if j[3] not in done]
    # samples first (serially: one build per seed, reused by every stress and parameter set)
    samples = {seed: soil_sample(cfg, out / "samples", diameter_mm=D, height_mm=H, seed=seed)
               for seed in sorted({j[0] for j in todo})}
    lock = threading.Lock()

    def one(job) -> None:
        seed, sigma, rd, key = job
        t0 = time.time()
        s = runner(samples[seed], rd, ecfg, sigma)
        row = {"friction": float(friction), "rolling": float(rolling), "young_mpa": E,
               "box_diameter_mm": D, "normal_stress_kpa": float(sigma),
               "peak_kpa": float(s["peak_shear_stress_kpa"]),
               "disp_at_peak_mm": float(s["shear_disp_at_peak_mm"]), "seed": int(seed),
               "wall_s": round(time.time() - t0, 2),
               "peak_at_end": bool(s.get("peak_at_end", False)),
               "status": s.get("status", "ok"),
               "run_dir": str(rd.relative_to(out)) if rd.is_relative_to(out) else str(rd)}
        with lock:
            _append_row(csv_path, row)
            done[key] = row
            if bar is not None:
                bar.update(1)
        _log.info("DST f=%.4f r=%.4f E=%g MPa D=%g mm seed %d, %g kPa: peak %.1f kPa at %.2f mm%s "
                  "(%.0f s)", friction, rolling, E, D, seed, sigma, row["peak_kpa"],
                  row["disp_at_peak_mm"], " (still rising at the end)"
                  if row["peak_at_end"] else "", row["wall_s"])

    if bar is not None:
        bar.update(len(jobs) - len(todo))
    workers = max(1, min(int(plan.get("workers", 1)), len(todo) or 1))
    if workers == 1:
        for job in todo:
            one(job)
    else:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            for fut in [pool.submit(one, job) for job in todo]:
                fut.result()      # re-raises a DST's error (the finished rows are kept)
    rows = [done[j[3]] for j in jobs]
    sig = [r["normal_stress_kpa"] for r in rows]
    tau = [r["peak_kpa"] for r in rows]
    fit = fit_mohr_coulomb(sig, tau, confidence=cfg.post.confidence)
    return {"friction": float(friction), "rolling": float(rolling), "young_mpa": E, "rows": rows,
            "fit": fit,
            "n_peak_at_end": int(sum(bool(r["peak_at_end"]) for r in rows)), "run_dirs": run_dirs}


# --------------------------------------------------------------------------- outputs
def soil_calibration_yaml(cfg, best: dict, result: dict, plan: dict, n_dst: int) -> dict:
    """The calibrated soil section (``soil:`` as in ``materials``) and its ``calibration`` record."""
    import datetime as _dt

    s = cfg.materials.soil
    fit = best["fit"]
    tgt, tol = plan["target"], plan["tol"]
    return {
        "soil": {"density_kg_m3": s.density_kg_m3, "damping": s.damping,
                 "young_mpa": round(best["young_mpa"], 6),
                 "poisson": s.poisson, "friction": round(best["friction"], 6),
                 "rolling": round(best["rolling"], 6), "bond_tensile_mpa": 0.0,
                 "bond_shear_mpa": 0.0},
        "calibration": {
            "test": "soil_dst", "tuned": list(plan["parameters"]),
            "target": {"cohesion_kpa": tgt[0], "friction_deg": tgt[1],
                       "cohesion_tol_kpa": tol[0], "friction_tol_deg": tol[1]},
            "achieved": {**fit_fields(fit, best["n_peak_at_end"]),
                         "converged": bool(result["converged"]), "reason": result["reason"]},
            "box_diameter_mm": plan["box_diameter_mm"], "height_mm": plan["height_mm"],
            "normal_stresses_kpa": plan["normal_stresses_kpa"], "seeds": plan["seeds"],
            # what the calibration holds for (calibration_overlay refuses another soil radius)
            "soil_radius_mm": [float(r) for r in cfg.soil.radius_mm],
            "inertial_number": float(cfg.dst.inertial_number),
            "shear_strain": float(cfg.dst.shear_strain),
            "quick": plan["quick"], "evaluations": int(result["evaluations"]), "dst_runs": n_dst,
            "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "srmyade_version": software_versions()["srmyade"]},
    }


def _ci(fit: dict, lo: str, hi: str):
    return None if fit[lo] is None else [round(fit[lo], 3), round(fit[hi], 3)]


def fit_fields(fit: dict, n_peak_at_end: int) -> dict:
    """A Mohr-Coulomb ``fit`` as a calibration file records it: ``cohesion_kpa``,
    ``friction_deg``, their 95 % intervals (``cohesion_ci_kpa``, ``friction_ci_deg``), ``r2``
    and ``n_peak_at_end``, rounded."""
    return {"cohesion_kpa": round(float(fit["cohesion_kpa"]), 3),
            "friction_deg": round(float(fit["friction_angle_deg"]), 3),
            "cohesion_ci_kpa": _ci(fit, "cohesion_ci_low_kpa", "cohesion_ci_high_kpa"),
            "friction_ci_deg": _ci(fit, "friction_angle_ci_low_deg", "friction_angle_ci_high_deg"),
            "r2": round(float(fit["r2"]), 4), "n_peak_at_end": int(n_peak_at_end)}


def plot_calibration(path: str | Path, best: dict, *, target: tuple[float, float],
                     paper_dem: tuple[float, float], dpi: int = 150, title: str = "") -> Path:
    """``calibration.png`` like Fig. 15a: τ–δ and δv–δh of the best parameter set (one curve per
    normal stress; the first seed) and its peaks and envelope against the lab line."""
    from srmyade.post.parse import read_run
    from srmyade.post.plots import _plt, _save, stress_colours

    plt = _plt()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.4))
    stresses = sorted({r["normal_stress_kpa"] for r in best["rows"]})
    col = stress_colours(stresses)
    seed0 = best["rows"][0]["seed"] if best["rows"] else None
    for r, rd in zip(best["rows"], best["run_dirs"]):
        if r["seed"] != seed0 or not (Path(rd) / "timeseries.csv").is_file():
            continue
        ts = read_run(rd).timeseries
        c = col[r["normal_stress_kpa"]]
        ax[0].plot(ts["shear_disp_mm"], ts["shear_stress_kpa"], color=c,
                   label=f"σ = {r['normal_stress_kpa']:g} kPa")
        ax[0].plot(r["disp_at_peak_mm"], r["peak_kpa"], "o" if not r["peak_at_end"] else "x",
                   color=c, ms=6)
        ax[1].plot(ts["shear_disp_mm"], ts["vertical_disp_mm"], color=c)
    ax[0].set_xlabel("shear displacement δh (mm)")
    ax[0].set_ylabel("shear stress τ (kPa)")
    ax[0].set_title("τ–δ (o peak, x still rising at the end)")
    if ax[0].lines:
        ax[0].legend(fontsize=8)
    ax[1].axhline(0, color="0.5", lw=0.8)
    ax[1].set_xlabel("shear displacement δh (mm)")
    ax[1].set_ylabel("vertical displacement δv (mm, + dilation)")
    ax[1].set_title("δv–δh")
    fit = best["fit"]
    s = np.array([r["normal_stress_kpa"] for r in best["rows"]])
    t = np.array([r["peak_kpa"] for r in best["rows"]])
    ax[2].plot(s, t, "o", color="k", label="DEM peaks")
    xs = np.linspace(0, 1.1 * max(s.max(), 500.0), 50)
    ax[2].plot(xs, fit["cohesion_kpa"] + xs * fit["tan_phi"], "k-",
               label=f"DEM c = {fit['cohesion_kpa']:.1f} kPa, φ = {fit['friction_angle_deg']:.1f}°")
    ax[2].plot(xs, target[0] + xs * math.tan(math.radians(target[1])), "r--",
               label=f"lab c = {target[0]:g} kPa, φ = {target[1]:g}°")
    ax[2].plot(xs, paper_dem[0] + xs * math.tan(math.radians(paper_dem[1])), ":", color="tab:blue",
               label=f"paper DEM c = {paper_dem[0]:g} kPa, φ = {paper_dem[1]:g}°")
    ax[2].set_xlabel("normal stress σ (kPa)")
    ax[2].set_ylabel("peak shear stress τ (kPa)")
    ax[2].set_title(f"envelope (friction {best['friction']:.3f}, rolling {best['rolling']:.3f}, "
                    f"E* {best['young_mpa']:g} MPa)")
    ax[2].legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95) if title else (0, 0, 1, 1))
    return _save(fig, Path(path), dpi)


# --------------------------------------------------------------------------- the calibration
def _soil_point(cfg, plan: dict, x) -> dict:
    """The tuner's ``x`` as :func:`evaluate_envelope`'s soil arguments: the friction and the
    second parameter from ``x``, the other coefficient from ``materials.soil``
    (``young_mpa`` None = not tuned: the run directories keep their older names)."""
    f_, v = round(float(x[0]), _KEY_DIGITS), round(float(x[1]), _KEY_DIGITS)
    if plan["parameters"][1] == "young_mpa":
        return {"friction": f_, "rolling": float(cfg.materials.soil.rolling), "young_mpa": v}
    return {"friction": f_, "rolling": v, "young_mpa": None}


def _xkey(x) -> tuple:
    return round(float(x[0]), _KEY_DIGITS), round(float(x[1]), _KEY_DIGITS)


def calibrate_soil(cfg, out_dir: str | Path, *, quick: bool = False, runner: Runner | None = None,
                   log: Callable[[str], None] | None = None) -> dict:
    """Tune the soil friction and the rolling resistance (or, with ``calibrate_soil.
    second_parameter: young_mpa``, the contact modulus E*) to the lab's c and phi (Section 4.3.1).

    Parameters
    ----------
    cfg : Config
        ``calibrate_soil`` (box, tuned pair, ranges, tolerances, budget), ``materials.soil``
        (start, and the coefficient not tuned, density, damping), ``soil.radius_mm``, ``dst`` numerics,
        ``paper.soil_lab_*`` (the target).
    out_dir : path
        Receives ``soil_calibration.yaml``, ``evaluations.csv``, ``summary.json``,
        ``calibration.png``, ``samples/`` and ``runs/``. Re-running on the same directory
        continues: DSTs listed in ``evaluations.csv`` are not run again.
    quick : bool
        ``calibrate_soil.quick_*``: a 10-diameter box, three stresses, a few evaluations (CI).
    runner : callable, optional
        ``(sample_dir, run_dir, cfg, normal_stress_kpa) -> summary``; default
        :func:`run_soil_dst` (YADE). Tests pass a synthetic one.
    log : callable, optional
        One line per evaluation (default: the logger).

    Returns
    -------
    dict
        The ``summary.json`` content.
    """
    t0 = time.time()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    from srmyade.calibrate.soil_verify import verdict, verification_plan, verification_record, verified

    plan = calibration_plan(cfg, quick=quick)
    log = log or _log.info
    c = cfg.calibrate_soil
    vplan = verification_plan(cfg, plan, c.quick_verify_box_diameter_mm if quick
                              else c.verify_box_diameter_mm, warn=lambda m: log(f"warning: {m}"))
    envelopes: dict[tuple, dict] = {}
    n_stress = len(plan["normal_stresses_kpa"])
    n_dst = n_stress * (plan["max_evaluations"] * len(plan["seeds"])
                        + (len(vplan["seeds"]) if vplan is not None else 0))
    with progress(total=n_dst, desc="soil calibration DSTs", unit="DST") as bar:
        def evaluate(x: np.ndarray) -> tuple[float, float]:
            env = evaluate_envelope(cfg, out, plan=plan, runner=runner, bar=bar,
                                    **_soil_point(cfg, plan, x))
            envelopes[_xkey(x)] = env
            fit = env["fit"]
            if env["n_peak_at_end"]:
                log(f"  {env['n_peak_at_end']} of {len(env['rows'])} DSTs still rising at the end "
                    "(their end value is used as the peak)")
            return fit["cohesion_kpa"], fit["friction_angle_deg"]

        result = tune(evaluate, target=plan["target"], tol=plan["tol"], start=plan["start"],
                      step=plan["step"], bounds=plan["bounds"],
                      max_evaluations=plan["max_evaluations"], trust_radius=plan["trust_radius"],
                      log=log)
        best = envelopes[_xkey(result["best"]["x"])]
        ver = None
        if vplan is not None and not result["converged"]:
            log(f"not verified on the {vplan['box_diameter_mm']:g} mm box: the calibration did not "
                f"reach its target ({result['reason']})")
        elif vplan is not None:     # the best set on the wider box, same seeds and stresses
            log(f"verifying friction {best['friction']:.4f}, rolling {best['rolling']:.4f}, "
                f"E* {best['young_mpa']:g} MPa on the {vplan['box_diameter_mm']:g} mm box")
            venv = evaluate_envelope(cfg, out, plan=vplan, runner=runner, bar=bar,
                                     **_soil_point(cfg, plan, result["best"]["x"]))
            ver = verification_record(venv, vplan, plan)
            log(f"verification on the {vplan['box_diameter_mm']:g} mm box: {verdict(ver)}")
    rows = [r for r in read_evaluations(out / "evaluations.csv")
            if r["box_diameter_mm"] == plan["box_diameter_mm"]]
    import yaml

    doc = soil_calibration_yaml(cfg, best, result, plan, len(rows))
    if ver is not None:
        doc["verification"] = ver
    (out / "soil_calibration.yaml").write_text(
        "# srmyade calibrate soil: the calibrated soil section of the `calibrated` materials "
        "profile\n" + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    paper_dem = (cfg.paper.soil_dem_cohesion_kpa, cfg.paper.soil_dem_friction_deg)
    plot_calibration(out / "calibration.png", best, target=plan["target"], paper_dem=paper_dem,
                     dpi=cfg.post.dpi,
                     title=f"calibration box {plan['box_diameter_mm']:g} mm "
                           f"({plan['box_diameters']:.1f} soil-ball diameters)")
    if ver is None:
        (out / "verification.png").unlink(missing_ok=True)   # an earlier run's
    else:
        plot_calibration(out / "verification.png", venv, target=plan["target"],
                         paper_dem=paper_dem, dpi=cfg.post.dpi,
                         title=f"verification box {vplan['box_diameter_mm']:g} mm "
                               f"({vplan['box_diameters']:.1f} diameters, {ver['width_ratio']:.2f}x "
                               f"the calibration box): {verdict(ver)}")
    fit = best["fit"]
    summary = provenance(
        cfg, stage="calibrate_soil", quick=plan["quick"],
        target={"cohesion_kpa": plan["target"][0], "friction_deg": plan["target"][1],
                "cohesion_tol_kpa": plan["tol"][0], "friction_tol_deg": plan["tol"][1]},
        achieved={"cohesion_kpa": fit["cohesion_kpa"], "friction_deg": fit["friction_angle_deg"],
                  "cohesion_ci_kpa": _ci(fit, "cohesion_ci_low_kpa", "cohesion_ci_high_kpa"),
                  "friction_ci_deg": _ci(fit, "friction_angle_ci_low_deg",
                                         "friction_angle_ci_high_deg"),
                  "r2": fit["r2"], "confidence": fit["confidence"],
                  "friction": best["friction"], "rolling": best["rolling"],
                  "young_mpa": best["young_mpa"], "n_peak_at_end": best["n_peak_at_end"],
                  "peaks": [{k: r[k] for k in ("normal_stress_kpa", "seed", "peak_kpa",
                                               "disp_at_peak_mm", "peak_at_end")}
                            for r in best["rows"]]},
        paper_dem={"cohesion_kpa": paper_dem[0], "friction_deg": paper_dem[1]},
        converged=result["converged"], reason=result["reason"],
        tuned=list(plan["parameters"]),
        range_tried=dict(zip(plan["parameters"], result["range_tried"])),
        bounds=dict(zip(plan["parameters"], result["bounds"])),
        box={"diameter_mm": plan["box_diameter_mm"], "height_mm": plan["height_mm"],
             "soil_ball_diameters": plan["box_diameters"], "soil_radius_mm": cfg.soil.radius_mm},
        normal_stresses_kpa=plan["normal_stresses_kpa"], seeds=plan["seeds"],
        evaluations=[{**{k: v for k, v in _soil_point(cfg, plan, h["x"]).items() if v is not None},
                      "cohesion_kpa": h["y"][0], "friction_deg": h["y"][1],
                      "distance_tol": h["distance"], "kind": h["kind"]}
                     for h in result["history"]],
        model_predicted_at_last_step=result["predicted"],
        dst_runs=len(rows), dst_wall_s_total=float(sum(r["wall_s"] for r in rows)),
        verification=ver, verified=verified(ver),
        wall_time_s=time.time() - t0)
    write_json(out / "summary.json", summary)
    return summary
