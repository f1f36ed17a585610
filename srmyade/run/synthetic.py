"""Small synthetic ``sample.npz`` files for tests and benchmarks of the run stage.

A real sample comes from :func:`srmyade.pack.build_sample`; this module writes the same layout
(ARCHITECTURE.md, SI units) from simple lattices so the YADE stage can be tested on its own:
soil balls on a jittered FCC lattice inside the cylinder, blocks as spherical clusters of
touching balls on an FCC lattice bonded to their twelve neighbours, an optional planar
fracture slab per block whose balls are ``ball_in_void``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["make_test_sample"]


def _lattice(lo: np.ndarray, hi: np.ndarray, step: float) -> np.ndarray:
    axes = [np.arange(a, b + 1e-12, step) for a, b in zip(lo, hi)]
    g = np.meshgrid(*axes, indexing="ij")
    return np.stack([x.ravel() for x in g], axis=1)


def make_test_sample(out_dir: str | Path, *, diameter: float = 0.08, height: float = 0.06,
                     soil_radius: tuple[float, float] = (0.0024, 0.0025),
                     blocks: list[tuple[tuple[float, float, float], float]] | None = None,
                     block_ball_radius: float = 0.0025, fracture: bool = False,
                     seed: int = 0) -> Path:
    """Write a small ``sample.npz`` in the pack stage's layout.

    Parameters
    ----------
    out_dir : path
        Directory to write ``sample.npz`` into (created).
    diameter, height : float
        Box inner diameter and sample height (m); the split is at mid-height, floor at z = 0.
    soil_radius : (float, float)
        Uniform range of soil radii (m).
    blocks : list of ((x, y, z), radius), optional
        Spherical blocks (centre and radius, m), each a cluster of touching balls of
        ``block_ball_radius`` on an FCC lattice, bonded to its 12 lattice neighbours.
    fracture : bool
        Mark a planar slab |x - x_c| < r_ball through each block centre as ``ball_in_void``:
        its balls and bonds exist only in ``intact``.
    seed : int
        Seed of the jitter and radii.

    Returns
    -------
    Path
        The ``sample.npz`` written.

    Raises
    ------
    ValueError
        Non-positive sizes or a soil radius range that does not fit the box.
    """
    if diameter <= 0 or height <= 0 or min(soil_radius) <= 0 or soil_radius[0] > soil_radius[1]:
        raise ValueError("diameter, height and soil radii must be > 0 with soil_radius[0] <= [1]")
    rng = np.random.default_rng(seed)
    R = 0.5 * diameter
    rs = soil_radius[1]
    step = 2.0 * rs * 1.005  # FCC nearest-neighbour distance: a dense, stable start
    a = step * np.sqrt(2.0)
    cells = _lattice(np.array([-R, -R, rs]), np.array([R, R, height - rs]), a)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) * a
    pts = (cells[:, None, :] + basis[None, :, :]).reshape(-1, 3)
    pts = pts[(np.hypot(pts[:, 0], pts[:, 1]) <= R - rs * 1.05) & (pts[:, 2] <= height - rs)]
    blocks = blocks or []
    pos, rad, own, void = [], [], [], []  # blocks first, then soil
    bonds, bonds_int = [], []
    rb = block_ball_radius
    for k, (c, br) in enumerate(blocks):
        c = np.asarray(c, float)
        ab = 2 * rb * np.sqrt(2.0)
        cl = _lattice(c - br - ab, c + br + ab, ab)
        lat = (cl[:, None, :] + (basis / a * ab)[None, :, :]).reshape(-1, 3)
        lat = lat[np.linalg.norm(lat - c, axis=1) <= br - rb + 1e-12]
        base = len(pos)
        n = len(lat)
        pos.extend(lat)
        rad.extend([rb] * n)
        own.extend([k] * n)
        inv = (np.abs(lat[:, 0] - c[0]) < rb) if fracture else np.zeros(n, bool)
        void.extend(inv)
        d = np.linalg.norm(lat[:, None, :] - lat[None, :, :], axis=2)
        ii, jj = np.nonzero(np.triu(np.isclose(d, 2 * rb), 1))
        for i, j in zip(ii, jj):
            bonds_int.append((base + i, base + j))
            if not (inv[i] or inv[j]):
                bonds.append((base + i, base + j))
        # soil points inside the block (with clearance) are removed
        far = np.ones(len(pts), bool)
        far &= np.linalg.norm(pts - c, axis=1) > br + rs
        pts = pts[far]
    jitter = (step - 2 * rs) / 2 * 0.9
    pts = pts + rng.uniform(-jitter, jitter, pts.shape)
    r_soil = rng.uniform(soil_radius[0], soil_radius[1], len(pts))
    pts[:, 2] = np.clip(pts[:, 2], r_soil, height - r_soil)  # jitter never pushes through floor/top
    pos.extend(pts)
    rad.extend(r_soil)
    own.extend([-1] * len(pts))
    void.extend([False] * len(pts))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "sample.npz"
    np.savez(path, format_version=np.int64(1), ball_pos=np.asarray(pos, float),
             ball_radius=np.asarray(rad, float), ball_owner=np.asarray(own, np.int64),
             bonds=np.asarray(bonds, np.int64).reshape(-1, 2),
             bonds_intact=np.asarray(bonds_int, np.int64).reshape(-1, 2),
             ball_in_void=np.asarray(void, bool),
             block_size_mm=np.asarray([2e3 * br for _, br in blocks], float),
             box_diameter=np.float64(diameter), box_height=np.float64(height),
             box_split_z=np.float64(0.5 * height), box_floor_z=np.float64(0.0))
    return path
