"""The single-block specimen of the crushing test (Fig. 15b-c): shape, ball model, sample file.

A block shape (a library entry, or a closed mesh fitted by spherical harmonics) is scaled so that
its intermediate principal extent is ``D`` (the sieve size), filled with bonded balls
(:func:`srmyade.pack.block_balls`) and written as a one-block ``sample.npz`` with its short
principal axis vertical: the block rests on its flat side between the two platens, as in the lab.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srmyade.config import Config
from srmyade.errors import InputError

__all__ = ["Specimen", "library_shape", "mesh_shape", "principal_basis", "specimen_fractures",
           "build_specimen", "write_specimen_sample", "min_width"]


@dataclass
class Specimen:
    """A ball model of the test block.

    Attributes
    ----------
    model : srmyade.pack.BlockBalls
        Balls, bonds (fractured and intact) and void flags, in the shape frame (m).
    basis : ndarray (3, 3)
        Columns = short, intermediate, long principal axes in the shape frame.
    size_m : float
        D, the intermediate principal extent (m).
    rmax_over_D : float
        Resolution of the ball model.
    seed : int
        Seed of the ball model (template rotation and gap filling).
    n_fractures : int
        Cuboid voids cut into the ``fractured`` variant.
    build_s : float
        Wall time of the ball model (s).
    """

    model: object
    basis: np.ndarray
    size_m: float
    rmax_over_D: float
    seed: int
    n_fractures: int
    build_s: float


def principal_basis(shape, n_dirs: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Principal axes of a radial shape's surface points: ``(basis, extents)``.

    ``basis`` columns are the short, intermediate and long axes (right-handed); ``extents`` the
    shape's extents along them (same order, shape units).
    """
    from srmyade.pack import sphere_directions

    u = sphere_directions(n_dirs)
    th, ph = np.arccos(np.clip(u[:, 2], -1.0, 1.0)), np.arctan2(u[:, 1], u[:, 0])
    pts = u * shape.radius(th, ph)[:, None]
    vt = np.linalg.svd(pts - pts.mean(0), full_matrices=False)[2]  # rows: long, inter, short
    basis = vt[::-1].T.copy()
    if np.linalg.det(basis) < 0:
        basis[:, 0] *= -1.0
    return basis, np.ptp(pts @ basis, axis=0)


def _scaled(coeffs, size_m: float):
    from srmyade.pack import RadialShape

    probe = RadialShape.from_sh(coeffs, 1.0)
    _, ext = principal_basis(probe)
    shape = RadialShape.from_sh(coeffs, size_m / ext[1])
    return shape, principal_basis(shape)[0]


def library_shape(size_m: float, *, library: str = "builtin:vcctl", entry: int = 0):
    """Library entry ``entry`` scaled to intermediate extent ``size_m``: ``(shape, basis, name)``."""
    from srmyade.sh import load_library

    lib = load_library(library)
    if not 0 <= entry < len(lib.coeffs):
        raise InputError(f"library entry {entry}: {library} has entries 0..{len(lib.coeffs) - 1}")
    shape, basis = _scaled(lib.coeffs[entry], size_m)
    return shape, basis, str(lib.names[entry])


def mesh_shape(path: str | Path, size_m: float, *, degree: int = 25):
    """A closed mesh (any unit) fitted to degree ``degree`` and scaled to ``size_m``.

    Raises
    ------
    InputError
        Unreadable, not watertight, or not star-shaped from its centroid (less than 99 % of the
        rays cross the surface once): the ball model would not follow the mesh.
    """
    from srmyade.sh.fit import fit_mesh
    from srmyade.sh.meshio import load_mesh

    mesh = load_mesh(path)
    if not mesh.is_watertight:
        raise InputError(f"{path}: the mesh is not watertight (holes or open edges); close it "
                         "(e.g. trimesh.repair.fill_holes or the CT stage's meshes) and retry")
    fit = fit_mesh(mesh, degree)
    if fit.star_fraction < 0.99:
        raise InputError(f"{path}: only {100 * fit.star_fraction:.1f} % of the rays from the "
                         "centroid cross the surface once: the block is not star-shaped, so its "
                         "spherical-harmonic ball model would not follow the mesh")
    shape, basis = _scaled(fit.coeffs, size_m)
    return shape, basis, Path(path).stem


def specimen_fractures(shape, basis, cfg: Config, seed: int, n: int | None = None) -> list:
    """Cuboid fractures of the paper's laws (Eqs. 7-11, 18) inside the block.

    ``n`` defaults to Eq. 18 (``round(V * frequency)``, V in mm^3, at least 1).
    """
    from srmyade.generate.fractures import (
        fracture_rotation,
        orientation_axes,
        place_fractures,
        sample_fracture_sizes,
        sample_orientations,
    )
    from srmyade.pack import shape_volume

    fcfg = cfg.fractures
    b = shape.r_max * 1.02
    lo, hi = -np.full(3, b), np.full(3, b)
    if n is None:
        vol_mm3 = shape_volume(shape.contains, lo, hi, n=96) * 1e9
        n = max(1, int(round(vol_mm3 * fcfg.frequency_per_mm3)))
    rng = np.random.default_rng(seed)
    sizes, _ = sample_fracture_sizes(n, fcfg, rng)
    ang = sample_orientations(n, fcfg, rng)
    rot = basis @ fracture_rotation(orientation_axes(ang[:, 0], ang[:, 1]), rng.uniform(0.0, 2.0 * np.pi, n))
    half = 0.5e-3 * sizes
    centres, _ = place_fractures(half, rot, shape.contains, (lo, hi), rng)
    return [(centres[i], half[i], rot[i]) for i in range(n)]


def build_specimen(shape, basis, size_m: float, rmax_over_D: float, cfg: Config, *, seed: int,
                   fractures=None) -> Specimen:
    """Ball model of the block at ``r_max = rmax_over_D * D`` (other settings: ``cfg.block_balls``)."""
    from srmyade.pack import block_balls, shape_volume, template_packing

    bb = cfg.block_balls
    b = shape.r_max * 1.02
    lo, hi = -np.full(3, b), np.full(3, b)
    vol = shape_volume(shape.contains, lo, hi, n=128)
    template_packing(float(bb.rmin_over_rmax))  # cached; not part of the build time
    r_max = rmax_over_D * size_m
    t0 = time.perf_counter()
    m = block_balls(shape.contains, lo, hi, r_max=r_max, r_min=bb.rmin_over_rmax * r_max,
                    porosity=bb.porosity, fractures=fractures, seed=seed, volume=vol,
                    surface_tol=0.01 * size_m, max_overlap=bb.max_overlap_over_r,
                    bond_gap_over_r=bb.bond_gap_over_r, void_rule=bb.fracture_void_rule)
    return Specimen(m, basis, size_m, rmax_over_D, int(seed), len(fractures or ()),
                    time.perf_counter() - t0)


def upright_positions(spec: Specimen) -> np.ndarray:
    """Ball centres with the short axis vertical (x = intermediate, y = long, z = short), resting
    on z = 0 (m)."""
    m = spec.model
    pos = (m.pos @ spec.basis)[:, [1, 2, 0]]  # right-handed cyclic permutation
    pos[:, 2] -= np.min(pos[:, 2] - m.radius)
    return pos


def min_width(xy: np.ndarray, radius: np.ndarray, n_angles: int = 360) -> float:
    """Smallest caliper width of the balls' horizontal projection (m): the minimum over
    directions of the extent of ``x . u`` plus the ball radii."""
    a = np.linspace(0.0, np.pi, n_angles, endpoint=False)
    u = np.stack([np.cos(a), np.sin(a)], axis=1)
    proj = xy @ u.T
    width = np.max(proj + radius[:, None], axis=0) - np.min(proj - radius[:, None], axis=0)
    return float(width.min())


def write_specimen_sample(out_dir: str | Path, spec: Specimen) -> Path:
    """A one-block ``sample.npz`` (pack layout, SI), short axis vertical; returns ``out_dir``."""
    m = spec.model
    pos = upright_positions(spec)
    ext = float(np.max(np.abs(pos[:, :2])) + m.radius.max())
    height = float(np.max(pos[:, 2] + m.radius))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    np.savez(out / "sample.npz", format_version=np.int64(1), ball_pos=pos, ball_radius=m.radius,
             ball_owner=np.zeros(m.n, np.int64), bonds=np.asarray(m.bonds, np.int64).reshape(-1, 2),
             bonds_intact=np.asarray(m.bonds_intact, np.int64).reshape(-1, 2),
             ball_in_void=np.asarray(m.in_void, bool), block_size_mm=np.array([1e3 * spec.size_m]),
             box_diameter=np.float64(2.2 * ext), box_height=np.float64(1.1 * height),
             box_split_z=np.float64(0.55 * height), box_floor_z=np.float64(0.0))
    return out
