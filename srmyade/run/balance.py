"""YADE balancing of an assembled sample (``yade_scripts/balance.py``): the run stage drives
YADE, the pack stage only produces arrays (``pack.build_sample(..., balance=balance_sample)``)."""
from __future__ import annotations

import json
import shutil
from importlib import resources
from pathlib import Path

import numpy as np

from srmyade.pack.shell import buried_balls, clump_mass_scale
from srmyade.progress import get_logger
from srmyade.provenance import write_json
from srmyade.run.materials import young_from_pfc
from srmyade.run.yade_runner import run_yade
from srmyade.yade_scripts import srm_contract as contract

__all__ = ["balance_sample", "finished_balance", "resume_args"]

_log = get_logger(__name__)
CHECKPOINT = "balance_checkpoint.npz"  # written by yade_scripts/balance.py


def resume_args(work_dir, digest: str) -> list[str]:
    """``["--resume"]`` when ``work_dir`` holds a balancing checkpoint of this very spec and
    sample (``digest``: :func:`srm_contract.balance_digest` of the spec and the ``sample.npz``
    written for it), else ``[]``; a checkpoint of another spec or sample (a changed config, seed
    or generation) is removed with a warning, as it cannot be resumed."""
    path = Path(work_dir) / CHECKPOINT
    if not path.is_file():
        return []
    try:  # every array read: a damaged one would fail YADE's resume on every re-run
        with np.load(path) as z:
            for name in z.files:
                z[name]
            state = json.loads(str(z["state_json"]))
        state["digest"], state["iter"], state["phase"], state["wall_s"]
    except Exception as exc:  # empty, truncated, bad CRC, not ours: nothing to resume from
        _log.warning("%s is unreadable (%s: %s): the balancing starts afresh", path, type(exc).__name__, exc)
        path.unlink()
        return []
    if state.get("digest") != digest:
        _log.warning("%s belongs to another balancing (its spec or sample differs): removed, the balancing "
                     "starts afresh", path)
        path.unlink()
        return []
    _log.info("resuming the YADE balancing from %s: step %d, %s phase, %.0f s of YADE wall time before",
              path, state["iter"], state["phase"], state["wall_s"])
    return ["--resume"]


def _kabsch(a, b):
    """Rotation R and translation t with b ~ R a + t (least squares)."""
    ca, cb = a.mean(0), b.mean(0)
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    R = vt.T @ np.diag([1, 1, d]) @ u.T
    return R, cb - R @ ca


def finished_balance(work_dir, digest: str) -> dict | None:
    """The YADE summary of a balancing already finished in ``work_dir`` for this very spec and
    sample (``summary.json`` with the same ``digest``, :func:`srm_contract.balance_digest`, not
    stopped or diverged, and its ``balanced.npz``), with ``reused: true``; else None. A build run again after
    a later stage failed (an advice check stopped, a kill after the growth) does not redo it."""
    work = Path(work_dir)
    try:
        summary = json.loads((work / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if (not isinstance(summary, dict) or summary.get("status") in ("stopped", "diverged")
            or not (work / "balanced.npz").is_file()
            or summary.get("digest") != digest):
        return None
    _log.info("reusing the finished YADE balancing in %s (same spec and sample)", work)
    return dict(summary, reused=True)


def balance_sample(arrays: dict, cfg, work_dir) -> tuple[dict, dict]:
    """Relax the assembly in YADE (``yade_scripts/balance.py``) with contacts as stiff as the
    DST's; return updated arrays and the YADE summary.

    The mode follows ``soil.protocol`` (docs/pack.md): ``relaxed`` -> ``check``; ``paper`` ->
    ``paper`` (at rest on the forces alone, overlaps kept; the soil at the DST's soil modulus);
    ``compacted`` -> ``grow`` (``arrays`` carries ``ball_radius_final``: the soil grows from its
    shrunk radii under ``sample.compaction_stress_kpa``; the returned arrays have the radii
    reached and no ``ball_radius_final``).

    Blocks move as rigid clumps: their poses and fracture boxes follow (Kabsch fit of each
    block's balls). With ``sample.balance_skip_buried`` the balls buried inside their block
    (:func:`srmyade.pack.shell.buried_balls`, ``sample.balance_buried_depth``) are not sent to
    YADE (they never touch anything in a rigid clump; not in ``paper`` mode, whose soil balls sit
    inside blocks); each clump gets its whole block's mass (``block_mass_scale``; its centre of
    mass is the sent balls' centroid) and the buried balls follow their block's rigid motion. The run
    stops once the largest overlap (``penetrationDepth`` / smaller radius over all
    interactions) is within ``sample.max_overlap`` and the unbalanced force below
    ``sample.balance_unbalanced_force``, or at ``sample.balance_max_iter``. After the geometric
    relaxation this is a check that the sample rests under the test stiffness.

    Long runs checkpoint (``sample.balance_checkpoint_minutes``) into ``work_dir``; a call on the
    same arrays and config resumes from the last checkpoint (:func:`resume_args`), so a build
    killed or stopped at ``sample.balance_wall_minutes`` (:class:`srmyade.errors.YadeStopped`)
    goes on where it was when run again with the same output directory; a balancing already
    finished there for the same spec and sample is reused (:func:`finished_balance`).
    """
    work = Path(work_dir)
    work.mkdir(parents=True, exist_ok=True)
    for name in ("balance.py", "srm_contract.py"):
        with resources.as_file(resources.files("srmyade.yade_scripts").joinpath(name)) as f:
            shutil.copy(f, work / name)
    mode = {"relaxed": "check", "paper": "paper", "compacted": "grow"}[cfg.soil.protocol]
    sc = cfg.sample
    owner = arrays["ball_owner"]
    # `paper` leaves soil balls deep inside blocks, free to move on: every ball is sent there
    skip = sc.balance_skip_buried and mode != "paper"
    buried = (buried_balls(arrays["ball_pos"], arrays["ball_radius"], owner, depth=sc.balance_buried_depth)
              if skip else np.zeros(len(owner), bool))
    sent = ~buried
    extra = {}
    if mode == "grow":
        extra["ball_radius_final"] = arrays["ball_radius_final"][sent]
    np.savez(work / "sample.npz", ball_pos=arrays["ball_pos"][sent], ball_radius=arrays["ball_radius"][sent],
             ball_owner=owner[sent], block_mass_scale=clump_mass_scale(arrays["ball_radius"], owner, sent),
             **extra)
    m = cfg.materials
    e_star = max(m.soil.young_mpa, m.block.young_mpa, m.soil_block.young_mpa, m.clump.young_mpa)
    spec = {
        "spec_version": contract.SPEC_VERSION, "test": "balance", "sample": "sample.npz",
        "box_diameter": float(arrays["box_diameter"]), "box_height": float(arrays["box_height"]),
        "young": young_from_pfc(e_star * 1e6), "wall_young": m.wall_young_mpa * 1e6,
        "density_soil": m.soil.density_kg_m3, "density_block": m.block.density_kg_m3,
        "friction": sc.balance_friction, "damping": sc.balance_damping,
        "max_iter": sc.balance_max_iter, "unbalanced_force": sc.balance_unbalanced_force,
        "max_overlap": sc.max_overlap, "check_every": sc.balance_check_every,
        "timestep_safety": sc.balance_timestep_safety, "wall_segments": sc.balance_wall_segments,
        "rest_displacement": sc.balance_rest_displacement, "mode": mode,
        # paper: the soil at the DST's soil modulus; else every ball at the stiffest
        "young_soil": (young_from_pfc(m.soil.young_mpa * 1e6) if mode == "paper"
                       else young_from_pfc(e_star * 1e6)),
        "grow_rate": sc.compaction_growth_rate, "grow_stress_limit": sc.compaction_stress_kpa * 1e3,
        "grow_patience": sc.compaction_patience, "grow_max_iter": sc.compaction_max_iter,
        "checkpoint_minutes": sc.balance_checkpoint_minutes, "wall_minutes": sc.balance_wall_minutes,
        "timestep_rule": sc.balance_timestep}
    write_json(work / "balance_spec.json", contract.check_spec(spec))
    digest = contract.balance_digest(spec, str(work / "sample.npz"))  # hashed once (GBs at the paper's scale)
    summary = finished_balance(work, digest)
    if summary is None:
        summary = run_yade(work, script="balance.py", threads=cfg.dst.threads,
                           timeout_s=cfg.dst.timeout_s, args=resume_args(work, digest))
    summary.update(n_balls_buried_skipped=int(buried.sum()),
                   buried_depth_over_rmax=sc.balance_buried_depth if skip else None)
    new = arrays["ball_pos"].copy()
    new_r = np.asarray(arrays["ball_radius"], float).copy()
    with np.load(work / "balanced.npz") as z:
        new[sent] = z["ball_pos"]
        if "ball_radius" in z.files:
            new_r[sent] = z["ball_radius"]
    out = dict(arrays)
    out["ball_radius"] = new_r
    out.pop("ball_radius_final", None)
    K = len(arrays["block_size_mm"])
    bp, br = arrays["block_pos"].copy(), arrays["block_rotation"].copy()
    fc, fr = arrays["frac_center_world"].copy(), arrays["frac_rotation_world"].copy()
    members = dict(contract.block_members(owner))
    for k in range(K):
        sel = members.get(k, np.zeros(0, int))
        vis, hidden = sel[sent[sel]], sel[buried[sel]]  # the buried ones move with their clump
        Rk, tk = _kabsch(arrays["ball_pos"][vis], new[vis])
        new[hidden] = arrays["ball_pos"][hidden] @ Rk.T + tk
        bp[k] = Rk @ bp[k] + tk
        br[k] = Rk @ br[k]
        fsel = arrays["frac_block"] == k
        fc[fsel] = fc[fsel] @ Rk.T + tk
        fr[fsel] = np.einsum("ij,njk->nik", Rk, fr[fsel])
    out["ball_pos"] = new
    out.update(block_pos=bp, block_rotation=br, frac_center_world=fc, frac_rotation_world=fr)
    return out, summary
