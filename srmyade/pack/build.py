"""``srmyade build``: block ball models -> placement in the box -> soil -> balancing -> files."""
from __future__ import annotations

import multiprocessing as mp
import shutil
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from srmyade.errors import InputError, SrmyadeError
from srmyade.pack.block_balls import BlockBalls, block_balls
from srmyade.pack.placement import balls_outside_cylinder, place_blocks
from srmyade.pack.plots import plot_sample
from srmyade.pack.relax import overlap_stats
from srmyade.pack.sample_io import FORMAT_VERSION, save_sample
from srmyade.pack.shapes import RadialShape
from srmyade.pack.soil import overlap_degree, porosity_curve, soil_fill, union_porosity
from srmyade.pack.template import template_packing
from srmyade.pack.threshold import (PorosityUnreachable, curve_feasibility, plot_threshold_curve,
                                    relaxed_threshold)
from srmyade.progress import get_logger, progress
from srmyade.provenance import provenance, write_json

__all__ = ["build_sample", "build_block_models", "assemble_sample", "BlockSet", "balance_sample"]

_log = get_logger("pack")
_COMPACTIONS = (1.0, 0.97, 0.94, 0.91)


def _seedseq(seed) -> np.random.SeedSequence:
    return seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)


@dataclass
class BlockSet:
    """The blocks to place: ball models (block frame, metres) and their data."""

    models: list[BlockBalls]
    D_mm: np.ndarray
    volume_m3: np.ndarray
    block_class: np.ndarray
    fractures: list  # per block: list of (center, half_extents, rotation), block frame, m


def _block_job(args) -> BlockBalls:
    coeffs, scale, frs, D, vol, p, ss = args
    shape = RadialShape.from_sh(coeffs, scale)
    b = shape.r_max * 1.02
    return block_balls(shape.contains, -np.full(3, b), np.full(3, b), r_max=p["rmax"] * D,
                       r_min=p["rmin"] * p["rmax"] * D, porosity=p["porosity"], fractures=frs,
                       seed=ss, volume=vol, surface_tol=0.01 * D, max_overlap=p["max_overlap"],
                       bond_gap_over_r=p["gap"])


def build_block_models(generated, bb_cfg, *, seed=None, jobs: int | None = None) -> BlockSet:
    """Ball models of every generated block, in parallel over ``bb_cfg.jobs`` processes.

    Parameters
    ----------
    generated : GeneratedSet
        Blocks (unit-volume SH shapes times ``block_scale`` metres) and fractures.
    bb_cfg : BlockBallsConfig
        ``rmax_over_D``, ``rmin_over_rmax``, ``porosity``, ``bond_gap_over_r``,
        ``max_overlap_over_r``, ``jobs``.
    seed : int, optional
        Root seed; block ``k`` uses child ``k`` of ``SeedSequence(seed)``.

    Returns
    -------
    BlockSet
    """
    K = int(generated.n_blocks)
    if K == 0:
        raise InputError("the generated set has no blocks; check generation.gradation")
    p = {"rmax": bb_cfg.rmax_over_D, "rmin": bb_cfg.rmin_over_rmax, "porosity": bb_cfg.porosity,
         "max_overlap": bb_cfg.max_overlap_over_r, "gap": bb_cfg.bond_gap_over_r}
    template_packing(float(bb_cfg.rmin_over_rmax))  # made once, before the workers fork
    seeds = _seedseq(seed).spawn(K)
    fr_of = [[] for _ in range(K)]
    for f in range(int(generated.n_fractures)):
        k = int(generated.frac_block[f])
        fr_of[k].append((generated.frac_center[f], generated.frac_half_extents[f],
                         generated.frac_rotation[f]))
    D = np.asarray(generated.block_D_mm, float) * 1e-3
    vol = np.asarray(generated.block_volume_mm3, float) * 1e-9
    jobs_ = [(generated.block_coeffs[k], float(generated.block_scale[k]), fr_of[k], D[k], vol[k],
              p, seeds[k]) for k in range(K)]
    n_proc = max(1, int(jobs or bb_cfg.jobs))
    models: list[BlockBalls] = []
    with progress(total=K, desc="block ball models", unit="block") as bar:
        if n_proc == 1 or K < 4:
            for a in jobs_:
                models.append(_block_job(a))
                bar.update(1)
        else:
            with mp.get_context("fork").Pool(n_proc) as pool:
                for m in pool.imap(_block_job, jobs_, chunksize=max(1, K // (8 * n_proc))):
                    models.append(m)
                    bar.update(1)
    return BlockSet(models, np.asarray(generated.block_D_mm, float), vol,
                    np.asarray(generated.block_class, int), fr_of)


def _box(cfg):
    return cfg.box.diameter_mm * 1e-3, cfg.box.height_mm * 1e-3, cfg.split_height_mm * 1e-3


def assemble_sample(blocks: BlockSet, cfg, *, seed=None) -> tuple[dict, dict]:
    """Place the blocks, fill with soil, pick the deletion threshold on the porosity after the
    geometric overlap relaxation (the soil positions returned are relaxed); no YADE balancing.

    Returns
    -------
    arrays : dict
        The ``sample.npz`` arrays (SI).
    info : dict
        Counts, VBP, porosity curve and the chosen threshold (for ``sample.json``).

    Raises
    ------
    InputError
        When the target VBP or the target porosity cannot be reached (the message says what
        was reached). For the porosity it is a
        :class:`~srmyade.pack.threshold.PorosityUnreachable` carrying ``curve`` (the rows of
        the porosity curve) and ``runs`` (the relaxations tried).
    """
    Dbox, Hbox, split = _box(cfg)
    v_box = np.pi * 0.25 * Dbox ** 2 * Hbox
    ss_place, ss_soil, ss_relax = _seedseq(seed).spawn(3)
    target_vbp = cfg.sample.vbp_pct / 100.0
    pl = place_blocks([(m.pos, m.radius) for m in blocks.models], blocks.volume_m3,
                      diameter=Dbox, height=Hbox, target_vbp=target_vbp,
                      max_tries=cfg.sample.max_placement_tries, seed=ss_place)
    if pl.vbp < target_vbp - 0.01:
        raise InputError(
            f"random placement reached VBP {100 * pl.vbp:.1f} % of the target "
            f"{cfg.sample.vbp_pct:.1f} % ({len(pl.index)} of {len(blocks.models)} blocks placed, "
            f"{len(pl.failed)} found no free spot in {cfg.sample.max_placement_tries} tries); "
            "lower sample.vbp_pct, raise sample.max_placement_tries, or generate more blocks")
    # ---- block balls in the world
    P, R, own, void, bonds, bonds_i = [], [], [], [], [], []
    fc, fh, fr, fb = [], [], [], []
    off = 0
    for new_k, (k, t, rot) in enumerate(zip(pl.index, pl.pos, pl.rotation)):
        m = blocks.models[k]
        P.append(m.pos @ rot.T + t)
        R.append(m.radius)
        own.append(np.full(m.n, new_k))
        void.append(m.in_void)
        bonds.append(m.bonds + off)
        bonds_i.append(m.bonds_intact + off)
        for c, h, q in blocks.fractures[k]:
            fc.append(rot @ c + t)
            fh.append(h)
            fr.append(rot @ q)
            fb.append(new_k)
        off += m.n
    bpos, brad = np.vstack(P), np.concatenate(R)
    bvoid, bown = np.concatenate(void), np.concatenate(own)
    # ---- soil (Eq. 20 and the threshold of Fig. 13b)
    r_s = np.asarray(cfg.soil.radius_mm, float) * 1e-3
    v_blocks = float(np.sum(4.0 / 3.0 * np.pi * brad[~bvoid] ** 3))
    need = (1.0 - cfg.soil.target_porosity) * v_box - v_blocks
    for compaction in _COMPACTIONS:  # densify the soil start only when the plain fill is short
        spos, srad = soil_fill(Dbox, Hbox, r_s[0], r_s[1], seed=ss_soil, compaction=compaction)
        if np.sum(4.0 / 3.0 * np.pi * srad ** 3) >= need:
            break
    O = overlap_degree(spos, srad, bpos, brad)
    curve = porosity_curve(O, srad, spos, bpos, brad, v_blocks, v_box,
                           sorted(set(list(cfg.soil.overlap_thresholds_pct) + [0.0, 100.0])))
    t_relax = time.time()
    try:
        ch = relaxed_threshold(O, spos, srad, bpos, brad, bown, block_volume_balls=v_blocks,
                               box_volume=v_box, target_porosity=cfg.soil.target_porosity,
                               diameter=Dbox, height=Hbox, block_centres=pl.pos,
                               tol=cfg.sample.max_overlap, max_iter=cfg.sample.relax_max_iter,
                               seed=ss_relax)
    except PorosityUnreachable as e:
        e.curve = curve_feasibility(curve, e.runs)
        raise
    keep = ch.keep
    thr, por = ch.threshold, ch.porosity
    por_union_before = union_porosity(np.vstack([bpos[~bvoid], spos[keep]]),
                                      np.concatenate([brad[~bvoid], srad[keep]]), v_box)
    spos, srad, O = ch.pos, srad[keep], O[keep]
    placed = pl.index
    arrays = {
        "format_version": np.int64(FORMAT_VERSION),
        "ball_pos": np.vstack([bpos, spos]),
        "ball_radius": np.concatenate([brad, srad]),
        "ball_owner": np.concatenate(own + [np.full(len(srad), -1)]).astype(np.int64),
        "ball_in_void": np.concatenate([bvoid, np.zeros(len(srad), bool)]),
        "bonds": np.vstack(bonds).astype(np.int64).reshape(-1, 2),
        "bonds_intact": np.vstack(bonds_i).astype(np.int64).reshape(-1, 2),
        "soil_overlap_degree": O,
        "block_size_mm": blocks.D_mm[placed],
        "block_volume_mm3": blocks.volume_m3[placed] * 1e9,
        "block_class": blocks.block_class[placed].astype(np.int64),
        "block_generated_index": placed.astype(np.int64),
        "block_pos": pl.pos, "block_rotation": pl.rotation,
        "frac_center_world": np.array(fc).reshape(-1, 3),
        "frac_half_extents": np.array(fh).reshape(-1, 3),
        "frac_rotation_world": np.array(fr).reshape(-1, 3, 3),
        "frac_block": np.array(fb, np.int64),
        "box_diameter": np.float64(Dbox), "box_height": np.float64(Hbox),
        "box_split_z": np.float64(split), "box_floor_z": np.float64(0.0),
    }
    info = {
        "vbp_target_pct": cfg.sample.vbp_pct, "vbp_reached_pct": 100 * pl.vbp,
        "vbp_balls_pct": 100 * v_blocks / v_box,
        "blocks_placed": int(len(placed)), "blocks_generated": len(blocks.models),
        "blocks_failed": pl.failed, "placement_tries_mean": float(np.mean(pl.tries)) if len(pl.tries) else 0.0,
        "soil_threshold_pct": 100 * thr, "soil_compaction": compaction, "soil_threshold_paper_pct": cfg.soil.paper_threshold_pct,
        "porosity_target": cfg.soil.target_porosity, "porosity_after_deletion": por,
        "porosity_before_balancing_union": por_union_before,
        "porosity_curve": curve_feasibility(curve, ch.runs),
        "relaxation": {"converged": bool(ch.relax.converged), "reason": ch.relax.reason,
                       "iterations": int(ch.relax.iterations),
                       "max_overlap": float(ch.relax.max_overlap),
                       "tolerance": cfg.sample.max_overlap,
                       "wall_time_s": time.time() - t_relax},
        "relaxation_runs": ch.runs,
        "block_solid_fraction_mean": float(np.mean([blocks.models[k].stats["solid_fraction"]
                                                    for k in placed])),
        "block_coordination_intact_mean": float(np.mean([blocks.models[k].stats["coordination_intact"]
                                                         for k in placed])),
        "block_coordination_fractured_mean": float(np.mean(
            [blocks.models[k].stats["coordination_fractured"] for k in placed])),
    }
    return arrays, info


def _kabsch(a, b):
    """Rotation R and translation t with b ~ R a + t (least squares)."""
    ca, cb = a.mean(0), b.mean(0)
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    R = vt.T @ np.diag([1, 1, d]) @ u.T
    return R, cb - R @ ca


def balance_sample(arrays: dict, cfg, work_dir) -> tuple[dict, dict]:
    """Relax the assembly in YADE (``yade_scripts/balance.py``) with contacts as stiff as the
    DST's; return updated arrays and the YADE summary.

    Blocks move as rigid clumps: their poses and fracture boxes follow (Kabsch fit of each
    block's balls). The run stops once the largest overlap (``penetrationDepth`` / smaller radius
    over all interactions) is within ``sample.max_overlap`` and the unbalanced force below
    ``sample.balance_unbalanced_force``, or at ``sample.balance_max_iter``. After the geometric
    relaxation this is a check that the sample rests under the test stiffness.
    """
    from srmyade.run.materials import young_from_pfc
    from srmyade.run.yade_runner import run_yade

    work = Path(work_dir)
    work.mkdir(parents=True, exist_ok=True)
    src = resources.files("srmyade.yade_scripts").joinpath("balance.py")
    with resources.as_file(src) as f:
        shutil.copy(f, work / "balance.py")
    np.savez(work / "sample.npz", ball_pos=arrays["ball_pos"], ball_radius=arrays["ball_radius"],
             ball_owner=arrays["ball_owner"])
    m = cfg.materials
    e_star = max(m.soil.young_mpa, m.block.young_mpa, m.soil_block.young_mpa, m.clump.young_mpa)
    write_json(work / "balance_spec.json", {
        "box_diameter": float(arrays["box_diameter"]), "box_height": float(arrays["box_height"]),
        "young": young_from_pfc(e_star * 1e6), "wall_young": m.wall_young_mpa * 1e6,
        "density_soil": m.soil.density_kg_m3, "density_block": m.block.density_kg_m3,
        "friction": 0.3, "damping": 0.5, "max_iter": cfg.sample.balance_max_iter,
        "unbalanced_force": cfg.sample.balance_unbalanced_force,
        "max_overlap": cfg.sample.max_overlap, "check_every": 200, "timestep_safety": 0.5,
        "wall_segments": 192, "rest_displacement": 1e-3})
    summary = run_yade(work, script="balance.py", threads=cfg.dst.threads,
                       timeout_s=cfg.dst.timeout_s)
    new = np.load(work / "balanced.npz")["ball_pos"]
    out = dict(arrays)
    out["ball_pos"] = new
    owner = arrays["ball_owner"]
    K = len(arrays["block_size_mm"])
    bp, br = arrays["block_pos"].copy(), arrays["block_rotation"].copy()
    fc, fr = arrays["frac_center_world"].copy(), arrays["frac_rotation_world"].copy()
    for k in range(K):
        sel = owner == k
        Rk, tk = _kabsch(arrays["ball_pos"][sel], new[sel])
        bp[k] = Rk @ bp[k] + tk
        br[k] = Rk @ br[k]
        fsel = arrays["frac_block"] == k
        fc[fsel] = fc[fsel] @ Rk.T + tk
        fr[fsel] = np.einsum("ij,njk->nik", Rk, fr[fsel])
    out.update(block_pos=bp, block_rotation=br, frac_center_world=fc, frac_rotation_world=fr)
    return out, summary


def _overlaps_of(arrays) -> dict:
    return overlap_stats(arrays["ball_pos"], arrays["ball_radius"], arrays["ball_owner"],
                         diameter=float(arrays["box_diameter"]),
                         height=float(arrays["box_height"]),
                         floor_z=float(arrays["box_floor_z"]))


def _overlap_violations(stats: dict, tol: float) -> list[str]:
    """Pair types whose largest overlap breaks the limits (soil: ``tol``; blocks: 0.1 %)."""
    bad = []
    for kind, st in stats.items():
        lim = tol if kind.startswith("soil") else 1e-3
        if st["max"] > lim * (1 + 1e-6):
            bad.append(f"{kind} {100 * st['max']:.2f} %")
    return bad


def build_sample(cfg, generated, out_dir, *, seed=None, balance: bool = True) -> Path:
    """Build the S-RM sample of ``cfg`` from a generated block set.

    Parameters
    ----------
    cfg : Config
    generated : GeneratedSet
    out_dir : path
        Receives ``sample.npz``, ``sample.json``, ``sample.png``, ``porosity_curve.png``
        (and ``balance/`` with the YADE work directory when balancing). When the target
        porosity is unreachable only ``porosity_curve.json`` and ``porosity_curve.png``.
    seed : int, optional
        Default ``cfg.seed``.
    balance : bool
        Run the YADE balancing check after the geometric relaxation (also needs
        ``cfg.sample.balance``). The geometric relaxation always runs.

    Returns
    -------
    Path of ``sample.npz``.

    Raises
    ------
    InputError
        Unreachable VBP or porosity (the message says what was reached).
    YadeError
        The balancing run failed.
    SrmyadeError
        The final sample still overlaps beyond ``sample.max_overlap`` (a bug: the relaxation
        converged, so this should not happen).

    Notes
    -----
    Section 3.3 (block models), 4.1 (placement), 4.2 (soil, Eq. 20, Fig. 13b) of Zhang et al.
    (2021). See docs/pack.md for the method and its choices.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seed = cfg.seed if seed is None else int(seed)
    t0 = time.time()
    ss_blocks, ss_rest = np.random.SeedSequence(seed).spawn(2)
    blocks = build_block_models(generated, cfg.block_balls, seed=ss_blocks)
    t_blocks = time.time() - t0
    try:
        arrays, info = assemble_sample(blocks, cfg, seed=ss_rest)
    except PorosityUnreachable as e:
        write_json(out / "porosity_curve.json",
                   provenance(cfg, stage="build", seed=seed, error=str(e),
                              porosity_target=cfg.soil.target_porosity,
                              porosity_lowest_reachable=e.lowest,
                              porosity_curve=getattr(e, "curve", []), relaxation_runs=e.runs))
        plot_threshold_curve(out / "porosity_curve.png", getattr(e, "curve", []), e.runs,
                             cfg.soil.target_porosity, paper_pct=cfg.soil.paper_threshold_pct,
                             lowest=e.lowest, tol=cfg.sample.max_overlap)
        raise
    tol = cfg.sample.max_overlap
    info["overlap_after_relaxation"] = _overlaps_of(arrays)
    bal_summary = None
    if balance and cfg.sample.balance:
        balanced, bal_summary = balance_sample(arrays, cfg, out / "balance")
        st = _overlaps_of(balanced)
        bad = _overlap_violations(st, tol)
        bal_summary["overlap_after"] = st
        bal_summary["check_passed"] = (bal_summary.get("status") == "converged"
                                       and bal_summary.get("max_overlap", 1.0) <= tol)
        bal_summary["positions_used"] = "geometric" if bad else "yade"
        if bad:  # e.g. balls drifting into the sliver between the facet polygon and the circle
            _log.info("YADE balancing: %s against the exact cylinder; keeping the geometrically "
                      "relaxed positions", ", ".join(bad))
        else:
            arrays = balanced
        if not bal_summary["check_passed"]:
            _log.warning("YADE balancing did not come to rest within sample.balance_max_iter "
                         "(status %s, max overlap %.4f)", bal_summary.get("status"),
                         bal_summary.get("max_overlap", float("nan")))
    final = _overlaps_of(arrays)
    bad = _overlap_violations(final, tol)
    if bad:
        raise SrmyadeError(f"the sample overlaps beyond sample.max_overlap = {100 * tol:g} % "
                           f"({', '.join(bad)}) after balancing; please report this")
    info["overlap"] = final
    info["max_overlap"] = {k: v["max"] for k, v in final.items()}
    keep = ~arrays["ball_in_void"]
    v_box = np.pi * 0.25 * float(arrays["box_diameter"]) ** 2 * float(arrays["box_height"])
    info["porosity"] = union_porosity(arrays["ball_pos"][keep], arrays["ball_radius"][keep], v_box)
    info["porosity_balls"] = float(1.0 - np.sum(4.0 / 3.0 * np.pi * arrays["ball_radius"][keep] ** 3)
                                   / v_box)
    soil = arrays["ball_owner"] < 0
    info["porosity_blocks_solid"] = float(
        1.0 - (np.sum(arrays["block_volume_mm3"]) * 1e-9
               + np.sum(4.0 / 3.0 * np.pi * arrays["ball_radius"][soil] ** 3)) / v_box)
    info["porosity_definition"] = (
        "porosity = 1 - V(union of the fractured-set balls) / V_box after balancing (pairwise "
        "lens volumes subtracted); porosity_balls = 1 - sum of their ball volumes / V_box (the "
        "quantity matched to soil.target_porosity); porosity_blocks_solid = 1 - (block volumes + "
        "soil ball volumes) / V_box")
    info["balanced"] = bal_summary is not None and bool(bal_summary["check_passed"])
    info["balance"] = bal_summary
    out_box = balls_outside_cylinder(arrays["ball_pos"], arrays["ball_radius"],
                                     float(arrays["box_diameter"]), float(arrays["box_height"]),
                                     tol=0.5 * float(arrays["ball_radius"].min()))
    info["balls_outside_box"] = int(out_box.sum())
    save_sample(out / "sample.npz", arrays)
    owner = arrays["ball_owner"]
    counts = {
        "n_balls": int(len(owner)), "n_block_balls": int(np.count_nonzero(owner >= 0)),
        "n_soil_balls": int(np.count_nonzero(owner < 0)),
        "n_void_balls": int(arrays["ball_in_void"].sum()), "n_blocks": int(len(arrays["block_size_mm"])),
        "n_fractures": int(len(arrays["frac_block"])), "n_bonds": int(len(arrays["bonds"])),
        "n_bonds_intact": int(len(arrays["bonds_intact"])),
        "variants": {
            "fractured": {"n_balls": int(np.count_nonzero(~arrays["ball_in_void"])),
                          "n_bonds": int(len(arrays["bonds"]))},
            "intact": {"n_balls": int(len(owner)), "n_bonds": int(len(arrays["bonds_intact"]))},
            "unbreakable": {"n_balls": int(np.count_nonzero(~arrays["ball_in_void"])),
                            "n_bonds": 0, "n_clumps": int(len(arrays["block_size_mm"]))},
        },
    }
    info["wall_time_s"] = {"block_models": t_blocks, "total": time.time() - t0}
    write_json(out / "sample.json", provenance(cfg, stage="build", seed=seed, counts=counts,
                                               **info))
    plot_sample(out / "sample.png", arrays, cfg.generation.gradation,
                title=f"{cfg.name}: {counts['n_blocks']} blocks, {counts['n_balls']} balls, "
                      f"porosity {info['porosity']:.3f}")
    plot_threshold_curve(out / "porosity_curve.png", info["porosity_curve"],
                         info["relaxation_runs"], cfg.soil.target_porosity,
                         chosen_pct=info["soil_threshold_pct"],
                         paper_pct=cfg.soil.paper_threshold_pct, tol=tol)
    _log.info("sample written to %s", out)
    return out / "sample.npz"
