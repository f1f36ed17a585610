"""Read NIST/VCCTL ``.anm`` spherical-harmonic coefficient files."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from srmyade.errors import InputError
from srmyade.sh.conventions import make_real_symmetric, symmetry_error, truncate

__all__ = ["read_anm"]

_SYM_TOL = 1e-6


def read_anm(path, *, voxel_mm: float = 1.0, degree: int | None = None) -> np.ndarray:
    """Read one ``.anm`` file (lines ``n m Re(a_nm) Im(a_nm)``) as srmyade coefficients.

    Parameters
    ----------
    path : str or Path
        The file (NIST / VCCTL format: n = 0..N, m = n..-n, radii in voxels).
    voxel_mm : float
        Length of one voxel in mm; the coefficients are multiplied by it.
    degree : int, optional
        Truncate the series at this degree (default: the file's own N; a larger value pads
        with zeros).

    Returns
    -------
    ndarray (2, n+1, n+1) complex
        Coefficients in mm about the particle's own origin (not always its centroid).

    Raises
    ------
    InputError
        Unreadable lines, |m| > n, duplicate or missing (n, m) entries, or coefficients that do
        not describe a real radius (a_n^-m != (-1)^m conj(a_n^m) beyond 1e-6 of a_0^0).

    Notes
    -----
    The NIST harmonics are the orthonormal complex Y_n^m with the Condon-Shortley phase, the
    convention of srmyade (Garboczi 2002; the series agrees with ``scipy.special.sph_harm_y``).
    Round-off asymmetry below the tolerance is removed by enforcing the real-radius symmetry.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such .anm file")
    if not voxel_mm > 0:
        raise InputError(f"voxel_mm must be > 0, got {voxel_mm}")
    rows = []
    for lineno, line in enumerate(p.read_text().splitlines(), 1):
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        try:
            n, m, re, im = int(parts[0]), int(parts[1]), float(parts[2]), float(parts[3])
        except (ValueError, IndexError):
            raise InputError(f"{p}:{lineno}: expected 'n m Re Im', got {line.strip()!r}") from None
        if n < 0 or abs(m) > n:
            raise InputError(f"{p}:{lineno}: invalid degree/order n={n}, m={m} (need |m| <= n)")
        rows.append((n, m, re, im))
    if not rows:
        raise InputError(f"{p}: no coefficients found (expected lines 'n m Re Im')")
    nmax = max(r[0] for r in rows)
    c = np.zeros((2, nmax + 1, nmax + 1), dtype=np.complex128)
    seen = np.zeros((2, nmax + 1, nmax + 1), dtype=bool)
    for n, m, re, im in rows:
        k = 0 if m >= 0 else 1
        if seen[k, n, abs(m)]:
            raise InputError(f"{p}: coefficient n={n}, m={m} appears twice")
        seen[k, n, abs(m)] = True
        c[k, n, abs(m)] = complex(re, im)
    n_idx, m_idx = np.meshgrid(np.arange(nmax + 1), np.arange(nmax + 1), indexing="ij")
    need = np.stack([m_idx <= n_idx, (m_idx <= n_idx) & (m_idx > 0)])
    missing = int(np.sum(need & ~seen))
    if missing:
        raise InputError(f"{p}: {missing} of {(nmax + 1) ** 2} coefficients up to n={nmax} are "
                         "missing; a complete file lists every (n, m), |m| <= n")
    err = symmetry_error(c)
    if err > _SYM_TOL:
        raise InputError(f"{p}: the coefficients do not describe a real radius "
                         f"(a_n^-m vs (-1)^m conj(a_n^m) differ by {err:.2g} of a_0^0)")
    c = make_real_symmetric(c) * float(voxel_mm)
    return truncate(c, nmax if degree is None else int(degree))
