"""Random sequential placement of block ball models in the cylindrical box (Section 4.1)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from srmyade.progress import progress

__all__ = ["Placement", "place_blocks", "balls_outside_cylinder"]


@dataclass
class Placement:
    """Result of :func:`place_blocks`.

    Attributes
    ----------
    index : ndarray (K,) int
        Indices (into the input list) of the placed blocks, in placement order.
    pos : ndarray (K, 3)
        Block-frame origin in the world (box floor centre at the origin, z up).
    rotation : ndarray (K, 3, 3)
        World = ``rotation @ x_block + pos``.
    vbp : float
        Placed block volume / box volume.
    tries : ndarray (K,) int
        Attempts needed per placed block.
    failed : list of int
        Blocks that found no free spot within the try limit.
    """

    index: np.ndarray
    pos: np.ndarray
    rotation: np.ndarray
    vbp: float
    tries: np.ndarray
    failed: list


def balls_outside_cylinder(x, r, diameter, height, tol=0.0):
    """True for balls poking out of the cylinder (floor z = 0) by more than ``tol``."""
    rad = np.hypot(x[:, 0], x[:, 1]) + r
    return (rad > 0.5 * diameter + tol) | (x[:, 2] - r < -tol) | (x[:, 2] + r > height + tol)


def place_blocks(balls, volumes, *, diameter: float, height: float, target_vbp: float,
                 max_tries: int = 2000, seed=None, gap: float = 0.0) -> Placement:
    """Place blocks one by one at random positions and orientations, largest first.

    Parameters
    ----------
    balls : list of (pos (n, 3), radius (n,))
        Ball models in their block frames.
    volumes : array_like (K,)
        Block volumes (for the VBP).
    diameter, height : float
        Box size (same length unit as the balls).
    target_vbp : float
        Stop once the placed volume reaches this fraction of the box volume.
    max_tries : int
        Random attempts per block before it is skipped.
    seed : int, optional
    gap : float
        Smallest allowed gap between balls of different blocks (0: touching allowed).

    Returns
    -------
    Placement

    Notes
    -----
    A candidate pose is rejected when a ball leaves the box or overlaps a ball of a placed
    block. Neighbour blocks are those whose bounding spheres meet the candidate's; each block
    keeps a ``cKDTree`` of its balls in its own frame and the candidate's balls are tested in
    that frame. Random sequential addition of this kind jams near 40-50 % for polydisperse
    blocks (largest first); the caller reports what was reached.
    """
    if not 0 < target_vbp < 1:
        raise ValueError(f"target_vbp = {target_vbp}: must be in (0, 1)")
    rng = np.random.default_rng(seed)
    vols = np.asarray(volumes, float)
    order = np.argsort(-vols, kind="stable")
    v_box = np.pi * 0.25 * diameter ** 2 * height
    R = 0.5 * diameter
    trees = [cKDTree(p) for p, _ in balls]
    bound = np.array([np.max(np.linalg.norm(p, axis=1) + r) for p, r in balls])
    rmax = np.array([r.max() for _, r in balls])
    placed, P, Q, tries_used, failed = [], [], [], [], []
    centres = np.zeros((0, 3))
    vbp = 0.0
    with progress(total=len(order), desc="placing blocks", unit="block") as bar:
        for k in order:
            if vbp >= target_vbp:
                break
            p_loc, r_loc = balls[k]
            ok = False
            for t in range(1, max_tries + 1):  # noqa: B007  (t is read after the loop)
                rot = Rotation.random(random_state=rng).as_matrix()
                rr = R * np.sqrt(rng.uniform())
                ang = rng.uniform(0, 2 * np.pi)
                c = np.array([rr * np.cos(ang), rr * np.sin(ang), rng.uniform(0, height)])
                x = p_loc @ rot.T + c
                if np.any(balls_outside_cylinder(x, r_loc, diameter, height)):
                    continue
                if len(placed):
                    dc = np.linalg.norm(centres - c, axis=1)
                    near = np.flatnonzero(dc < bound[k] + bound[placed])
                    if any(_overlaps(x, r_loc, trees[placed[m]], balls[placed[m]][1],
                                     P[m], Q[m], rmax[placed[m]], gap) for m in near):
                        continue
                ok = True
                break
            bar.update(1)
            if not ok:
                failed.append(int(k))
                continue
            placed.append(int(k))
            P.append(c)
            Q.append(rot)
            tries_used.append(t)
            centres = np.vstack([centres, c])
            vbp += vols[k] / v_box
    return Placement(np.array(placed, int), np.array(P).reshape(-1, 3), np.array(Q).reshape(-1, 3, 3),
                     float(vbp), np.array(tries_used, int), failed)


def _overlaps(x, r, tree, r_other, pos_other, rot_other, rmax_other, gap):
    y = (x - pos_other) @ rot_other  # into the other block's frame
    k = min(4, tree.n)
    d, j = tree.query(y, k=k, distance_upper_bound=float(r.max() + rmax_other + gap))
    d, j = d.reshape(len(y), k), j.reshape(len(y), k)
    valid = np.isfinite(d)
    if not np.any(valid):
        return False
    rj = np.where(valid, r_other[np.minimum(j, len(r_other) - 1)], 0.0)
    return bool(np.any(valid & (d < r[:, None] + rj + gap)))
