"""``generate``: a gradation of random blocks with their fractures, written to a directory.

Work is split into tasks whose random streams are derived from the master seed
(``SeedSequence(seed, spawn_key=(stage, class, batch))``) and whose number does
not depend on the worker count, so the output is the same for any ``jobs``.
"""
from __future__ import annotations

import math
import multiprocessing as mp
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from srmyade.errors import InputError, SrmyadeError
from srmyade.generate.blocks import (
    BatchSpec,
    GenerationImpossible,
    LibraryGrid,
    _stats_line,
    draw_block_candidates,
    generate_class_batch,
    grid_shape_stats,
    library_grid,
    merge_stats,
    new_stats,
)
from srmyade.generate.bounds import BlockBounds, bounds_from_config, fit_bounds_from_library
from srmyade.generate.fractures import (
    PlacementError,
    fracture_count,
    fracture_rotation,
    orientation_axes,
    place_fractures,
    sample_fracture_sizes,
    sample_orientations,
)
from srmyade.generate.gradation import PowerLaw, box_volume_mm3, class_volumes_mm3, fit_power_exponent
from srmyade.generate.io import GeneratedSet
from srmyade.progress import get_logger, progress

__all__ = ["generate_set", "class_size_laws", "fracture_block", "STAGE_BLOCKS", "STAGE_FRACTURES",
           "STAGE_PILOT"]

_log = get_logger("generate")
STAGE_PILOT, STAGE_BLOCKS, STAGE_FRACTURES = 0, 1, 2
_FRACTURE_CHUNK = 16
_MAX_FRACTURE_REDRAWS = 10

# worker-process state (set once per worker by the pool initialiser)
_CTX: dict[str, Any] = {}


def _init_worker(ctx: dict) -> None:
    _CTX.clear()
    _CTX.update(ctx)


def _batch_task(spec: BatchSpec) -> dict:
    return generate_class_batch(spec, _CTX["grid"], _CTX["bounds"])


def _fracture_task(payloads: list[dict]) -> list[dict]:
    return [fracture_block(p, _CTX["fcfg"], _CTX["seed"]) for p in payloads]


class _Runner:
    """Runs tasks in order, in-process (jobs = 1) or on a process pool."""

    def __init__(self, jobs: int, ctx: dict):
        self.jobs = max(1, int(jobs))
        self.pool = None
        if self.jobs > 1:
            method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
            self.pool = ProcessPoolExecutor(self.jobs, mp_context=mp.get_context(method),
                                            initializer=_init_worker, initargs=(ctx,))
        else:
            _init_worker(ctx)

    def map(self, fn: Callable, items: list, on_result: Callable | None = None) -> list:
        if self.pool is None:
            out = []
            for it in items:
                out.append(fn(it))
                if on_result:
                    on_result(out[-1])
            return out
        futs = [self.pool.submit(fn, it) for it in items]
        out = []
        try:
            for fu in futs:
                out.append(fu.result())
                if on_result:
                    on_result(out[-1])
        except BaseException:
            for fu in futs:
                fu.cancel()
            raise
        return out

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None


def _shape_factor(grid: LibraryGrid, bounds: BlockBounds, cls, gcfg, seed: int, ci: int) -> dict:
    """Mean V / l_b^3 of pre-check-passing candidates of a class (grid only, no SH work)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(STAGE_PILOT, ci)))
    n = gcfg.pilot_candidates
    cand = draw_block_candidates(grid, rng, n, n_per_draw=gcfg.n_per_draw, alpha=gcfg.dirichlet_alpha)
    D = rng.uniform(cls.d_min_mm, cls.d_max_mm, n)
    factors, passed = [], 0
    for j in range(n):
        g = grid_shape_stats(cand["radii"][j], grid)
        c = g["volume"] / g["lb"] ** 3
        if bounds.shape_reason(D[j], D[j] * g["la"] / g["lb"], D[j] * g["lc"] / g["lb"],
                               g["sphericity"]) is None:
            factors.append(c)
            passed += 1
    if not factors:  # nothing passes: the batches will raise with full statistics
        return {"shape_factor": float("nan"), "pilot_pass_rate": 0.0}
    return {"shape_factor": float(np.mean(factors)), "pilot_pass_rate": passed / n}


def class_size_laws(cfg, grid: LibraryGrid, bounds: BlockBounds, seed: int) -> list[dict]:
    """Per class: target volume, shape factor, fitted exponent b and expected count.

    Notes
    -----
    With a paper count, ``b`` solves ``c * E[D^3] = V_class / count`` (``c`` = mean V/D^3 of
    shapes passing the Eq. 1/3 rules, measured on a pilot sample of grid candidates); without
    one, ``b = generation.size_law_exponent``; with ``size_law: uniform``, ``b = 0``.
    """
    gcfg = cfg.generation
    vols = class_volumes_mm3(gcfg.gradation, box_volume_mm3(cfg.box.diameter_mm, cfg.box.height_mm))
    out = []
    for ci, (cls, vol) in enumerate(zip(gcfg.gradation, vols)):
        pil = _shape_factor(grid, bounds, cls, gcfg, seed, ci)
        c = pil["shape_factor"] if math.isfinite(pil["shape_factor"]) else 0.5
        exact = True
        if gcfg.size_law == "uniform":
            b = 0.0
        elif cls.count:
            b, exact = fit_power_exponent(cls.d_min_mm, cls.d_max_mm, vol / cls.count, c)
            if not exact:
                _log.warning("class %s-%s mm: mean volume %.4g mm3 (Table count %d) is out of reach "
                             "of shapes with V/D^3 = %.3f; using b = %g", cls.d_min_mm, cls.d_max_mm,
                             vol / cls.count, cls.count, c, b)
        else:
            b = gcfg.size_law_exponent
        law = PowerLaw(cls.d_min_mm, cls.d_max_mm, b)
        mean_v = c * law.moment(3.0)
        out.append({"class_index": ci, "d_min_mm": cls.d_min_mm, "d_max_mm": cls.d_max_mm,
                    "vbp_pct": cls.vbp_pct, "target_volume_mm3": float(vol),
                    "paper_count": cls.count, "b": float(b), "b_exact": bool(exact),
                    "shape_factor": float(c), "pilot_pass_rate": pil["pilot_pass_rate"],
                    "expected_mean_volume_mm3": float(mean_v),
                    "expected_count": float(vol / mean_v)})
    return out


def fracture_block(p: dict, fcfg, seed: int) -> dict:
    """Fractures of one block: Eq. 18 count, sizes, orientations, placement inside the block.

    Parameters
    ----------
    p : dict
        ``k`` (block index), ``coeffs`` (unit shape), ``scale_mm``, ``volume_mm3``, ``axes``
        (principal axes, rows long/inter/short, SH frame), ``bounds_unit`` ((2, 3) box of the
        unit shape).
    fcfg : FractureConfig
    seed : int
        Master seed; the block's stream is ``SeedSequence(seed, spawn_key=(2, k))``.

    Returns
    -------
    dict with ``k``, ``sizes_mm (n, 3)``, ``theta_deg``, ``gamma_deg``, ``rotation (n, 3, 3)``,
    ``centre_m (n, 3)``, ``tries``, ``redrawn_sizes``, ``redrawn_for_placement``.
    """
    from srmyade.sh import contains

    cpu0 = time.process_time()
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(STAGE_FRACTURES, int(p["k"]))))
    nf = int(fracture_count([p["volume_mm3"]], fcfg.frequency_per_mm3)[0])
    coeffs, s = p["coeffs"], float(p["scale_mm"])
    basis = np.asarray(p["axes"])[::-1].T          # columns: short (x), inter (y), long (z)
    if np.linalg.det(basis) < 0:
        basis[:, 0] *= -1.0
    inside = lambda pts: contains(coeffs, pts)  # noqa: E731
    sizes = np.empty((nf, 3))
    ang = np.empty((nf, 2))
    rot = np.empty((nf, 3, 3))
    cen = np.empty((nf, 3))
    tries = np.zeros(nf, dtype=np.int64)
    redrawn_sizes = 0
    redrawn_place = 0
    for i in range(nf):
        for _attempt in range(_MAX_FRACTURE_REDRAWS + 1):
            sz, st = sample_fracture_sizes(1, fcfg, rng)
            redrawn_sizes += st["redrawn"]
            a = sample_orientations(1, fcfg, rng)
            spin = rng.uniform(0.0, 2.0 * np.pi, 1)
            R = basis @ fracture_rotation(orientation_axes(a[:, 0], a[:, 1]), spin)[0]
            try:
                c, t = place_fractures(0.5 * sz / s, R[None], inside, tuple(p["bounds_unit"]), rng,
                                       max_tries=fcfg.max_placement_tries)
            except PlacementError:
                redrawn_place += 1
                tries[i] += fcfg.max_placement_tries
                continue
            sizes[i], ang[i], rot[i], cen[i] = sz[0], a[0], R, c[0] * s / 1000.0
            tries[i] += int(t[0])
            break
        else:
            raise SrmyadeError(
                f"block {p['k']} (volume {p['volume_mm3']:.0f} mm3): a fracture found no position "
                f"inside the block after {_MAX_FRACTURE_REDRAWS + 1} size draws x "
                f"{fcfg.max_placement_tries} positions; fractures are too large for the blocks of "
                "fractures.block_size_range_mm (narrow the range or the l_fa law)")
    return {"k": int(p["k"]), "sizes_mm": sizes, "theta_deg": ang[:, 0], "gamma_deg": ang[:, 1],
            "rotation": rot, "centre_m": cen, "tries": tries, "redrawn_sizes": redrawn_sizes,
            "redrawn_for_placement": redrawn_place, "cpu_s": time.process_time() - cpu0}


def _check_inputs(cfg, library) -> None:
    for name in ("coeffs", "D_mm"):
        if not hasattr(library, name):
            raise InputError(f"library has no {name!r}: pass a srmyade.sh.Library "
                             "(srmyade.sh.load_library)")
    K = int(np.shape(library.coeffs)[0])
    if K == 0:
        raise InputError("the library is empty; fit or import some blocks first (srmyade sh fit)")
    if cfg.generation.n_per_draw > K:
        raise InputError(f"generation.n_per_draw = {cfg.generation.n_per_draw} exceeds the library "
                         f"size ({K}); lower it or use a larger library")
    D = np.asarray(library.D_mm, dtype=float)
    if D.shape != (K,) or not np.all(np.isfinite(D) & (D > 0)):
        raise InputError("library.D_mm must hold one positive size per entry")


def generate_set(cfg, library, *, seed: int | None = None, jobs: int | None = None,
                 precheck: bool = True) -> tuple[GeneratedSet, list[dict], dict]:
    """Generate blocks and fractures in memory (see :func:`srmyade.generate.generate`).

    Returns
    -------
    gs : GeneratedSet
    block_rows : list of dict
        Per block: real-size descriptors, class, D', library entries and weights.
    summary : dict
        Acceptance statistics, size laws, counts and timings.
    """
    import json

    from srmyade.config import config_to_dict
    from srmyade.sh.conventions import truncate

    _check_inputs(cfg, library)
    seed = int(cfg.seed if seed is None else seed)
    gcfg, fcfg = cfg.generation, cfg.fractures
    jobs = int(gcfg.jobs if jobs is None else jobs)
    t_start = time.perf_counter()
    degree = int(cfg.sh.degree)
    coeffs = truncate(np.asarray(library.coeffs), degree)
    if cfg.bounds.fit_from_library:
        if getattr(library, "descriptors", None) is None:
            raise InputError("bounds.fit_from_library needs library descriptors (library.csv)")
        bounds = fit_bounds_from_library(library.descriptors, cfg.bounds)
    else:
        bounds = bounds_from_config(cfg.bounds)
    for ci, cls in enumerate(gcfg.gradation):
        bounds.check_class(cls.d_min_mm, cls.d_max_mm, f"generation.gradation[{ci}]")

    t0 = time.perf_counter()
    grid = library_grid(coeffs, np.asarray(library.D_mm, dtype=float), gcfg.grid_lmax)
    laws = class_size_laws(cfg, grid, bounds, seed)
    t_pilot = time.perf_counter() - t0

    ctx = {"grid": grid, "bounds": bounds, "fcfg": fcfg, "seed": seed}
    runner = _Runner(jobs, ctx)
    B = int(gcfg.batch_size)
    per_class: list[list[dict]] = [[] for _ in laws]
    stats = [new_stats() for _ in laws]
    next_batch = [0] * len(laws)
    done = [False] * len(laws)
    discarded = [0] * len(laws)
    total_est = int(sum(math.ceil(l["expected_count"]) for l in laws))
    t0 = time.perf_counter()
    try:
        with progress(total=total_est, desc="blocks", unit="block") as bar:
            while not all(done):
                specs = []
                for ci, law in enumerate(laws):
                    if done[ci]:
                        continue
                    have = sum(b["descriptors"]["volume_mm3"] for b in per_class[ci])
                    mean_v = (have / len(per_class[ci]) if per_class[ci]
                              else law["expected_mean_volume_mm3"])
                    need = max(law["target_volume_mm3"] - have, 0.0) / mean_v
                    total = math.ceil(1.05 * need + 1)
                    n_batches = max(1, math.ceil(total / B))
                    for size in np.diff(np.linspace(0, total, n_batches + 1).round().astype(int)):
                        specs.append(BatchSpec(
                            ci, next_batch[ci], law["d_min_mm"], law["d_max_mm"], law["b"],
                            int(max(size, 1)), seed,
                            (STAGE_BLOCKS, ci, next_batch[ci]), gcfg.n_per_draw, gcfg.dirichlet_alpha,
                            gcfg.max_candidates_per_block, gcfg.precheck_margin,
                            cfg.morphology.roundness_neighbourhood, cfg.morphology.form_threshold,
                            precheck, gcfg.rins_lmax))
                        next_batch[ci] += 1
                results = runner.map(_batch_task, specs, lambda r: bar.update(len(r["blocks"])))
                for r in results:
                    per_class[r["class_index"]].extend(r["blocks"])
                    stats[r["class_index"]] = merge_stats(stats[r["class_index"]], r["stats"])
                for ci, law in enumerate(laws):
                    vols = np.cumsum([b["descriptors"]["volume_mm3"] for b in per_class[ci]])
                    hit = np.flatnonzero(vols >= law["target_volume_mm3"])
                    if hit.size:
                        discarded[ci] = len(per_class[ci]) - (hit[0] + 1)
                        per_class[ci] = per_class[ci][:hit[0] + 1]
                        done[ci] = True
        t_blocks = time.perf_counter() - t0

        blocks = [b for cl in per_class for b in cl]
        K = len(blocks)
        lo, hi = fcfg.block_size_range_mm
        payloads = [{"k": k, "coeffs": b["coeffs"], "scale_mm": b["scale_mm"],
                     "volume_mm3": b["descriptors"]["volume_mm3"], "axes": b["axes"],
                     "bounds_unit": b["bounds_unit"]}
                    for k, b in enumerate(blocks) if fcfg.enabled and lo <= b["D_mm"] <= hi]
        t0 = time.perf_counter()
        chunks = [payloads[i:i + _FRACTURE_CHUNK] for i in range(0, len(payloads), _FRACTURE_CHUNK)]
        with progress(total=len(payloads), desc="fractures", unit="block") as bar:
            fres = [x for ch in runner.map(_fracture_task, chunks, lambda r: bar.update(len(r)))
                    for x in ch]
        t_frac = time.perf_counter() - t0
    except GenerationImpossible as exc:
        raise GenerationImpossible(f"{exc}", exc.stats) from None
    finally:
        runner.close()

    n = cfg.sh.degree + 1
    def cat(key, shape, dtype=float):
        parts = [r[key] for r in fres if len(r[key])]
        return np.concatenate(parts).astype(dtype) if parts else np.zeros((0,) + shape, dtype)

    gs = GeneratedSet(
        block_coeffs=np.array([b["coeffs"] for b in blocks]).reshape(K, 2, n, n).astype(np.complex128),
        block_scale=np.array([b["scale_mm"] / 1000.0 for b in blocks]),
        block_D_mm=np.array([b["D_mm"] for b in blocks]),
        block_volume_mm3=np.array([b["descriptors"]["volume_mm3"] for b in blocks]),
        block_class=np.array([b["class_index"] for b in blocks], dtype=np.int64),
        frac_block=np.concatenate([np.full(len(r["theta_deg"]), r["k"], np.int64) for r in fres])
        if fres else np.zeros(0, np.int64),
        frac_center=cat("centre_m", (3,)),
        frac_half_extents=0.5e-3 * cat("sizes_mm", (3,)),
        frac_rotation=cat("rotation", (3, 3)),
        frac_theta_deg=cat("theta_deg", ()),
        frac_gamma_deg=cat("gamma_deg", ()),
        degree=degree,
        config_json=json.dumps(config_to_dict(cfg)),
        block_axes=np.array([b["axes"] for b in blocks]).reshape(K, 3, 3),
        seed=seed)

    nfr = gs.n_fractures_per_block()
    rows = []
    for k, b in enumerate(blocks):
        d = b["descriptors"]
        row = {"block_id": k, **{c: d.get(c) for c in ("D_mm", "la_mm", "lb_mm", "lc_mm", "EI", "FI",
                                                     "form", "volume_mm3", "surface_mm2",
                                                     "sphericity", "roundness")},
               "n_fractures": int(nfr[k]), "class": b["class_index"], "D_prime_mm": b["D_prime_mm"],
               "scale_mm": b["scale_mm"], "r_ins_mm": d.get("r_ins_mm"),
               "library_entries": ";".join(str(int(i)) for i in b["index"]),
               "weights": ";".join(f"{w:.6f}" for w in b["weights"])}
        rows.append(row)

    all_stats = new_stats()
    classes = []
    for ci, law in enumerate(laws):
        st = stats[ci]
        all_stats = merge_stats(all_stats, st)
        vol = float(sum(b["descriptors"]["volume_mm3"] for b in per_class[ci]))
        cnt = len(per_class[ci])
        classes.append({**law, "generated_count": cnt, "generated_volume_mm3": vol,
                        "accepted_beyond_target_discarded": discarded[ci],
                        "count_ratio_to_paper": (cnt / law["paper_count"]) if law["paper_count"] else None,
                        "largest_block_mm3": float(max((b["descriptors"]["volume_mm3"]
                                                        for b in per_class[ci]), default=0.0)),
                        "acceptance": _acceptance(st)})
    summary = {
        "seed": seed, "jobs": jobs, "n_blocks": K, "n_fractures": gs.n_fractures,
        "paper_n_blocks": cfg.paper.n_blocks, "paper_n_fractures": cfg.paper.n_fractures,
        "bounds": bounds.as_dict(), "classes": classes, "acceptance": _acceptance(all_stats),
        "fractures": {
            "enabled": fcfg.enabled, "blocks_in_range": len(payloads),
            "blocks_skipped_out_of_range": K - len(payloads),
            "total": gs.n_fractures,
            "size_redraws_empty_band": int(sum(r["redrawn_sizes"] for r in fres)),
            "redrawn_for_placement": int(sum(r["redrawn_for_placement"] for r in fres)),
            "cpu_s": float(sum(r["cpu_s"] for r in fres)),
            "mean_position_tries": float(np.mean(np.concatenate([r["tries"] for r in fres])))
            if gs.n_fractures else 0.0},
        "timing_s": {"library_grid_and_pilot": t_pilot, "blocks": t_blocks, "fractures": t_frac,
                     "total": time.perf_counter() - t_start},
        "skips": {"roundness_computed": bounds.use_roundness,
                  "roundness_evaluations": all_stats["roundness_evaluations"],
                  "descriptors_skipped_after_roundness_rejection": all_stats["final_reject_roundness"],
                  "precheck_rejections_without_sh_work": all_stats["precheck_rejected"]},
    }
    return gs, rows, summary


def _acceptance(st: dict) -> dict:
    c = st.get("candidates", 0)
    out = {k: st[k] for k in sorted(st)}
    out["acceptance_rate"] = (st.get("accepted", 0) / c) if c else None
    out["summary"] = _stats_line(st)
    return out


def generate(cfg, library, out_dir, *, seed: int | None = None, jobs: int | None = None,
             plots: bool = True) -> GeneratedSet:
    """Generate the blocks of a gradation and their fractures; write them to ``out_dir``.

    Parameters
    ----------
    cfg : srmyade.config.Config
        Uses ``cfg.generation`` (gradation, weights, workers), ``cfg.bounds`` (Eqs. 1, 3, 6),
        ``cfg.fractures`` (Eqs. 7-11, 18-19), ``cfg.box`` (class volumes), ``cfg.sh.degree``.
    library : srmyade.sh.Library
        Normalised library shapes (``coeffs``, ``D_mm``, ``descriptors``).
    out_dir : str or Path
        Output directory (created).
    seed : int, optional
        Master seed (default ``cfg.seed``). Same seed -> identical output for any ``jobs``.
    jobs : int, optional
        Worker processes (default ``cfg.generation.jobs``).
    plots : bool
        Write the Fig. 14 analogue PNGs.

    Returns
    -------
    GeneratedSet
        Also written: ``generated.npz``, ``blocks.csv``, ``fractures.csv``,
        ``generation_summary.json`` (acceptance rates, size laws, counts, timings, provenance)
        and ``generated_*.png``.

    Raises
    ------
    InputError
        Bad library or a request no block can meet (empty bands over a class).
    GenerationImpossible
        The bounds rejected ``generation.max_candidates_per_block`` candidates in a row; the
        message carries the acceptance statistics.

    Notes
    -----
    Sections 3.1.3-3.2 and Table 2 of Zhang et al. (2021); see ``docs/generate.md``.
    """
    from srmyade.generate.io import save_generated, write_blocks_csv, write_fractures_csv
    from srmyade.provenance import provenance, write_json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    gs, rows, summary = generate_set(cfg, library, seed=seed, jobs=jobs)
    save_generated(out / "generated.npz", gs)
    write_blocks_csv(out / "blocks.csv", rows)
    write_fractures_csv(out / "fractures.csv", gs)
    if plots:
        from srmyade.generate.plots import plot_generated

        t0 = time.perf_counter()
        summary["figures"] = [p.name for p in plot_generated(out, cfg, library, rows, gs, summary)]
        summary["timing_s"]["plots"] = time.perf_counter() - t0
    lib_meta = {"n_entries": int(np.shape(library.coeffs)[0]),
                "names": list(getattr(library, "names", []))[:50],
                "source": str(getattr(library, "metadata", {}).get("source", cfg.sh.library))}
    write_json(out / "generation_summary.json", provenance(cfg, library=lib_meta, **summary))
    _log.info("generated %d blocks and %d fractures in %s", gs.n_blocks, gs.n_fractures, out)
    return gs
