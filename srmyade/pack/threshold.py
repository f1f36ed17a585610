"""The Eq. 20 deletion threshold chosen on the porosity *after balancing* (Fig. 13b of Zhang et
al. 2021), balancing being the geometric overlap relaxation of :mod:`srmyade.pack.relax`.

Soil balls are kept in increasing order of their overlap degree ``O_i`` (Eq. 20). Relaxation
moves balls but keeps them all inside the closed box, so the porosity after balancing of a set
that relaxes to (near) zero overlap is ``1 - sum V_ball / V_box`` of that set. The threshold is the
``O_i`` of the last ball kept when that porosity reaches the target; the set is then relaxed, and
if it does not fit (the relaxation stalls with overlaps above the tolerance) the search brackets the
densest set that does and stops with a message naming the lowest porosity reachable.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from srmyade.errors import InputError
from srmyade.pack.relax import (
    SKIN,
    TRAPPED_MAX_FRACTION,
    RelaxResult,
    caged_balls,
    caged_limit,
    may_take_out,
    relax_soil,
)
from srmyade.pack.soil import choose_threshold
from srmyade.progress import get_logger

__all__ = ["ThresholdChoice", "PorosityUnreachable", "relaxed_threshold", "curve_feasibility",
           "plot_threshold_curve"]

_log = get_logger("pack")


class PorosityUnreachable(InputError):
    """The target porosity needs more soil than fits between the blocks without overlaps.

    Attributes ``runs`` (relaxations tried, dicts), ``lowest`` (lowest porosity reached
    overlap-free, or None) and ``advice`` (a target checked to build, set by
    :func:`srmyade.pack.build.build_sample`, or None) let the caller write the curve and give
    advice that works.
    """

    def __init__(self, message: str, runs: list, lowest: float | None,
                 advice: float | None = None):
        super().__init__(message)
        self.runs = runs
        self.lowest = lowest
        self.advice = advice


@dataclass
class ThresholdChoice:
    """Result of :func:`relaxed_threshold`.

    Attributes
    ----------
    threshold : float
        ``O_i`` of the last soil ball kept (fraction; x100 for %).
    keep : ndarray (n,) bool
        Soil balls kept (of the fill).
    pos : ndarray (k, 3)
        Relaxed centres of the kept balls (in fill order).
    porosity : float
        ``1 - (V_block_balls + V_soil_kept) / V_box``.
    relax : RelaxResult
        The relaxation of the kept set.
    runs : list of dict
        Every relaxation tried: ``threshold_pct, n_soil, porosity, converged, max_overlap,
        iterations, reason``; a stalled run has ``caged`` (its balls caged against the blocks),
        one relaxed again without them ``caged_retried``, the re-run ``trapped_removed``
        (``n_soil`` is the threshold's count in both, ``porosity`` the re-run's without the
        caged balls).
    trapped_removed : int
        Soil balls below the threshold taken out because they stayed caged against the fixed
        blocks (at most ``TRAPPED_MAX_FRACTION`` of the set, or one ball); ``porosity`` counts
        without them.
    """

    threshold: float
    keep: np.ndarray
    pos: np.ndarray
    porosity: float
    relax: RelaxResult
    runs: list = field(default_factory=list)
    trapped_removed: int = 0


def relaxed_threshold(O, soil_pos, soil_r, block_pos, block_r, block_owner, *, block_volume_balls,
                      box_volume, target_porosity, diameter, height, block_centres=None,
                      tol=0.02, max_iter=20000, resolution=0.005, seed=None,
                      moving: str = "all", skin: float = SKIN) -> ThresholdChoice:
    """Pick the Eq. 20 threshold whose soil set reaches the target porosity after relaxation.

    Parameters
    ----------
    O : ndarray (n,)
        Overlap degree of each soil ball of the fill (Eq. 20, fraction).
    soil_pos, soil_r : ndarray (n, 3), (n,)
        The soil fill (m).
    block_pos, block_r, block_owner : ndarray
        Every block ball (the ``intact`` set, fixed) and its block.
    block_volume_balls : float
        Ball volume of the ``fractured`` block balls (m^3), for the porosity.
    box_volume : float
        ``pi D^2 H / 4`` (m^3).
    target_porosity : float
        ``soil.target_porosity``.
    diameter, height : float
        Box (m).
    block_centres : ndarray (K, 3), optional
        Block origins (escape moves of the relaxation).
    tol : float
        ``sample.max_overlap``: largest overlap allowed after relaxation (x smaller radius).
    max_iter : int
        FIRE step limit of one relaxation.
    resolution : float
        Porosity bracket at which the search for the lowest reachable porosity stops.
    seed : int or SeedSequence, optional

    Returns
    -------
    ThresholdChoice

    Raises
    ------
    InputError
        The nominal extremes (every soil ball kept is still above the target; the balls touching
        no block are already below it), from :func:`srmyade.pack.soil.choose_threshold`.
    PorosityUnreachable
        The target set does not relax to ``tol``; the message names the lowest porosity
        reached overlap-free (``lowest``). :func:`srmyade.pack.build.build_sample` then adds a
        target checked to build (``advice``) and the config key to change.

    Notes
    -----
    Section 4.2 of Zhang et al. (2021): soil balls with ``O_i`` above a threshold are deleted and
    the porosity "recalculated after balancing the model" (Fig. 13b). Removing balls from an
    overlap-free set keeps it overlap-free, so every threshold below a relaxed one is feasible;
    the search steps the porosity up from the target by 0.01, 0.02, 0.04, ... until a set relaxes,
    then bisects to ``resolution``. A set whose relaxation stalls with at most
    ``TRAPPED_MAX_FRACTION`` of its balls (or one) caged against the fixed blocks
    (:func:`srmyade.pack.relax.caged_balls`) is relaxed again without them and counts as relaxed,
    its porosity raised by their volume, as in ``compacted``.
    """
    O = np.asarray(O, float)
    r = np.asarray(soil_r, float)
    v_s = 4.0 / 3.0 * np.pi * r ** 3
    order = np.argsort(O, kind="stable")
    cum = block_volume_balls + np.cumsum(v_s[order])
    thr0, keep0, _ = choose_threshold(O, r, block_volume_balls, box_volume, target_porosity)
    n_target = int(keep0.sum())
    n_zero = int(np.count_nonzero(O <= 0))
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    relax_seed = int(ss.generate_state(1)[0])
    runs: list = []
    results: dict = {}
    dropped: dict = {}
    relax_kw = dict(diameter=diameter, height=height, block_owner=block_owner,
                    block_centres=block_centres, tol=tol, max_iter=max_iter, seed=relax_seed,
                    moving=moving, skin=skin)

    def porosity_of(n: int) -> float:
        return float(1.0 - (cum[n - 1] if n else block_volume_balls) / box_volume)

    def n_for(por: float) -> int:  # smallest count with nominal porosity <= por
        return int(min(len(cum), np.searchsorted(cum, (1.0 - por) * box_volume) + 1))

    def run(n: int) -> RelaxResult:
        """The relaxation of the ``n`` soil balls of lowest ``O_i``; if it stalls with a few of
        them caged against the fixed blocks, of the rest (``dropped[n]`` lists the caged)."""
        if n in results:
            return results[n]
        idx = np.sort(order[:n])
        thr = float(O[order[n - 1]]) if n else 0.0
        res = relax_soil(soil_pos[idx], r[idx], block_pos, block_r,
                         desc=f"relaxing soil (threshold {100 * thr:.1f} %)", **relax_kw)
        record(n, thr, res, porosity_of(n))
        dropped[n] = np.zeros(0, np.int64)
        caged = None
        if not res.converged and n:
            caged = caged_balls(res, r[idx], block_pos, block_r, diameter=diameter,
                                height=height, tol=tol)
            runs[-1]["caged"] = int(caged.sum())
        if caged is not None and may_take_out(int(caged.sum()), n):
            # as in compacted (docs/pack.md, *Caged soil balls*): balls wedged against small
            # fixed blocks stall the whole set; take them out and relax the rest from where the
            # stalled run left it; nothing takes their room (the porosity counts without them)
            dropped[n] = idx[caged]
            runs[-1]["caged_retried"] = True
            res = relax_soil(res.pos[~caged], r[idx[~caged]], block_pos, block_r,
                             desc=f"relaxing soil (threshold {100 * thr:.1f} %) without "
                                  f"{int(caged.sum())} caged balls", **relax_kw)
            record(n, thr, res, porosity_kept(n), trapped_removed=int(caged.sum()))
        results[n] = res
        return res

    def record(n_soil: int, thr: float, res: RelaxResult, por: float, **extra) -> None:
        runs.append({"threshold_pct": 100 * thr, "n_soil": int(n_soil), "porosity": por,
                     "converged": bool(res.converged), "max_overlap": float(res.max_overlap),
                     "iterations": int(res.iterations), "reason": res.reason,
                     "n_moving": res.n_moving, **extra})
        _log.info("relaxation at threshold %.1f %% (porosity %.3f%s): %s, max overlap %.3f after "
                  "%d steps", 100 * thr, por,
                  f", {extra['trapped_removed']} caged balls out" if extra else "", res.reason,
                  res.max_overlap, res.iterations)

    def porosity_kept(n: int) -> float:  # of the n lowest-O_i balls less those taken out as caged
        return porosity_of(n) + float(v_s[dropped[n]].sum()) / box_volume

    def choice(n: int) -> ThresholdChoice:
        keep = np.zeros(len(O), bool)
        keep[order[:n]] = True
        keep[dropped[n]] = False
        if len(dropped[n]):
            _log.warning("relaxed: %d soil balls caged against fixed blocks taken out (limit %d); "
                         "porosity (ball volumes) %.4f instead of %.4f", len(dropped[n]),
                         int(caged_limit(n)), porosity_kept(n),
                         porosity_of(n))
        return ThresholdChoice(float(O[order[n - 1]]), keep, results[n].pos, porosity_kept(n),
                               results[n], runs, trapped_removed=len(dropped[n]))

    if run(n_target).converged:
        return choice(n_target)
    # --- bracket the densest set that relaxes: step the porosity up, then bisect
    lo, hi, step = None, n_target, 0.01
    while True:
        n = min(hi - 1, max(n_zero, n_for(target_porosity + step)))
        if n <= n_zero:
            if run(n_zero).converged:
                lo = n_zero
            break
        if run(n).converged:
            lo = n
            break
        hi, step = n, 2.0 * step
    if lo is not None:
        while hi - lo > 1 and porosity_of(lo) - porosity_of(hi) > resolution:
            mid = (lo + hi) // 2
            if run(mid).converged:
                lo = mid
            else:
                hi = mid
    if lo is None:
        fail = results[n_zero]
        msg = (f"target porosity {target_porosity:.3f} cannot be reached without overlaps: even "
               f"the {n_zero} soil balls that overlap no block (threshold 0 %) do not relax to a "
               f"max overlap <= {100 * tol:g} % of the smaller radius (left "
               f"{100 * fail.max_overlap:.0f} %); check the soil fill (soil.radius_mm) or raise "
               "sample.max_overlap")
        raise PorosityUnreachable(msg, runs, None)
    fail, lowest = results[hi], porosity_kept(lo)
    n_caged = next((run_["caged"] for run_ in runs if run_["n_soil"] == hi and "caged" in run_), 0)
    if len(dropped[hi]):
        why = f", even with its {n_caged} caged soil balls taken out"
    elif n_caged:
        why = (f"; {n_caged} of its soil balls stay caged against the fixed blocks, more than "
               f"the {100 * TRAPPED_MAX_FRACTION:g} % that may be taken out")
    else:
        why = ""
    thr_lo = 100 * float(O[order[lo - 1]]) if lo else 0.0
    caged_lo = f", {len(dropped[lo])} caged soil balls taken out" if len(dropped[lo]) else ""
    msg = (f"target porosity {target_porosity:.3f} cannot be reached without overlaps: soil balls "
           f"kept by Eq. 20 up to a threshold of {100 * O[order[hi - 1]]:.1f} % (porosity "
           f"{porosity_of(hi):.3f}) still overlap by {100 * fail.max_overlap:.0f} % of the smaller "
           f"radius after relaxation (allowed: sample.max_overlap = {100 * tol:g} %{why}); the lowest "
           f"porosity reached overlap-free is {lowest:.3f} (threshold {thr_lo:.1f} %{caged_lo})")
    raise PorosityUnreachable(msg, runs, lowest)


def curve_feasibility(curve: list, runs: list) -> list:
    """Mark each row of the porosity curve as relaxable (True), not (False) or untested (None).

    A row is relaxable when it keeps no more soil balls than a relaxation that converged (a subset
    of an overlap-free set is overlap-free; for a run with ``trapped_removed`` the row's set less
    those caged balls), not relaxable when it keeps at least as many as one that stalled (and was
    not relaxed again without caged balls: ``caged_retried``). ``n_soil`` of a run is the
    threshold's count, caged balls included. Adds ``after_balancing_ok`` to copies of the rows.
    """
    ok_n = [r["n_soil"] for r in runs if r["converged"]]
    bad_n = [r["n_soil"] for r in runs if not r["converged"] and not r.get("caged_retried")]
    out = []
    for row in curve:
        row = dict(row)
        if ok_n and row["n_soil"] <= max(ok_n):
            row["after_balancing_ok"] = True
        elif bad_n and row["n_soil"] >= min(bad_n):
            row["after_balancing_ok"] = False
        else:
            row["after_balancing_ok"] = None
        out.append(row)
    return out


def plot_threshold_curve(path, curve: list, runs: list, target: float, *, chosen_pct=None,
                         paper_pct=None, lowest=None, tol=0.02):
    """``porosity_curve.png``: porosity against the Eq. 20 threshold (cf. Fig. 13b), with the
    relaxations tried, the target and the chosen (or lowest reachable) point."""
    import matplotlib

    matplotlib.use("Agg")
    from pathlib import Path

    import matplotlib.pyplot as plt

    t = np.array([r["threshold_pct"] for r in curve])
    p = np.array([r["porosity"] for r in curve])
    fig, ax = plt.subplots(figsize=(7, 4.8))
    ax.plot(t, p, "-", color="0.6", lw=1, label="1 - sum V_ball / V_box of the kept set")
    ax.plot(t, [r["porosity_union"] for r in curve], "s--", color="0.75", ms=4,
            label="before balancing (union of balls)")
    for flag, mk, col, lab in ((True, "o", "tab:green", "after balancing, overlap-free"),
                               (False, "x", "tab:red", f"jammed: overlaps > {100 * tol:g} % left"),
                               (None, "o", "0.6", "not relaxed")):
        sel = [i for i, r in enumerate(curve) if r.get("after_balancing_ok") is flag]
        if sel:
            ax.plot(t[sel], p[sel], mk, color=col, mfc="none" if flag is None else col, label=lab)
    if runs:
        rt = [r["threshold_pct"] for r in runs]
        rp = [r["porosity"] for r in runs]
        ax.scatter(rt, rp, marker="D", s=28, c=["tab:green" if r["converged"] else "tab:red"
                                                for r in runs], zorder=3,
                   label="relaxations of the threshold search")
    ax.axhline(target, color="k", lw=1, ls=":", label=f"target {target:.3f}")
    if lowest is not None:
        ax.axhline(lowest, color="tab:red", lw=1, ls="-.", label=f"lowest reachable {lowest:.3f}")
    if chosen_pct is not None:
        ax.axvline(chosen_pct, color="tab:green", lw=1, label=f"chosen threshold {chosen_pct:.1f} %")
    if paper_pct is not None:
        ax.axvline(paper_pct, color="0.5", lw=1, ls="--", label=f"paper {paper_pct:g} %")
    ax.set_xlabel("deletion threshold of O_i, Eq. 20 (%)")
    ax.set_ylabel("sample porosity (ball volumes, fractured set)")
    ax.set_title("porosity vs overlap threshold after balancing (cf. Fig. 13b)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
