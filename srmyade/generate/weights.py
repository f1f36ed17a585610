"""Random weights and the linear combinations of Eqs. 16-17 (Section 3.1.3-3.1.4)."""
from __future__ import annotations

import numpy as np

__all__ = ["draw_weights", "combine_coeffs", "combined_size"]


def draw_weights(rng: np.random.Generator, n_candidates: int, n_library: int, n_per_draw: int,
                 alpha: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Pick library entries and random weights for candidate blocks.

    Parameters
    ----------
    rng : numpy.random.Generator
    n_candidates : int
        Number of candidates.
    n_library : int
        Library size K.
    n_per_draw : int
        N, entries combined per candidate (without replacement; ``1 <= N <= K``).
    alpha : float
        Concentration of the symmetric Dirichlet law of the weights (1: uniform on the
        simplex; large: weights near 1/N; small: near one-hot).

    Returns
    -------
    index : ndarray (n_candidates, N) int
        Library entries of each candidate (distinct within a row).
    weights : ndarray (n_candidates, N)
        r_i >= 0 with sum 1 per row.

    Raises
    ------
    ValueError
        ``n_per_draw`` outside [1, K] or ``alpha <= 0``.

    Notes
    -----
    The paper asks for "N random numbers r_i with sum equal to 1" (Eq. 16) without naming
    their law; a symmetric Dirichlet(alpha) is the law with that support whose alpha = 1
    case is uniform over all admissible weight sets.
    """
    if not 1 <= n_per_draw <= n_library:
        raise ValueError(f"n_per_draw = {n_per_draw}: must be between 1 and the library size "
                         f"({n_library}); set generation.n_per_draw or use a larger library")
    if not alpha > 0:
        raise ValueError(f"dirichlet_alpha = {alpha}: must be > 0")
    n = int(n_candidates)
    if n_per_draw == n_library:
        index = np.tile(np.arange(n_library), (n, 1))
    else:
        index = np.argsort(rng.random((n, n_library)), axis=1)[:, :n_per_draw]
    weights = rng.dirichlet(np.full(n_per_draw, float(alpha)), size=n)
    return index, weights


def combine_coeffs(library_coeffs: np.ndarray, index: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 16: ``a'_n^m = sum_i r_i (a_n^m)_i`` of normalised library coefficients.

    Parameters
    ----------
    library_coeffs : ndarray (K, 2, n+1, n+1)
    index : ndarray (..., N) int
    weights : ndarray (..., N)

    Returns
    -------
    ndarray (..., 2, n+1, n+1) complex
    """
    c = np.asarray(library_coeffs)
    return np.einsum("...i,...ijkl->...jkl", np.asarray(weights), c[np.asarray(index)])


def combined_size(library_D_mm: np.ndarray, index: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 17: ``D' = sum_i r_i D_i`` (mm)."""
    d = np.asarray(library_D_mm, dtype=float)
    return np.sum(np.asarray(weights) * d[np.asarray(index)], axis=-1)
