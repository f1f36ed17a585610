"""``srmyade build``: block ball models -> placement in the box -> soil -> balancing -> files."""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from srmyade.errors import InputError, SrmyadeError
from srmyade.pack.assemble import assemble_sample
from srmyade.pack.block_models import BlockSet, build_block_models
from srmyade.pack.placement import balls_outside_cylinder
from srmyade.pack.plots import plot_sample
from srmyade.pack.relax import overlap_stats, relax_soil, wall_overlaps
from srmyade.pack.resolution import calibrated_rmax_over_D, policy_record, resolution_calibrations
from srmyade.pack.sample_io import save_sample
from srmyade.pack.soil import ball_porosity, union_porosity
from srmyade.pack.stages import peak_rss_mb, stage_done, stage_start
from srmyade.pack.threshold import PorosityUnreachable, plot_threshold_curve
from srmyade.progress import get_logger
from srmyade.provenance import provenance, write_json
from srmyade.yade_scripts import srm_contract as contract

__all__ = ["build_sample", "build_block_models", "assemble_sample", "BlockSet", "Balancer"]

_log = get_logger("pack")

# (arrays, cfg, work_dir) -> (balanced arrays, summary): the YADE balancing is supplied by the
# caller (srmyade.run.balance.balance_sample); pack itself never runs YADE
Balancer = Callable[[dict, object, Path], tuple[dict, dict]]


def _variant_counts(arrays: dict) -> dict:
    """Balls and bonds each variant runs with (the contract's ``select_variant``, as YADE sees them)."""
    out = {}
    for v in contract.VARIANTS:
        sel = contract.select_variant(arrays, v)
        out[v] = {"n_balls": int(len(sel["index"])), "n_bonds": int(len(sel["bonds"]))}
        if v == "unbreakable":
            out[v]["n_clumps"] = int(len(np.unique(sel["owner"][sel["owner"] >= 0])))
    return out


def _overlaps_of(arrays) -> dict:
    return overlap_stats(arrays["ball_pos"], arrays["ball_radius"], arrays["ball_owner"],
                         diameter=float(arrays["box_diameter"]),
                         height=float(arrays["box_height"]),
                         floor_z=float(arrays["box_floor_z"]))


def _overlap_violations(stats: dict, tol: float, block_tol: float = 1e-3) -> list[str]:
    """Pair types whose largest overlap breaks the limits (soil: ``tol``; blocks: ``block_tol``,
    0.1 % after a geometric placement; ``compacted`` samples rest under a stress and get ``tol``)."""
    bad = []
    for kind, st in stats.items():
        lim = tol if kind.startswith("soil") else block_tol
        if st["max"] > lim * (1 + 1e-6):
            bad.append(f"{kind} {100 * st['max']:.2f} %")
    return bad


ADVICE_STEP = 0.005
ADVICE_TRIES = 4


def advise_porosity(blocks: BlockSet, cfg, seed: int, lowest: float) -> float | None:
    """The smallest ``soil.target_porosity`` on a 0.005 grid at or above ``lowest`` that builds.

    Each candidate is checked by running the assembly exactly as ``build_sample`` would with that
    target (same block models, same seed: the soil fill itself depends on the target), so the
    advice a :class:`PorosityUnreachable` gives is one that works. A candidate that fails moves
    the next one above the lowest porosity it reached; at most ``ADVICE_TRIES`` candidates.
    """
    import copy

    target = math.ceil(round(lowest / ADVICE_STEP, 6)) * ADVICE_STEP
    for _ in range(ADVICE_TRIES):
        trial = copy.deepcopy(cfg)
        trial.soil.target_porosity = round(target, 6)
        try:
            assemble_sample(blocks, trial, seed=np.random.SeedSequence(seed).spawn(2)[1])
            return round(target, 6)
        except PorosityUnreachable as e:
            nxt = e.lowest if e.lowest is not None else target
            target = math.ceil(round(max(nxt, target + ADVICE_STEP) / ADVICE_STEP, 6)) * ADVICE_STEP
        except InputError:
            return None
    return None


def advise_compaction(blocks: BlockSet, cfg, seed: int, lowest: float, balance: Balancer,
                      work_dir) -> float | None:
    """The smallest ``soil.target_porosity`` on a 0.005 grid above ``lowest`` that compacts.

    Like :func:`advise_porosity` for ``soil.protocol: compacted``: each candidate is built as
    ``build_sample`` would build it (same block models and seed, the YADE growth included, and
    the overlap check of the grown sample); a candidate that jams, or grows but does not rest
    within the overlap tolerance (:class:`CompactionOverlapping`), moves the next one above.
    """
    import copy

    target = _first_compaction_target(lowest)
    for k in range(ADVICE_TRIES):
        trial = copy.deepcopy(cfg)
        trial.soil.target_porosity = round(target, 6)
        try:
            arrays, _ = assemble_sample(blocks, trial, seed=np.random.SeedSequence(seed).spawn(2)[1])
            balanced, summ = balance(arrays, trial, Path(work_dir) / f"try{k + 1}")
            _after_compaction(arrays, balanced, summ, trial, seed)
            return round(target, 6)
        except CompactionJammed as e:
            target = math.ceil(round(max(e.lowest + ADVICE_STEP, target + ADVICE_STEP)
                                     / ADVICE_STEP, 6)) * ADVICE_STEP
        except InputError:
            return None
    return None


def _first_compaction_target(lowest: float) -> float:
    """The first ``soil.target_porosity`` on the advice grid at least one step above ``lowest``."""
    return math.ceil(round((lowest + ADVICE_STEP) / ADVICE_STEP, 6)) * ADVICE_STEP


def _advice_text(advice: float | None, lowest: float) -> str:
    if advice is None:
        return (f"No target from {lowest:.3f} up {ADVICE_TRIES} steps of {ADVICE_STEP:g} built: use "
                "smaller soil balls (soil.radius_mm) or a larger box")
    return (f"Set soil.target_porosity >= {advice:.3f} (checked: a build at that target relaxes "
            "overlap-free), or use smaller soil balls (soil.radius_mm) or a larger box")


class CompactionJammed(InputError):
    """``compacted``: the soil jammed before it reached its size (the target porosity is below
    what the compaction reaches). ``lowest`` is the porosity (ball volumes) it reached."""

    def __init__(self, message: str, lowest: float):
        super().__init__(message)
        self.lowest = lowest
        self.advice: float | None = None


class CompactionOverlapping(CompactionJammed):
    """``compacted``: the soil reached full size, but the sample does not come to rest within the
    overlap tolerance (blocks pressed together or into the walls): the target sits just above
    what the compaction reaches. ``lowest`` is the target's porosity; the advice starts above it."""


def _push_blocks_off_walls(arrays: dict, tol: float) -> int:
    """Translate every block whose balls press into the exact cylinder, floor or lid beyond
    ``tol`` (× ball radius) back inside, in place (ball, block and fracture positions).

    The compaction leaves blocks resting on the balancing's facet polygon under the compaction
    stress; a rigid clump of small balls then overlaps the exact cylinder by a few % of its
    smallest balls (the D/20 demo: 2–5 %). Each such block moves by its deepest overlap (radial
    and vertical parts separately, to 0.5 × ``tol`` of the ball that overlapped most), a
    translation of micrometres that the soil touch-up after it absorbs. Returns the count."""
    pos, r, own = arrays["ball_pos"], arrays["ball_radius"], arrays["ball_owner"]
    blk = np.flatnonzero(own >= 0)
    if not len(blk):
        return 0
    rho = np.hypot(pos[blk, 0], pos[blk, 1])
    excess = wall_overlaps(pos[blk], r[blk], diameter=float(arrays["box_diameter"]),
                           height=float(arrays["box_height"]),
                           floor_z=float(arrays["box_floor_z"])) - 0.5 * tol * r[blk, None]
    side, floor, lid = excess.T
    bad = excess.max(axis=1) > 0.5 * tol * r[blk]
    moved = 0
    for k in np.unique(own[blk[bad]]):
        m = own[blk] == k
        shift = np.zeros(3)
        if np.any(side[m] > 0):
            i = np.argmax(np.where(m, side, -np.inf))
            shift[:2] = -side[i] * pos[blk[i], :2] / rho[i]
        shift[2] = max(0.0, float(np.max(floor[m]))) - max(0.0, float(np.max(lid[m])))
        sel = own == k
        pos[sel] += shift
        arrays["block_pos"][k] = arrays["block_pos"][k] + shift
        f = arrays["frac_block"] == k
        arrays["frac_center_world"][f] = arrays["frac_center_world"][f] + shift
        moved += 1
    return moved


def _after_compaction(arrays: dict, balanced: dict, summary: dict, cfg, seed: int) -> dict:
    """The grown sample, or :class:`CompactionJammed` with the porosity reached.

    Balls YADE left in the sliver between its facet polygon and the exact cylinder are pushed
    back by the geometric relaxation (a few steps: those overlaps are tiny)."""
    r_reached = balanced["ball_radius"]
    if summary.get("jammed"):  # the soil at the largest size seen below the stress limit
        r_reached = r_reached * np.where(arrays["ball_owner"] < 0, summary["alpha_below_limit"]
                                         / summary["alpha_reached"], 1.0)
    por_reached = ball_porosity(arrays, r_reached)
    summary["porosity_reached"] = por_reached
    if summary.get("jammed"):
        why = (f"jammed at {summary['alpha_below_limit']:.4f} of its size (mean stress above "
               f"sample.compaction_stress_kpa = {cfg.sample.compaction_stress_kpa:g} kPa for "
               f"{cfg.sample.compaction_patience} checks)"
               if summary.get("grow_reason") == "jammed" else
               f"stopped at {summary['alpha_reached']:.4f} of its size after "
               f"sample.compaction_max_iter = {cfg.sample.compaction_max_iter} steps (raise it)")
        raise CompactionJammed(
            f"target porosity {cfg.soil.target_porosity:.3f} cannot be reached by compaction: the "
            f"frictionless soil {why}, porosity {por_reached:.3f}", por_reached)
    soil = arrays["ball_owner"] < 0
    bal = dict(balanced)
    summary["blocks_pushed_off_walls"] = _push_blocks_off_walls(bal, cfg.sample.max_overlap)
    st = _overlaps_of(bal)
    bad = _overlap_violations(st, cfg.sample.max_overlap, cfg.sample.max_overlap)
    summary["geometric_touch_up"] = bool(bad)
    if bad:
        _log.info("compaction: %s against the exact cylinder; geometric touch-up", ", ".join(bad))
        blk = ~soil
        res = relax_soil(bal["ball_pos"][soil], bal["ball_radius"][soil], bal["ball_pos"][blk],
                         bal["ball_radius"][blk], diameter=float(arrays["box_diameter"]),
                         height=float(arrays["box_height"]), block_owner=bal["ball_owner"][blk],
                         block_centres=bal["block_pos"], tol=cfg.sample.max_overlap,
                         max_iter=cfg.sample.relax_max_iter, seed=seed,
                         moving=cfg.sample.relax_moving, skin=cfg.sample.relax_skin,
                         desc="touching up the compacted soil")
        pos = bal["ball_pos"].copy()
        pos[soil] = res.pos
        bal["ball_pos"] = pos
        st = _overlaps_of(bal)
    summary["overlap_after"] = st
    summary["check_passed"] = summary.get("status") == "converged"
    summary["positions_used"] = "yade"
    left = _overlap_violations(st, cfg.sample.max_overlap, cfg.sample.max_overlap)
    if left:  # full size, but pressed together: a target just above what the growth reaches
        raise CompactionOverlapping(
            f"target porosity {cfg.soil.target_porosity:.3f} is too close to what the compaction reaches: "
            f"the soil grew to full size (porosity {por_reached:.3f}), but after the rest check "
            f"({summary.get('status')}, sample.balance_max_iter = {cfg.sample.balance_max_iter}) "
            f"{', '.join(left)} remain beyond sample.max_overlap = {100 * cfg.sample.max_overlap:g} %",
            por_reached)
    return bal


def _resolution_policy(cfg, arrays: dict) -> dict:
    """The ``resolution_policy`` record of ``sample.json``; its calibration warnings are logged."""
    rec = policy_record(cfg.block_balls, arrays, *calibrated_rmax_over_D(cfg.materials),
                        by_resolution=resolution_calibrations(cfg.materials)[0])
    for w in rec["warnings"]:
        _log.warning("%s", w)
    return rec


def build_sample(cfg, generated, out_dir, *, seed=None, balance: Balancer | None = None) -> Path:
    """Build the S-RM sample of ``cfg`` from a generated block set.

    Parameters
    ----------
    cfg : Config
    generated : GeneratedSet or None
        Unused (may be None) when ``cfg.sample.kind == "soil"``: the box is filled with soil only
        (:func:`srmyade.pack.soil_only.build_soil_sample`).
    out_dir : path
        Receives ``sample.npz``, ``sample.json``, ``sample.png``, ``porosity_curve.png``
        (and ``balance/`` with the YADE work directory when balancing). When the target
        porosity is unreachable only ``porosity_curve.json`` and ``porosity_curve.png``.
    seed : int, optional
        Default ``cfg.seed``.
    balance : callable, optional
        The YADE balancing check run after the geometric relaxation when
        ``cfg.sample.balance`` is on: ``balance(arrays, cfg, work_dir) -> (arrays, summary)``,
        normally :func:`srmyade.run.balance.balance_sample`; None skips it. The geometric
        relaxation always runs.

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
    if cfg.sample.kind == "soil":  # soil only (Section 4.3.1): no blocks, `generated` unused
        from srmyade.pack.soil_only import build_soil_sample

        return build_soil_sample(cfg, out_dir, seed=seed, balance=balance)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seed = cfg.seed if seed is None else int(seed)
    start = stage_start()
    t0 = start[0]
    ss_blocks, ss_rest = np.random.SeedSequence(seed).spawn(2)
    from srmyade.pack.assembly_cache import ASSEMBLY_NAME, assembly_key, load_assembly, save_assembly
    from srmyade.pack.block_cache import CACHE_NAME, block_models_key

    # both keys now, from the code this build runs (a file edited during the build changes neither)
    a_key = assembly_key(block_models_key(generated, cfg.block_balls, ss_blocks), cfg, ss_rest,
                         generated.block_class)
    blocks = build_block_models(generated, cfg.block_balls, seed=ss_blocks, cache=out / CACHE_NAME)
    t_blocks = time.time() - t0
    stages: list = []
    stage_done(stages, "block_models", start)
    try:
        cached = load_assembly(out / ASSEMBLY_NAME, a_key)
        if cached is None:
            arrays, info = assemble_sample(blocks, cfg, seed=ss_rest)
            save_assembly(out / ASSEMBLY_NAME, arrays, info, a_key)
        else:
            arrays, info = cached
    except PorosityUnreachable as e:
        if e.lowest is not None:
            e.advice = advise_porosity(blocks, cfg, seed, e.lowest)
            e.args = (str(e) + ". " + _advice_text(e.advice, e.lowest),)
        write_json(out / "porosity_curve.json",
                   provenance(cfg, stage="build", seed=seed, error=str(e),
                              porosity_target=cfg.soil.target_porosity,
                              porosity_lowest_reachable=e.lowest, porosity_advised=e.advice,
                              porosity_curve=getattr(e, "curve", []), relaxation_runs=e.runs))
        plot_threshold_curve(out / "porosity_curve.png", getattr(e, "curve", []), e.runs,
                             cfg.soil.target_porosity, paper_pct=cfg.soil.paper_threshold_pct,
                             lowest=e.lowest, tol=cfg.sample.max_overlap)
        raise
    stages += info.pop("stages")
    tol = cfg.sample.max_overlap
    protocol = cfg.soil.protocol
    t_stage = stage_start()
    info["overlap_after_relaxation"] = _overlaps_of(arrays)
    t_stage = stage_done(stages, "overlap_check", t_stage)
    bal_summary = None
    if protocol == "compacted" and not (balance and cfg.sample.balance):
        raise InputError("soil.protocol compacted grows the soil in YADE: it needs the YADE "
                         "balancing (sample.balance: true, and no --no-balance)")
    if balance and cfg.sample.balance:
        balanced, bal_summary = balance(arrays, cfg, out / "balance")
        t_stage = stage_done(stages, "yade_balance", t_stage)
        if protocol == "compacted":
            try:
                arrays = _after_compaction(arrays, balanced, bal_summary, cfg, seed)
            except CompactionJammed as e:
                # the lowest porosity is the expensive result: on disk before the advice check,
                # which builds the whole compaction again (up to ADVICE_TRIES times)
                jam_record = dict(porosity_target=cfg.soil.target_porosity,
                                  porosity_lowest_reached=e.lowest, balance=bal_summary,
                                  stages=stages)
                write_json(out / "compaction.json",
                           provenance(cfg, stage="build", seed=seed, error=str(e),
                                      porosity_advised=None, advice_status="checking",
                                      **jam_record))
                _log.info("compaction jammed: lowest porosity reached %.4f (compaction.json); "
                          "checking an advised target", e.lowest)
                if cfg.sample.compaction_check_advice:
                    e.advice = advise_compaction(blocks, cfg, seed, e.lowest, balance,
                                                 out / "balance_advice")
                    t_stage = stage_done(stages, "compaction_advice", t_stage)
                    status = "checked"
                    e.args = (str(e) + ". " + (
                        f"Set soil.target_porosity >= {e.advice:.3f} (checked: a build at that target "
                        "compacts to full size)" if e.advice is not None else
                        f"No target up to {ADVICE_TRIES} steps of {ADVICE_STEP:g} above it compacted") +
                        ", or raise sample.compaction_stress_kpa, or use smaller soil balls",)
                else:  # each check is a whole compaction again: hours at the paper's scale
                    status = "not checked"
                    first = _first_compaction_target(e.lowest)
                    e.args = (str(e) + f". Try soil.target_porosity >= {first:.3f} (not checked: "
                              "sample.compaction_check_advice is false), or raise sample.compaction_stress_kpa, "
                              "or use smaller soil balls",)
                write_json(out / "compaction.json",
                           provenance(cfg, stage="build", seed=seed, error=str(e),
                                      porosity_advised=e.advice, advice_status=status,
                                      **jam_record))
                raise
        else:
            st = _overlaps_of(balanced)
            bad = _overlap_violations(st, tol) if protocol == "relaxed" else []
            bal_summary["overlap_after"] = st
            bal_summary["check_passed"] = (bal_summary.get("status") == "converged"
                                           and (protocol == "paper"
                                                or bal_summary.get("max_overlap", 1.0) <= tol))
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
    elif protocol == "paper":
        _log.warning("soil.protocol paper without the YADE balancing: the sample keeps the "
                     "overlaps of the deletion step (no balancing)")
    final = _overlaps_of(arrays)
    bad = _overlap_violations(final, tol, tol if protocol == "compacted" else 1e-3)
    if bad and protocol != "paper":
        raise SrmyadeError(f"the sample overlaps beyond sample.max_overlap = {100 * tol:g} % "
                           f"({', '.join(bad)}) after balancing; please report this")
    info["overlap"] = final
    info["max_overlap"] = {k: v["max"] for k, v in final.items()}
    keep = ~arrays["ball_in_void"]
    v_box = np.pi * 0.25 * float(arrays["box_diameter"]) ** 2 * float(arrays["box_height"])
    info["porosity"] = union_porosity(arrays["ball_pos"][keep], arrays["ball_radius"][keep], v_box)
    info["porosity_balls"] = ball_porosity(arrays, arrays["ball_radius"])
    soil = arrays["ball_owner"] < 0
    info["porosity_blocks_solid"] = float(
        1.0 - (np.sum(arrays["block_volume_mm3"]) * 1e-9
               + np.sum(4.0 / 3.0 * np.pi * arrays["ball_radius"][soil] ** 3)) / v_box)
    info["porosity_definition"] = (
        "porosity = 1 - V(union of the fractured-set balls) / V_box after balancing (pairwise "
        "lens volumes subtracted); porosity_balls = 1 - sum of their ball volumes / V_box (the "
        "quantity matched to soil.target_porosity); porosity_blocks_solid = 1 - (block volumes + "
        "soil ball volumes) / V_box")
    info["porosity_paper"] = info["porosity_balls"]
    info["porosity_paper_definition"] = ("the paper's porosity (Section 4.2): 1 - sum of the "
                                         "ball volumes / V_box, overlaps counted twice")
    info["locked_in_mean_stress_kpa"] = (None if bal_summary is None or "mean_stress_pa" not in
                                         bal_summary else 1e-3 * bal_summary["mean_stress_pa"])
    info["locked_in_lid_pressure_kpa"] = (None if bal_summary is None or "lid_pressure_pa" not in
                                          bal_summary else 1e-3 * bal_summary["lid_pressure_pa"])
    info["unbalanced_force"] = None if bal_summary is None else bal_summary.get("unbalanced_force")
    info["balanced"] = bal_summary is not None and bool(bal_summary["check_passed"])
    info["balance"] = bal_summary
    out_box = balls_outside_cylinder(arrays["ball_pos"], arrays["ball_radius"],
                                     float(arrays["box_diameter"]), float(arrays["box_height"]),
                                     tol=0.5 * float(arrays["ball_radius"].min()))
    info["balls_outside_box"] = int(out_box.sum())
    t_stage = stage_done(stages, "final_checks", t_stage)
    save_sample(out / "sample.npz", arrays)
    owner = arrays["ball_owner"]
    counts = {
        "n_balls": int(len(owner)), "n_block_balls": int(np.count_nonzero(owner >= 0)),
        "n_soil_balls": int(np.count_nonzero(owner < 0)),
        "n_void_balls": int(arrays["ball_in_void"].sum()), "n_blocks": int(len(arrays["block_size_mm"])),
        "n_fractures": int(len(arrays["frac_block"])), "n_bonds": int(len(arrays["bonds"])),
        "n_bonds_intact": int(len(arrays["bonds_intact"])),
        "variants": _variant_counts(arrays),
    }
    info["resolution_policy"] = _resolution_policy(cfg, arrays)
    t_stage = stage_done(stages, "save_sample", t_stage)
    info["stages"] = stages
    info["peak_memory_mb"] = peak_rss_mb()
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
