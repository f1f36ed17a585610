"""Morphology benchmark: time per block of the full descriptor set (and its parts) on real CT
stone meshes (20k–50k faces) and on ~2k-face SH-like candidates; accuracy on analytic shapes.

Run: ``python benchmarks/bench_morphology.py`` (prints tables; figures go to docs/benchmarks.md).
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import trimesh

from srmyade.morphology import describe_mesh, inscribed_radius, principal_axes, roundness
from srmyade.morphology.files import load_mesh

STONES = Path("/work/shared/data/eesd-stones")


def _time(fn, repeat=3):
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def _candidate(seed: int, subdivisions: int = 3) -> trimesh.Trimesh:
    """A rough, star-shaped, SH-like block: icosphere (1280 or 5120 faces) with a random
    low-degree radial perturbation and principal ratios near the paper's."""
    rng = np.random.default_rng(seed)
    m = trimesh.creation.icosphere(subdivisions, 1.0)
    v = m.vertices
    r = 1.0 + sum(rng.normal(0, 0.08 / k) * np.sin(k * (v @ rng.normal(size=3)) + rng.uniform(0, 6))
                  for k in range(1, 6))
    return trimesh.Trimesh(v * r[:, None] * np.array([30.0, 22.0, 15.0]), m.faces, process=False)


def _row(name, mesh, repeat):
    t_all, d = _time(lambda: describe_mesh(mesh), repeat)
    t_fast, _ = _time(lambda: describe_mesh(mesh, roundness=False), repeat)
    t_pca, _ = _time(lambda: principal_axes(mesh), repeat)
    t_ins, r_ins = _time(lambda: inscribed_radius(mesh), repeat)
    t_r, _ = _time(lambda: roundness(mesh, r_ins=r_ins), repeat)
    print(f"{name:<22} {len(mesh.faces):>7} {1e3 * t_all:>9.1f} {1e3 * t_fast:>10.1f} {1e3 * t_pca:>7.1f} "
          f"{1e3 * t_ins:>8.1f} {1e3 * t_r:>9.1f}   D={d['D_mm']:.1f} Sp={d['sphericity']:.3f} "
          f"R={d['roundness']:.3f} r_ins={d['r_ins_mm']:.2f}")


def main() -> None:
    print("## time per block (best of N, ms)")
    print(f"{'mesh':<22} {'faces':>7} {'full':>9} {'no-round':>10} {'PCA':>7} {'r_ins':>8} {'roundness':>9}")
    for f in sorted(STONES.glob("*.stl")):
        _row(f.stem, load_mesh(f, scale=1000.0), 2)
    for s in range(3):
        _row(f"SH-like cand. {s}", _candidate(s), 5)
    _row("SH-like 5k faces", _candidate(9, 4), 3)

    n = 50
    cands = [_candidate(100 + s) for s in range(n)]
    t = time.perf_counter()
    for m in cands:
        describe_mesh(m)
    t_full = (time.perf_counter() - t) / n
    t = time.perf_counter()
    for m in cands:
        describe_mesh(m, roundness=False)
    t_fast = (time.perf_counter() - t) / n
    print(f"\n## generation loop, {n} candidates of {len(cands[0].faces)} faces: "
          f"full {1e3 * t_full:.1f} ms/block, roundness=False {1e3 * t_fast:.1f} ms/block")

    print("\n## accuracy on analytic shapes")
    a = 20.0
    cube = trimesh.creation.box((a, a, a))
    fine = trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(cube.vertices, cube.faces, 1.0))
    d = describe_mesh(fine)
    print(f"cube a=20 ({len(fine.faces)} faces): Sp={d['sphericity']:.4f} (exact 0.8060), "
          f"r_ins={d['r_ins_mm']:.5f} (exact 10), R={d['roundness']:.3f}")
    for sub in (3, 4, 5):
        s = trimesh.creation.icosphere(sub, 10.0)
        d = describe_mesh(s)
        print(f"sphere r=10 ({len(s.faces)} faces): Sp={d['sphericity']:.4f} R={d['roundness']:.4f} "
              f"EI={d['EI']:.4f} FI={d['FI']:.4f} r_ins={d['r_ins_mm']:.4f}")
    for p in (2, 4, 8, 16):
        m = trimesh.creation.icosphere(4, 1.0)
        v = m.vertices / ((np.abs(m.vertices) ** p).sum(axis=1) ** (1 / p))[:, None]
        d = describe_mesh(trimesh.Trimesh(v * [10.0, 8.0, 7.0], m.faces, process=False))
        print(f"superellipsoid p={p:<2} (10,8,7): R={d['roundness']:.3f} Sp={d['sphericity']:.3f} "
              f"r_ins={d['r_ins_mm']:.4f}")


if __name__ == "__main__":
    main()
