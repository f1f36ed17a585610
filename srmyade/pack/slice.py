"""A coaxial sub-cylinder of a built sample, with whole blocks only: a slice of the paper sample.

The paper's 560 x 400 mm sample (~5.5 M balls) does not fit YADE's memory here (~1 kB per bond,
~16 M bonds); a slice of it keeps the paper sample's own blocks, resolution and density at a
size that runs (issue 18: the 500-step timing, a medium sample cut from the real one).

Usage::

    python -m srmyade.pack.slice SAMPLE_DIR --diameter-mm 280 --height-mm 200 --out DIR

A block is kept when every one of its balls lies inside the slice (``--cut-blocks``: every ball
inside is kept, cut blocks too), a soil ball when it does; the slice's box is the sub-cylinder
(floor at z = 0, split at mid-height).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from srmyade.errors import InputError
from srmyade.pack.resolution import policy_record
from srmyade.pack.sample_io import load_sample, save_sample
from srmyade.pack.soil import ball_porosity, union_porosity
from srmyade.provenance import provenance, write_json

__all__ = ["slice_sample", "write_slice", "main"]

_BLOCK_ARRAYS = ("block_size_mm", "block_volume_mm3", "block_class", "block_generated_index",
                 "block_pos", "block_rotation")
_FRACTURE_ARRAYS = ("frac_center_world", "frac_half_extents", "frac_rotation_world")


def slice_sample(arrays: dict, diameter: float, height: float, z0: float | None = None, *,
                 whole_blocks: bool = True, max_soil_overlap: float | None = None) -> dict:
    """The sample arrays of the coaxial cylinder ``diameter x height`` starting at ``z0``.

    Parameters
    ----------
    arrays : dict
        ``sample.npz`` arrays (SI).
    diameter, height : float
        The slice (m); at most the sample's box.
    z0 : float, optional
        Height of the slice's floor above the box floor (m); default: centred in the box.
    whole_blocks : bool
        True: a block is kept whole or not at all (the slice has holes where the cut blocks
        were). False: every ball inside is kept, so blocks the slice's wall cuts keep their
        inner part (the parent's density, for timing; their sizes are the whole blocks').
    max_soil_overlap : float, optional
        Drop the soil balls whose Eq. 20 overlap degree (``soil_overlap_degree``) is above this
        (0: only soil touching no block): a `paper`-protocol sample without its balancing then
        does not blow its blocks apart in the first steps (for timing a scene at rest).

    Returns
    -------
    dict
        ``sample.npz`` arrays of the slice: the kept balls (floor moved to z = 0), their bonds
        re-indexed, the kept blocks and their fractures, the slice's box (split at mid-height).

    Raises
    ------
    InputError
        A slice larger than the box, or one that keeps no ball.
    """
    D, H = float(arrays["box_diameter"]), float(arrays["box_height"])
    floor = float(arrays["box_floor_z"])
    if not (0 < diameter <= D * (1 + 1e-9) and 0 < height <= H * (1 + 1e-9)):
        raise InputError(f"slice {1e3 * diameter:g} x {1e3 * height:g} mm: it must fit the sample's "
                         f"box {1e3 * D:g} x {1e3 * H:g} mm")
    z0 = 0.5 * (H - height) if z0 is None else float(z0)
    if z0 < 0 or z0 + height > H * (1 + 1e-9):
        raise InputError(f"slice floor {1e3 * z0:g} mm + height {1e3 * height:g} mm leaves the box "
                         f"(height {1e3 * H:g} mm)")
    pos, r = arrays["ball_pos"], arrays["ball_radius"]
    own = arrays["ball_owner"].astype(np.int64)
    z = pos[:, 2] - floor - z0
    inside = ((np.hypot(pos[:, 0], pos[:, 1]) + r <= 0.5 * diameter) & (z - r >= 0)
              & (z + r <= height))
    n_blocks = len(arrays["block_size_mm"])
    out_of = np.zeros(n_blocks, bool)  # blocks with any ball outside
    np.logical_or.at(out_of, own[(own >= 0) & ~inside], True)
    has_balls = np.bincount(own[own >= 0], minlength=n_blocks) > 0
    if whole_blocks:
        kept_block = ~out_of & has_balls
        keep = np.where(own >= 0, kept_block[np.maximum(own, 0)], inside)
    else:
        keep = inside
        kept_block = np.zeros(n_blocks, bool)
        kept_block[own[keep & (own >= 0)]] = True
    if max_soil_overlap is not None:
        if "soil_overlap_degree" not in arrays:
            raise InputError("max_soil_overlap needs the sample's soil_overlap_degree; rebuild it")
        O_ = np.zeros(len(r))
        O_[own < 0] = arrays["soil_overlap_degree"]
        keep &= (own >= 0) | (O_ <= float(max_soil_overlap))
    if not keep.any():
        raise InputError(f"a {1e3 * diameter:g} x {1e3 * height:g} mm slice keeps no ball")
    new_ball = np.full(len(r), -1, np.int64)
    new_ball[keep] = np.arange(int(keep.sum()))
    new_block = np.full(n_blocks, -1, np.int64)
    new_block[kept_block] = np.arange(int(kept_block.sum()))
    out = {k: v for k, v in arrays.items()}
    p = pos[keep].copy()
    p[:, 2] -= floor + z0
    out["ball_pos"] = p
    out["ball_radius"] = r[keep]
    o = own[keep]
    out["ball_owner"] = np.where(o >= 0, new_block[np.maximum(o, 0)], -1).astype(np.int64)
    for k in ("ball_in_void", "ball_radius_final"):
        if k in arrays:
            out[k] = arrays[k][keep]
    for k in ("bonds", "bonds_intact"):
        if k in arrays:
            b = np.asarray(arrays[k], np.int64).reshape(-1, 2)
            b = b[keep[b[:, 0]] & keep[b[:, 1]]]
            out[k] = new_ball[b]
    if "soil_overlap_degree" in arrays:
        out["soil_overlap_degree"] = arrays["soil_overlap_degree"][keep[own < 0]]
    for k in _BLOCK_ARRAYS:
        if k in arrays:
            out[k] = arrays[k][kept_block]
    if "block_pos" in out:
        out["block_pos"] = out["block_pos"] - np.array([0.0, 0.0, floor + z0])
    if "frac_block" in arrays and len(arrays["frac_block"]):
        fk = kept_block[arrays["frac_block"]]
        for k in _FRACTURE_ARRAYS:
            if k in arrays:
                out[k] = arrays[k][fk]
        out["frac_block"] = new_block[arrays["frac_block"][fk]]
        if "frac_center_world" in out:
            out["frac_center_world"] = out["frac_center_world"] - np.array([0.0, 0.0, floor + z0])
    out["box_diameter"] = np.float64(diameter)
    out["box_height"] = np.float64(height)
    out["box_split_z"] = np.float64(0.5 * height)
    out["box_floor_z"] = np.float64(0.0)
    return out


def _slice_policy(parent: dict | None, s: dict) -> dict | None:
    """The parent's resolution policy with its per-class counts redone over the slice's blocks."""
    if not parent or not parent.get("classes"):
        return None
    from types import SimpleNamespace

    rows = parent["classes"]
    bb = SimpleNamespace(
        resolution_by_size=[SimpleNamespace(d_max_mm=r["D_max_mm"], rmax_over_D=r["rmax_over_D"])
                            for r in rows[:-1]],
        rmax_over_D=rows[-1]["rmax_over_D"], rmin_over_rmax=parent.get("rmin_over_rmax", 0.4))
    if "bonds_intact" not in s:
        return None
    return policy_record(bb, s, parent.get("calibration_rmax_over_D"))


def write_slice(sample_dir, out_dir, diameter: float, height: float,
                z0: float | None = None, *, whole_blocks: bool = True,
                max_soil_overlap: float | None = None) -> Path:
    """Slice ``SAMPLE_DIR/sample.npz`` into ``OUT/sample.npz`` + ``OUT/sample.json`` (counts,
    porosity on ball volumes, the parent sample and the slice's place in it)."""
    arrays = load_sample(sample_dir)
    s = slice_sample(arrays, diameter, height, z0, whole_blocks=whole_blocks,
                     max_soil_overlap=max_soil_overlap)
    out = Path(out_dir)
    path = save_sample(out / "sample.npz", s)
    own, void = s["ball_owner"], s.get("ball_in_void", np.zeros(len(s["ball_owner"]), bool))
    v_box = np.pi * 0.25 * diameter ** 2 * height
    parent_meta = Path(sample_dir) / "sample.json"
    parent = json.loads(parent_meta.read_text()) if parent_meta.is_file() else {}
    por = ball_porosity(s)
    if "block_volume_mm3" in s:
        v_blocks = float(np.sum(s["block_volume_mm3"])) * 1e-9
    else:  # a hand-made sample: the block balls' volume
        v_blocks = float(np.sum(4 / 3 * np.pi * s["ball_radius"][(own >= 0) & ~void] ** 3))
    info = {
        "slice_of": str(Path(sample_dir).resolve()),
        "slice": {"diameter_mm": 1e3 * diameter, "height_mm": 1e3 * height,
                  "whole_blocks": bool(whole_blocks), "max_soil_overlap": max_soil_overlap,
                  "z0_mm": 1e3 * (0.5 * (float(arrays["box_height"]) - height) if z0 is None else z0)},
        "counts": {"n_balls": int(len(own)), "n_block_balls": int(np.count_nonzero(own >= 0)),
                   "n_soil_balls": int(np.count_nonzero(own < 0)),
                   "n_blocks": int(len(s["block_size_mm"])), "n_bonds": int(len(s["bonds"])),
                   "n_bonds_intact": int(len(s.get("bonds_intact", []))),
                   "n_fractures": int(len(s.get("frac_block", [])))},
        "vbp_reached_pct": 100 * v_blocks / v_box,
        "porosity": union_porosity(s["ball_pos"][~void], s["ball_radius"][~void], v_box),
        "porosity_balls": por, "porosity_paper": por,
        "soil_protocol": parent.get("soil_protocol"),
        # the parent's was measured over its whole box; a slice's own is not measured
        "locked_in_mean_stress_kpa": None,
        "parent_locked_in_mean_stress_kpa": parent.get("locked_in_mean_stress_kpa"),
        "resolution_policy": _slice_policy(parent.get("resolution_policy"), s),
    }
    write_json(out / "sample.json", provenance(None, stage="slice", **info))
    return path


def main(argv: list[str] | None = None) -> int:
    """``python -m srmyade.pack.slice SAMPLE_DIR --diameter-mm D --height-mm H --out DIR``."""
    ap = argparse.ArgumentParser(prog="python -m srmyade.pack.slice", description=__doc__.split("\n\n")[0])
    ap.add_argument("sample_dir")
    ap.add_argument("--diameter-mm", type=float, required=True)
    ap.add_argument("--height-mm", type=float, required=True)
    ap.add_argument("--z0-mm", type=float, default=None, help="slice floor above the box floor "
                                                              "(default: centred)")
    ap.add_argument("--cut-blocks", action="store_true",
                    help="keep every ball inside, also of blocks the slice cuts (default: whole "
                         "blocks only)")
    ap.add_argument("--max-soil-overlap", type=float, default=None,
                    help="drop soil balls with an Eq. 20 overlap degree above this (0-1)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    path = write_slice(a.sample_dir, a.out, 1e-3 * a.diameter_mm, 1e-3 * a.height_mm,
                       None if a.z0_mm is None else 1e-3 * a.z0_mm, whole_blocks=not a.cut_blocks,
                       max_soil_overlap=a.max_soil_overlap)
    meta = json.loads((Path(a.out) / "sample.json").read_text())
    c = meta["counts"]
    print(f"slice -> {path}: {c['n_blocks']} blocks, {c['n_block_balls']} block balls, "
          f"{c['n_soil_balls']} soil balls, {c['n_bonds']} bonds, VBP {meta['vbp_reached_pct']:.1f} %, "
          f"porosity (ball volumes) {meta['porosity_balls']:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
