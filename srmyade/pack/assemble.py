"""Placement of the block models in the box, the soil fill and Eq. 20's deletion under
``soil.protocol`` (Sections 4.1-4.2): everything of a build before the YADE balancing."""
from __future__ import annotations

import time

import numpy as np

from srmyade.errors import InputError
from srmyade.pack.block_models import BlockSet
from srmyade.pack.placement import place_blocks
from srmyade.pack.protocol import protocol_soil
from srmyade.pack.sample_io import FORMAT_VERSION
from srmyade.pack.soil import overlap_degree, porosity_curve, soil_fill, union_porosity
from srmyade.pack.stages import seedseq, stage_done, stage_start
from srmyade.pack.threshold import PorosityUnreachable, curve_feasibility, relaxed_threshold

__all__ = ["assemble_sample", "box_of"]

_COMPACTIONS = (1.0, 0.97, 0.94, 0.91)


def box_of(cfg) -> tuple[float, float, float]:
    """Box diameter, height and split height of ``cfg`` (m)."""
    return cfg.box.diameter_mm * 1e-3, cfg.box.height_mm * 1e-3, cfg.split_height_mm * 1e-3


def assemble_sample(blocks: BlockSet, cfg, *, seed=None) -> tuple[dict, dict]:
    """Place the blocks, fill with soil and delete by Eq. 20 as ``soil.protocol`` says; no YADE.

    ``relaxed``: the threshold is picked on the porosity after the geometric overlap relaxation
    (the soil positions returned are relaxed). ``paper``: the threshold that reaches the target
    on ball volumes, positions as filled (overlaps kept). ``compacted``: that same set, shrunk
    by ``sample.compaction_start_scale`` and relaxed; ``arrays["ball_radius_final"]`` holds the
    full radii the YADE growth brings it to (docs/pack.md §7).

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
    Dbox, Hbox, split = box_of(cfg)
    v_box = np.pi * 0.25 * Dbox ** 2 * Hbox
    ss_place, ss_soil, ss_relax = seedseq(seed).spawn(3)
    target_vbp = cfg.sample.vbp_pct / 100.0
    stages: list = []
    t_stage = stage_start()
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
    t_stage = stage_done(stages, "placement", t_stage)
    # ---- soil (Eq. 20 and the threshold of Fig. 13b)
    r_s = np.asarray(cfg.soil.radius_mm, float) * 1e-3
    v_blocks = float(np.sum(4.0 / 3.0 * np.pi * brad[~bvoid] ** 3))
    need = (1.0 - cfg.soil.target_porosity) * v_box - v_blocks
    for compaction in _COMPACTIONS:  # densify the soil start only when the plain fill is short
        spos, srad = soil_fill(Dbox, Hbox, r_s[0], r_s[1], seed=ss_soil, compaction=compaction)
        if np.sum(4.0 / 3.0 * np.pi * srad ** 3) >= need:
            break
    t_stage = stage_done(stages, "soil_fill", t_stage)
    O = overlap_degree(spos, srad, bpos, brad)
    curve = porosity_curve(O, srad, spos, bpos, brad, v_blocks, v_box,
                           sorted(set(list(cfg.soil.overlap_thresholds_pct) + [0.0, 100.0])))
    t_stage = stage_done(stages, "overlap_degree_and_curve", t_stage)
    t_relax = time.time()
    protocol = cfg.soil.protocol
    radius_final = None
    if protocol == "relaxed":
        try:
            ch = relaxed_threshold(O, spos, srad, bpos, brad, bown, block_volume_balls=v_blocks,
                                   box_volume=v_box, target_porosity=cfg.soil.target_porosity,
                                   diameter=Dbox, height=Hbox, block_centres=pl.pos,
                                   tol=cfg.sample.max_overlap, max_iter=cfg.sample.relax_max_iter,
                                   seed=ss_relax, moving=cfg.sample.relax_moving,
                                   skin=cfg.sample.relax_skin)
        except PorosityUnreachable as e:
            e.curve = curve_feasibility(curve, e.runs)
            raise
        start_scale = 1.0
    else:  # paper / compacted (srmyade.pack.protocol)
        ch = protocol_soil(protocol, O, spos, srad, bpos, brad, bown, block_centres=pl.pos,
                           block_volume_balls=v_blocks, box_volume=v_box,
                           target_porosity=cfg.soil.target_porosity, diameter=Dbox, height=Hbox,
                           tol=cfg.sample.max_overlap, max_iter=cfg.sample.relax_max_iter,
                           start_scale=cfg.sample.compaction_start_scale, seed=ss_relax,
                           moving=cfg.sample.relax_moving, skin=cfg.sample.relax_skin)
        start_scale = ch.start_scale
        if protocol == "compacted":
            radius_final = ch.radius_final
    keep = ch.keep
    thr, por = ch.threshold, ch.porosity
    t_stage = stage_done(stages, f"threshold_{protocol}", t_stage)
    por_union_before = union_porosity(np.vstack([bpos[~bvoid], spos[keep]]),
                                      np.concatenate([brad[~bvoid], srad[keep]]), v_box)
    stage_done(stages, "union_porosity", t_stage)
    spos, O = ch.pos, O[keep]
    srad = ch.radius if protocol != "relaxed" else srad[keep]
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
    if radius_final is not None:  # compacted: the soil is shrunk; YADE grows it to these radii
        arrays["ball_radius_final"] = np.concatenate([brad, radius_final])
    relax = ch.relax
    info = {
        "soil_protocol": protocol, "soil_start_scale": start_scale,
        "soil_trapped_removed": int(getattr(ch, "trapped_removed", 0)),
        "vbp_target_pct": cfg.sample.vbp_pct, "vbp_reached_pct": 100 * pl.vbp,
        "vbp_balls_pct": 100 * v_blocks / v_box,
        "blocks_placed": int(len(placed)), "blocks_generated": len(blocks.models),
        "blocks_failed": pl.failed, "placement_tries_mean": float(np.mean(pl.tries)) if len(pl.tries) else 0.0,
        "soil_threshold_pct": 100 * thr, "soil_compaction": compaction,
        "soil_threshold_paper_pct": cfg.soil.paper_threshold_pct,
        "porosity_target": cfg.soil.target_porosity, "porosity_after_deletion": por,
        "porosity_before_balancing_union": por_union_before,
        "porosity_curve": curve_feasibility(curve, ch.runs),
        "relaxation": None if relax is None else {
            "converged": bool(relax.converged), "reason": relax.reason,
            "iterations": int(relax.iterations), "max_overlap": float(relax.max_overlap),
            "tolerance": cfg.sample.max_overlap, "wall_time_s": time.time() - t_relax,
            "moving": cfg.sample.relax_moving, "skin": cfg.sample.relax_skin,
            "n_moving": relax.n_moving},
        "relaxation_runs": ch.runs,
        "stages": stages,
        "block_solid_fraction_mean": float(np.mean([blocks.models[k].stats["solid_fraction"]
                                                    for k in placed])),
        "block_coordination_intact_mean": float(np.mean([blocks.models[k].stats["coordination_intact"]
                                                         for k in placed])),
        "block_coordination_fractured_mean": float(np.mean(
            [blocks.models[k].stats["coordination_fractured"] for k in placed])),
    }
    return arrays, info
