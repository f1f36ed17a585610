"""Benchmark of thin fractures, close fracture pairs and pressed pairs (issue 21) on phantoms.

Each case is a phantom of 150 x 200 x 200 voxels of 0.6 x 0.45 x 0.45 mm (the paper's voxel)
with 8 blocks (two pressed pairs of unequal blocks, D2/D1 = 0.5-0.85), 2-3 fractures per block
of 0.8-3 mm thickness, half of them as parallel pairs 1-4 voxels apart. The paper config runs
in-process (roundness off). Prints fracture recall/precision by thickness (voxels along the
normal), l_fa/l_fb/l_fc errors, separation of close pairs by gap, pair volume errors and time.

Usage: python benchmarks/bench_ct_thin.py [--cases 6] [--seed0 100] [--out DIR]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

#: the phantom of the cases (make_phantom keyword arguments)
CASE = dict(shape=(150, 200, 200), spacing_mm=(0.6, 0.45, 0.45), n_blocks=8, size_range_mm=(20.0, 30.0),
            n_pressed_pairs=2, press=0.08, pair_size_ratio=(0.5, 0.85), fracture_min_block_mm=20.0,
            fractures_per_block=(2, 3), fracture_thickness_mm=(0.8, 3.0), fracture_pair_fraction=0.5,
            fracture_pair_gap_vox=(1.0, 4.0), fracture_clearance_mm=2.0, fracture_length_frac=(0.3, 0.55))
THICK_BINS = [(0.0, 2.0), (2.0, 3.0), (3.0, 4.0), (4.0, 99.0)]
GAP_BINS = [(1.0, 2.0), (2.0, 3.0), (3.0, 4.0)]
#: parallel fractures with a rock bridge narrower than this (voxels) are one fracture in the resolvable scoring
MIN_GAP_VOX = 2.0


def run_case(seed: int, out: Path, cfg) -> dict:
    """Segment one phantom; return matched truth/detections and timing."""
    from srmyade.ct import make_phantom, segment_to_dir
    from srmyade.ct.evaluate import match_blocks, match_fractures, read_rows, score_fractures

    kw = dict(CASE)
    vol, sp, truth = make_phantom(kw.pop("shape"), kw.pop("spacing_mm"), seed=seed, **kw)
    t0 = time.perf_counter()
    summary = segment_to_dir((vol, sp), out, cfg=cfg)
    wall = time.perf_counter() - t0
    rows, frows = read_rows(out / "blocks.csv"), read_rows(out / "fractures.csv")
    bmatch = match_blocks(rows, truth)
    tf, fmatch = match_fractures(frows, truth)
    return {"truth": truth, "rows": rows, "frows": frows, "bmatch": bmatch, "tf": tf, "fmatch": fmatch,
            "resolvable": score_fractures(frows, truth, min_gap_vox=MIN_GAP_VOX), "wall_s": wall, "summary": summary}


def _pct(a: int, b: int) -> str:
    return f"{100.0 * a / b:.0f} % ({a}/{b})" if b else "–"


def thickness_table(entries: list[tuple[dict, dict | None]]) -> None:
    """Print recall and l_fa/l_fb/l_fc errors by thickness (voxels) of (truth entry, matched row or None)."""
    print("| thickness (voxels) | truth | recall | l_fa err mm | l_fb err mm | l_fc err mm | l_fc err (voxels) |")
    print("|---|---|---|---|---|---|---|")
    for lo, hi in THICK_BINS:
        sel = [(f, r) for f, r in entries if lo <= f["thickness_vox"] < hi]
        hit = [(f, r) for f, r in sel if r is not None]
        errs = {k: np.array([float(r[k]) - f[k] for f, r in hit]) for k in ("lfa_mm", "lfb_mm", "lfc_mm")}
        vox = np.array([(float(r["lfc_mm"]) - f["lfc_mm"]) * f["thickness_vox"] / f["lfc_mm"] for f, r in hit])

        def fmt(e):
            return f"{np.mean(np.abs(e)):.2f} (max {np.max(np.abs(e)):.2f})" if len(e) else "–"

        print(f"| {lo:g}–{hi:g} | {len(sel)} | {_pct(len(hit), len(sel))} | {fmt(errs['lfa_mm'])} | "
              f"{fmt(errs['lfb_mm'])} | {fmt(errs['lfc_mm'])} | {fmt(vox)} |")


def report(cases: list[dict]) -> None:
    """Print the tables (markdown): strict and resolvable fracture scoring, close pairs, pressed pairs."""
    tf = [(f, c["frows"][m] if m >= 0 else None) for c in cases for f, m in zip(c["tf"], c["fmatch"])]
    n_det = sum(len(c["frows"]) for c in cases)
    n_tp = sum(m >= 0 for c in cases for m in c["fmatch"])
    sp_min = min(cases[0]["truth"]["spacing_mm"])
    print("Strict: every fracture of a pair is one truth entry, matched one to one.\n")
    thickness_table(tf)
    big = [(f, r) for f, r in tf if f["thickness_vox"] >= 2.0]
    print(f"\nstrict recall (>= 2 voxels): {_pct(sum(r is not None for _f, r in big), len(big))}; "
          f"recall (all): {_pct(n_tp, len(tf))}; precision (all detections): {_pct(n_tp, n_det)}")
    print(f"\nResolvable: a pair less than {MIN_GAP_VOX:g} voxels apart is one truth entry (their union; "
          "thickness = summed apertures).\n")
    rv = [(f, c["frows"][m] if m >= 0 else None) for c in cases
          for f, m in zip(c["resolvable"]["truth"], c["resolvable"]["match"])]
    thickness_table(rv)
    big = [(f, r) for f, r in rv if f["thickness_vox"] >= 2.0]
    n_true = sum(c["resolvable"]["n_true"] for c in cases)
    n_union = sum(len(f["members"]) > 1 for f, _r in rv)
    print(f"\nresolvable recall (>= 2 voxels): {_pct(sum(r is not None for _f, r in big), len(big))}; "
          f"recall (all): {_pct(sum(r is not None for _f, r in rv), len(rv))}; precision (all detections): "
          f"{_pct(n_true, n_det)}; unions {n_union}, resolved members of unions "
          f"{sum(c['resolvable']['n_resolved_extra'] for c in cases)}")
    close_pair_table(cases)
    pressed_pair_table(cases)
    allb = sum(len(c["truth"]["blocks"]) for c in cases)
    print(f"\nblocks found {sum(k >= 0 for c in cases for k in c['bmatch'])}/{allb}; "
          f"segment time per case {np.mean([c['wall_s'] for c in cases]):.1f} s "
          f"(max {max(c['wall_s'] for c in cases):.1f} s), smallest voxel {sp_min} mm")


def close_pair_table(cases: list[dict]) -> None:
    """Print, per bin of rock-bridge width (voxels), the share of parallel pairs found as two (strict)."""
    print("\n| close pair gap (voxels) | pairs | both found separately |")
    print("|---|---|---|")
    pairs = [(c, i, f) for c in cases for i, f in enumerate(c["tf"]) if "pair" in f]
    for lo, hi in GAP_BINS:
        sel = []
        for c, i, f in pairs:
            if not lo <= f["gap_vox"] < hi:
                continue
            mates = [k for k, g in enumerate(c["tf"]) if g["block"] == f["block"] and g.get("pair") is not None
                     and g is not f and np.allclose(g["rotation"], f["rotation"])]
            if i < min(mates, default=i):
                sel.append(c["fmatch"][i] >= 0 and all(c["fmatch"][k] >= 0 for k in mates))
        print(f"| {lo:g}–{hi:g} | {len(sel)} | {_pct(sum(sel), len(sel))} |")


def pressed_pair_table(cases: list[dict]) -> None:
    """Print the volume errors of the blocks of pressed pairs (against the partial-volume truth)."""
    print("\n| pressed pairs | blocks | found | |dV/V| mean | |dV/V| max |")
    print("|---|---|---|---|---|")
    errs, found, nb = [], 0, 0
    for c in cases:
        for b, k in zip(c["truth"]["blocks"], c["bmatch"]):
            if b["partner"] < 0:
                continue
            nb += 1
            if k >= 0:
                found += 1
                errs.append(float(c["rows"][k]["volume_mm3"]) / b["volume_voxel_mm3"] - 1.0)
    e = np.abs(errs) * 100
    print(f"| touching | {nb} | {found} | {e.mean():.1f} % | {e.max():.1f} % |")
    print(f"\nfound pressed blocks within 3 %: {int((e < 3).sum())}/{found}; signed dV/V (%): "
          + ", ".join(f"{100 * x:+.1f}" for x in sorted(errs)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=6)
    ap.add_argument("--seed0", type=int, default=100)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    from srmyade.config import load_config

    cfg = load_config("paper").ct
    cfg.roundness = False
    out = Path(args.out or tempfile.mkdtemp(prefix="bench_ct_thin_"))
    cases = [run_case(args.seed0 + i, out / f"case_{i}", cfg) for i in range(args.cases)]
    report(cases)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
