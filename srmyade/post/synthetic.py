"""Synthetic run directories with known answers, for tests, docs and trying ``analyze``.

The curves follow a simple closed form whose peak, stages, residual and band are known exactly:

* τ(δ) = τp (1 − (1 − δ/δp)²) up to the peak δp, then τr + (τp − τr) exp(−(δ − δp)/λ), with
  τp = c + σ tan φ (so a Mohr-Coulomb fit over several stresses returns c and φ);
* δv(δ) = −a (2u − u²), u = δ/δA, up to the maximum contraction a at δA, then
  −a + k (δ − δA)² / (δ − δA + 1 mm) (dilation; contraction negative);
* cumulative cracks: a logistic in δ centred at δp, 80 % tensile;
* rotation snapshots: balls on a jittered grid of the x–z mid-section; |θy| ≈ 0.3 rad inside a
  band of given thickness centred on the ring split, ≈ 0.01 rad outside.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["synthetic_curve", "write_synthetic_run"]


def synthetic_curve(shear_disp_mm, *, peak_kpa: float, peak_disp_mm: float, residual_kpa: float,
                    softening_mm: float, contraction_mm: float, contraction_disp_mm: float,
                    dilation_rate: float) -> tuple[np.ndarray, np.ndarray]:
    """(shear_stress_kpa, vertical_disp_mm) of the closed-form test curve at ``shear_disp_mm``."""
    d = np.asarray(shear_disp_mm, dtype=float)
    u = np.minimum(d / peak_disp_mm, 1.0)
    tau = np.where(d <= peak_disp_mm, peak_kpa * (1.0 - (1.0 - u) ** 2),
                   residual_kpa + (peak_kpa - residual_kpa) * np.exp(-(d - peak_disp_mm) / softening_mm))
    w = np.minimum(d / contraction_disp_mm, 1.0)
    e = np.maximum(d - contraction_disp_mm, 0.0)
    dv = -contraction_mm * (2.0 * w - w ** 2) + dilation_rate * e ** 2 / (e + 1.0)
    return tau, dv


def write_synthetic_run(out_dir, *, variant: str = "fractured", normal_stress_kpa: float = 300.0,
                        cohesion_kpa: float = 30.0, friction_deg: float = 35.0,
                        total_disp_mm: float = 15.0, record_mm: float = 0.05,
                        peak_disp_mm: float = 4.0, contraction_disp_mm: float = 1.5,
                        contraction_mm: float | None = None, residual_ratio: float = 0.8,
                        noise_kpa: float = 0.0, band_mm: dict | None = None, n_cracks: int | None = None,
                        stop_at_mm: float | None = None, status: str | None = None,
                        seed: int = 0) -> Path:
    """Write a run directory ``<out_dir>/<variant>_<stress>kpa`` with the closed-form curves.

    Parameters
    ----------
    out_dir : parent directory
    variant, normal_stress_kpa : identity of the run
    cohesion_kpa, friction_deg : set the peak τp = c + σ tan φ
    total_disp_mm, record_mm : target displacement and record spacing
    peak_disp_mm, contraction_disp_mm, contraction_mm, residual_ratio : curve shape
        (default contraction 0.05 mm + 0.8 µm per kPa: more contraction at higher stress)
    noise_kpa : standard deviation of Gaussian noise added to τ (0: exact)
    band_mm : dict, optional
        shear displacement (mm) -> band thickness (mm): one rotation snapshot each.
    n_cracks : cracks at the end of the full test (default 100 + σ/kPa)
    stop_at_mm : stop the records there (an early-stopped run)
    status : summary.json status; None writes ``ok`` for a full run and no summary.json for an
        early stop (as a killed run leaves it)
    seed : int

    Returns
    -------
    Path of the run directory.
    """
    rng = np.random.default_rng(seed)
    run = Path(out_dir) / f"{variant}_{normal_stress_kpa:g}kpa"
    run.mkdir(parents=True, exist_ok=True)
    sigma = float(normal_stress_kpa)
    if contraction_mm is None:
        contraction_mm = 0.05 + 0.0008 * sigma
    if n_cracks is None:
        n_cracks = int(100 + sigma)
    peak = cohesion_kpa + sigma * np.tan(np.radians(friction_deg))
    end = total_disp_mm if stop_at_mm is None else min(stop_at_mm, total_disp_mm)
    d = np.round(np.arange(0.0, end + 0.5 * record_mm, record_mm), 10)
    tau, dv = synthetic_curve(d, peak_kpa=peak, peak_disp_mm=peak_disp_mm,
                              residual_kpa=residual_ratio * peak, softening_mm=0.3 * total_disp_mm,
                              contraction_mm=contraction_mm, contraction_disp_mm=contraction_disp_mm,
                              dilation_rate=0.02)
    if noise_kpa > 0:
        tau = tau + rng.normal(0.0, noise_kpa, d.size)
    velocity = 0.01  # mm per s of simulated time
    t = d / velocity
    frac = 1.0 / (1.0 + np.exp(-(d - peak_disp_mm) / (0.1 * total_disp_mm)))
    frac = (frac - frac[0]) / (1.0 / (1.0 + np.exp(-(total_disp_mm - peak_disp_mm) /
                                                  (0.1 * total_disp_mm))) - frac[0])
    n_t = np.floor(0.8 * n_cracks * frac).astype(int)
    n_s = np.floor(0.2 * n_cracks * frac).astype(int)
    sn = sigma * (1.0 + 0.005 * np.sin(d))
    cols = ["time_s", "shear_disp_mm", "vertical_disp_mm", "shear_stress_kpa", "normal_stress_kpa",
            "cracks_tensile", "cracks_shear", "unbalanced_force"]
    rows = np.column_stack([t, d, dv, tau, sn, n_t, n_s, np.full(d.size, 0.01)])
    lines = [",".join(cols)] + [",".join(f"{v:.6g}" if j < 5 or j == 7 else str(int(v))
                                         for j, v in enumerate(r)) for r in rows]
    (run / "timeseries.csv").write_text("\n".join(lines) + "\n")

    half_w, height, split = 75.0, 100.0, 50.0
    crack_rows = ["time_s,x_mm,y_mm,z_mm,type,shear_disp_mm"]
    for kind, counts in (("tensile", n_t), ("shear", n_s)):
        for k in range(int(counts[-1])):
            i = int(np.searchsorted(counts, k + 1))
            crack_rows.append(f"{t[i]:.6g},{rng.uniform(-half_w, half_w):.3f},"
                              f"{rng.uniform(-half_w, half_w):.3f},{rng.normal(split, 4.0):.3f},"
                              f"{kind},{d[i]:.6g}")
    (run / "cracks.csv").write_text("\n".join(crack_rows) + "\n")

    for disp, thick in (band_mm or {}).items():
        if disp > end:
            continue
        _write_snapshot(run, disp, thick, half_w=half_w, height=height, split=split, rng=rng)

    # the layout of srmyade.run.export_dst: SI numerics, the box heights in sample.npz
    np.savez(run / "sample.npz", box_floor_z=0.0, box_split_z=split / 1000.0,
             box_height=height / 1000.0, box_diameter=2 * half_w / 1000.0)
    spec = {"test": "dst", "variant": variant, "normal_stress_kpa": sigma,
            "numerics": {"shear_displacement": total_disp_mm / 1000.0},
            "provenance": {"config_hash": "synthetic0000000", "created_utc": "2021-01-01T00:00:00+00:00",
                           "versions": {"srmyade": "synthetic", "yade": "2023.02a"}, "seed": seed}}
    (run / "spec.json").write_text(json.dumps(spec, indent=2))
    (run / "yade.log").write_text("synthetic run: no YADE\nSRMYADE_PROGRESS 1.0 done\n")
    if status is None:
        status = "ok" if stop_at_mm is None else None
    if status is not None:
        i = int(np.argmax(tau))
        summary = {"peak_shear_stress_kpa": float(tau[i]), "shear_disp_at_peak_mm": float(d[i]),
                   "normal_stress_kpa": sigma, "variant": variant, "n_balls": 5000, "n_bonds": 9000,
                   "cracks_tensile": int(n_t[-1]), "cracks_shear": int(n_s[-1]), "steps": 123456,
                   "wall_time_s": 60.0, "status": status}
        (run / "summary.json").write_text(json.dumps(summary, indent=2))
    return run


def _write_snapshot(run: Path, disp: float, thick: float, *, half_w: float, height: float,
                    split: float, rng) -> Path:
    r = 1.5
    xs = np.arange(-half_w + r, half_w, 2 * r)
    zs = np.arange(r, height, 2 * r)
    gx, gz = np.meshgrid(xs, zs)
    x = gx.ravel() + rng.uniform(-0.3 * r, 0.3 * r, gx.size)
    z = gz.ravel() + rng.uniform(-0.3 * r, 0.3 * r, gx.size)
    y = rng.uniform(-r, r, x.size)
    rot = np.abs(rng.normal(0.0, 0.01, x.size))
    inside = np.abs(z - split) < 0.5 * thick
    rot[inside] = np.abs(rng.normal(0.3, 0.08, inside.sum()))
    owner = np.where(rng.uniform(size=x.size) < 0.3, 0, -1)
    path = run / "rotations" / f"rot_{disp:07.2f}mm.csv"
    path.parent.mkdir(exist_ok=True)
    body = "\n".join(f"{a:.4f},{b:.4f},{c:.4f},{r:.3f},{o},{q:.6f}"
                     for a, b, c, o, q in zip(x, y, z, owner, rot))
    path.write_text("x_mm,y_mm,z_mm,radius_mm,owner,rot_y_rad\n" + body + "\n")
    return path
