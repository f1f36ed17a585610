"""The run-directory contract between the srmyade front-end and its YADE scripts.

One definition, used on both sides: the front-end imports it as
``srmyade.yade_scripts.srm_contract`` (export, estimate, sample I/O, post-processing) and the
exporter copies it into every run directory, where ``srm_common.py``, ``run_dst.py``,
``run_ucs.py`` and ``balance.py`` import it. Standard library and numpy only (no yade), so it
is tested without YADE.

Contents: the variant names and ``SOIL`` owner, the exit codes, the progress protocol, the
``sample.npz`` arrays, the ``spec.json`` schemas (every key explicit; :func:`check_spec` rejects
a missing or unknown key), :func:`select_variant` (the ball set of a variant),
:func:`critical_timestep` and :func:`peak_of` (the peak of a shear curve and whether it is the
end of the test).
"""
from __future__ import annotations

import math

import numpy as np

SPEC_VERSION = 3
FORMAT_VERSION = 1  # sample.npz
VARIANTS = ("fractured", "intact", "unbreakable", "soil")
SOIL = -1

EXIT_OK = 0
EXIT_BAD_RUN_DIR = 2
EXIT_DIVERGED = 3
EXIT_STOPPED = 4  # stopped at its wall-time budget with a checkpoint: run again to resume

PROGRESS_PREFIX = "SRMYADE_PROGRESS"

BOX_ARRAYS = ("box_diameter", "box_height", "box_split_z", "box_floor_z")
BALL_ARRAYS = ("ball_pos", "ball_radius", "ball_owner")
REQUIRED_ARRAYS = ("format_version",) + BALL_ARRAYS + ("bonds", "block_size_mm") + BOX_ARRAYS

# A peak whose shear displacement lies in the last PEAK_AT_END_FRACTION of the test is not a
# peak: the curve still rises (or is flat) at the end and the value is a lower bound.
PEAK_AT_END_FRACTION = 0.05


class SpecError(Exception):
    """A run directory is incomplete or inconsistent; the message names the fix."""


# --------------------------------------------------------------------------- progress
def format_progress(fraction: float, message: str) -> str:
    """One progress line: ``SRMYADE_PROGRESS <fraction 0..1> <message>``."""
    return "%s %.4f %s" % (PROGRESS_PREFIX, min(max(float(fraction), 0.0), 1.0), message)


def parse_progress(line: str):
    """``(fraction, message)`` of a progress line, or None for any other line."""
    parts = line.strip().split(None, 2)
    if len(parts) < 2 or parts[0] != PROGRESS_PREFIX:
        return None
    try:
        frac = float(parts[1])
    except ValueError:
        return None
    if not math.isfinite(frac):
        return None
    return min(max(frac, 0.0), 1.0), (parts[2] if len(parts) > 2 else "")


# --------------------------------------------------------------------------- spec schemas
MATERIAL_KEYS = ("young", "poisson", "friction_angle", "density", "eta_roll", "alpha_kr",
                 "rolling", "damping", "pfc")
BOND_KEYS = ("normal_cohesion", "shear_cohesion")
WALL_KEYS = ("young", "poisson", "friction_angle", "density")
# How far the bonds and contacts follow PFC's parallel bond and linear contact (docs/calibration.md):
# friction_while_bonded (YADE's Fn tan(phi) term in an intact bond's shear strength; PFC: none),
# moment_strength (parallel-bond moment stiffnesses kr = kn Rb^2/4, ktw = ks Rb^2/2 and the
# moment terms of its failure criterion, checked by the bond tracker), moment_factor (PFC beta),
# radius_multiplier (PFC lambda, Rb = lambda r_min), pair_stiffness ("pfc": kn = pi E* r_min^2 /
# (R1 + R2) for every ball pair of unequal balls but soil-soil; "yade": YADE's 2 E R1 R2 / (R1 + R2))
BOND_LAW_KEYS = ("friction_while_bonded", "moment_strength", "moment_factor", "radius_multiplier",
                 "pair_stiffness")
PAIR_STIFFNESS = ("pfc", "yade")
# Bond strengths by block size class (optional): a resolution policy's coarse classes with their
# own block calibration (docs/calibration.md, *Block calibration per resolution*). Each row:
# D_min_mm, D_max_mm (null: no upper bound), rmax_over_D, normal_cohesion, shear_cohesion (Pa,
# YADE's), bond_tensile_mpa, bond_shear_mpa (PFC's), source (the calibration file). A block of
# size D takes the first row with D_min_mm < D <= D_max_mm; a block in no row takes ``block``'s.
BOND_CLASS_KEYS = ("D_min_mm", "D_max_mm", "rmax_over_D", "normal_cohesion", "shear_cohesion",
                   "bond_tensile_mpa", "bond_shear_mpa", "source")
MATERIALS = {"soil": MATERIAL_KEYS, "block": MATERIAL_KEYS + BOND_KEYS,
             "soil_block": MATERIAL_KEYS, "clump": MATERIAL_KEYS, "wall": WALL_KEYS,
             "bond_law": BOND_LAW_KEYS, "block_bond_classes?": None}

DST_NUMERICS = (
    "timestep_safety", "damping", "gravity", "servo_gain", "servo_max_velocity",
    "servo_integral_gain", "stress_tolerance", "consolidation_unbalanced",
    "max_consolidation_steps", "shear_displacement", "shear_velocity",
    "shear_velocity_from_inertial", "inertial_number", "record_interval",
    "servo_interval_steps", "crack_interval_steps", "patch_interval_steps",
    "check_interval_steps", "ke_limit_factor", "max_inertial_number", "max_unbalanced_force",
    "energy_check", "bare_loop_steps", "timing_steps", "timestep_rule")
# numerics.timestep_rule: pwave = timestep_safety x critical_timestep (the smallest ball's
# P-wave step, clump members included); stiffness = YADE's GlobalStiffnessTimeStepper (each
# body's mass and contact stiffnesses: a rigid clump moves as one body), capped at
# timestep_safety x soil_timestep
TIMESTEP_RULES = ("pwave", "stiffness")
# the variants whose stiffness-rule cap is the soil's step (rigid clumps, soil); a bonded variant's
# cap is its pwave step (YADE's stepper leaves out force-free contacts, and a bond starts force-free)
SOIL_CAPPED_VARIANTS = ("unbreakable", "soil")
DST_OUTPUT = ("rotation_snapshots_mm", "checkpoint_minutes", "checkpoint_interval_mm", "vtk")
# YADE's own mass scaling: GlobalStiffnessTimeStepper(densityScaling=True, targetDt) +
# NewtonIntegrator.densityScaling; bodies whose own time step is below the target get heavier
# inertia (accelerations x densityScaling <= 1; their weight is unchanged)
DENSITY_SCALING = ("enabled", "timestep_factor", "target_timestep_s", "update_interval_steps")
# rigid clumps without their buried members (dst.skip_buried_members, the unbreakable variant):
# ``buried_file`` (null: every member is sent) holds the sample rows of the members left out and the
# stand-in spheres that carry their volume (clump_ghosts); skip_reason says why nothing is skipped;
# ghost_overhang_m: how far a stand-in reaches beyond its block's kept members (the divergence
# check's box margin grows by it: YADE's aabbExtrema sees the stand-ins)
DST_CLUMPS = ("skip_buried_members", "buried_depth_over_rmax", "n_buried_members", "n_ghosts",
              "ghost_overhang_m", "buried_file", "skip_reason")
UCS_NUMERICS = ("timestep_safety", "damping", "gravity", "rate", "max_strain",
                "record_interval_steps", "crack_interval_steps", "patch_interval_steps",
                "post_peak_drop", "post_peak_hold_strain")

# section -> keys (None: a free-form section, e.g. provenance); keys ending in "?" are optional
DST_SPEC = {"spec_version": (), "test": (), "variant": (), "normal_stress_kpa": (),
            "normal_stress_pa": (), "sample": (), "materials_profile": (), "materials": MATERIALS,
            "box": ("ring_segments",), "numerics": DST_NUMERICS, "output": DST_OUTPUT,
            "density_scaling": DENSITY_SCALING, "clumps": DST_CLUMPS,
            "threads": (), "sample_stats": None, "provenance": None, "warnings?": None}
UCS_SPEC = {"spec_version": (), "test": (), "variant": (), "block": (), "sample": (),
            "materials_profile": (), "materials": MATERIALS, "numerics": UCS_NUMERICS, "threads": (),
            "provenance": None, "warnings?": None}
BALANCE_SPEC = {"spec_version": (), "test": (), "sample": (), "box_diameter": (),
                "box_height": (), "young": (), "wall_young": (),
                "density_soil": (), "density_block": (), "friction": (), "damping": (),
                "max_iter": (), "unbalanced_force": (), "max_overlap": (), "check_every": (),
                "timestep_safety": (), "wall_segments": (), "rest_displacement": (),
                "mode": (), "young_soil": (), "grow_rate": (), "grow_stress_limit": (),
                "grow_patience": (), "grow_max_iter": (),
                # checkpoints of a long balancing (balance.py --resume): minutes or null
                "checkpoint_minutes": (), "wall_minutes": (),
                "timestep_rule": ()}  # pwave or stiffness
#: keys of a balance spec that do not change its result (left out of balance_digest)
BALANCE_RUN_KEYS = ("checkpoint_minutes", "wall_minutes")
SCHEMAS = {"dst": DST_SPEC, "ucs": UCS_SPEC, "balance": BALANCE_SPEC}


def _check_keys(where: str, data, keys) -> None:
    if not isinstance(data, dict):
        raise SpecError("spec.json %s must be an object; re-export the run directory" % where)
    if isinstance(keys, dict):
        need = {k.rstrip("?"): v for k, v in keys.items()}
        required = [k.rstrip("?") for k in keys if not k.endswith("?")]
    else:
        need = {k: () for k in keys}
        required = list(keys)
    missing = [k for k in required if k not in data]
    unknown = [k for k in data if k not in need]
    if missing or unknown:
        parts = []
        if missing:
            parts.append("missing %s" % ", ".join(missing))
        if unknown:
            parts.append("unknown %s" % ", ".join(unknown))
        raise SpecError("spec.json %s: %s; re-export the run directory with the srmyade that "
                        "runs it (spec_version %d)" % (where or "top level", "; ".join(parts),
                                                       SPEC_VERSION))
    for k, sub in need.items():
        if k in data and sub:
            _check_keys((where + "." if where else "") + k, data[k], sub)


def check_spec(spec: dict) -> dict:
    """Check a spec against its schema (``SCHEMAS[spec["test"]]``); return it unchanged.

    Raises
    ------
    SpecError
        Unknown test or variant, wrong spec version, a missing or unknown key (with its path),
        a non-positive normal stress.
    """
    if not isinstance(spec, dict) or spec.get("test") not in SCHEMAS:
        raise SpecError("spec.json test = %r: must be one of %s"
                        % (spec.get("test") if isinstance(spec, dict) else None,
                           ", ".join(SCHEMAS)))
    if spec.get("spec_version") != SPEC_VERSION:
        raise SpecError("spec.json spec_version = %r, these scripts read %d: re-export the run "
                        "directory" % (spec.get("spec_version"), SPEC_VERSION))
    _check_keys("", spec, SCHEMAS[spec["test"]])
    rows = (spec.get("materials") or {}).get("block_bond_classes")  # dst and ucs specs only
    if rows is not None:
        if not isinstance(rows, list):
            raise SpecError("spec.json materials.block_bond_classes must be a list; re-export the run "
                            "directory")
        for i, row in enumerate(rows):
            _check_keys("materials.block_bond_classes[%d]" % i, row, BOND_CLASS_KEYS)
    if spec["test"] != "balance" and spec["variant"] not in VARIANTS:
        raise SpecError("spec.json variant = %r: must be one of %s"
                        % (spec["variant"], ", ".join(VARIANTS)))
    if spec["test"] == "dst" and not float(spec["normal_stress_pa"]) > 0:
        raise SpecError("spec.json normal_stress_pa = %r: must be > 0 (Pa)"
                        % spec["normal_stress_pa"])
    return spec


# --------------------------------------------------------------------------- sample arrays
def check_arrays(files, path: str, need=BALL_ARRAYS + BOX_ARRAYS) -> None:
    """SpecError naming the arrays of ``need`` missing from ``files`` (an npz's names)."""
    miss = [k for k in need if k not in files]
    if miss:
        raise SpecError("%s lacks arrays %s; rebuild the sample with `srmyade build`"
                        % (path, ", ".join(miss)))


def balance_digest(spec: dict, sample_path: str) -> str:
    """SHA-256 of a balance spec (less :data:`BALANCE_RUN_KEYS`) and of the arrays of its
    ``sample.npz`` (names, dtypes, shapes, bytes; not the zip's time stamps): a balancing
    checkpoint resumes only the run that wrote it."""
    import hashlib
    import json

    h = hashlib.sha256()
    kept = {k: v for k, v in spec.items() if k not in BALANCE_RUN_KEYS}
    h.update(json.dumps(kept, sort_keys=True).encode())
    with np.load(sample_path) as z:
        for name in sorted(z.files):
            a = np.ascontiguousarray(z[name])
            h.update(("%s|%s|%s|" % (name, a.dtype.str, a.shape)).encode())
            h.update(a.tobytes())
    return h.hexdigest()


def block_members(owner):
    """``(block index, its ball indices in ascending order)`` for every block of ``owner``
    (indices >= 0; soil < 0 left out), found by one stable sort rather than one scan of all balls
    per block (K x N: minutes at the paper's 4125 blocks and 4.7 M balls)."""
    own = np.asarray(owner, int)
    order = np.argsort(own, kind="stable")
    blocks = np.unique(own[own >= 0])
    first = np.searchsorted(own[order], blocks)
    last = np.searchsorted(own[order], blocks, side="right")
    return [(int(k), order[a:b]) for k, a, b in zip(blocks, first, last)]


def variant_keep(owner, in_void, variant: str):
    """Balls a variant keeps: soil only (``soil``), every ball (``intact``), else the balls
    outside fracture voids."""
    owner = np.asarray(owner)
    if variant == "soil":
        return owner == SOIL
    if variant == "intact":
        return np.ones(len(owner), bool)
    if variant in ("fractured", "unbreakable"):
        return ~np.asarray(in_void, bool)
    raise SpecError("unknown variant %r: must be one of %s" % (variant, ", ".join(VARIANTS)))


def select_variant(arrays, variant: str, path: str = "sample.npz") -> dict:
    """Ball set of one variant.

    Parameters
    ----------
    arrays : mapping
        ``sample.npz`` arrays (an ``NpzFile`` or a dict).
    variant : str
        ``fractured`` (void balls dropped, ``bonds``), ``intact`` (all balls, ``bonds_intact``),
        ``unbreakable`` (void balls dropped, no bonds: the blocks become clumps), ``soil``
        (only owner -1 balls).
    path : str
        Named in error messages.

    Returns
    -------
    dict
        ``pos (n,3)``, ``radius (n)``, ``owner (n)``, ``bonds (m,2)`` re-indexed into the kept
        balls (unique pairs inside one block), ``dropped_bonds`` (pairs across blocks or with
        soil that were removed), ``index (n)`` (row in the file), and the box scalars.

    Raises
    ------
    SpecError
        Missing arrays, inconsistent lengths, non-finite positions, bonds out of range or on
        balls the variant drops.
    """
    files = list(arrays.files) if hasattr(arrays, "files") else list(arrays)
    check_arrays(files, path)
    pos = np.asarray(arrays["ball_pos"], float)
    rad = np.asarray(arrays["ball_radius"], float)
    own = np.asarray(arrays["ball_owner"], int)
    n = len(rad)
    if pos.shape != (n, 3) or own.shape != (n,):
        raise SpecError("%s: ball_pos, ball_radius and ball_owner disagree in length" % path)
    if not (np.all(np.isfinite(pos)) and np.all(rad > 0)):
        raise SpecError("%s: ball positions must be finite and radii > 0" % path)
    void = np.asarray(arrays["ball_in_void"], bool) if "ball_in_void" in files else np.zeros(n, bool)
    keep = variant_keep(own, void, variant)
    if variant == "intact":
        key = "bonds_intact" if "bonds_intact" in files else "bonds"
        pairs = np.asarray(arrays[key], int).reshape(-1, 2)
    elif variant == "fractured" and "bonds" in files:
        pairs = np.asarray(arrays["bonds"], int).reshape(-1, 2)
    else:
        pairs = np.zeros((0, 2), int)
    if len(pairs) and (pairs.min() < 0 or pairs.max() >= n):
        raise SpecError("%s: bond indices outside 0..%d" % (path, n - 1))
    if len(pairs):
        ok = keep[pairs[:, 0]] & keep[pairs[:, 1]]
        if not np.all(ok):
            raise SpecError("%s: %d bonds of variant %s reference balls that the variant drops "
                            "(ball_in_void); rebuild the sample" % (path, int((~ok).sum()), variant))
        same = (own[pairs[:, 0]] == own[pairs[:, 1]]) & (own[pairs[:, 0]] >= 0)
        same &= pairs[:, 0] != pairs[:, 1]
    else:
        same = np.zeros(0, bool)
    index = np.flatnonzero(keep)
    new = -np.ones(n, int)
    new[index] = np.arange(len(index))
    bonds = new[pairs[same]] if len(pairs) else np.zeros((0, 2), int)
    if len(bonds):  # unique unordered pairs
        bonds = np.unique(np.sort(bonds, axis=1), axis=0)
    out = {"pos": pos[index], "radius": rad[index], "owner": own[index], "bonds": bonds,
           "dropped_bonds": int(len(pairs) - int(same.sum())), "index": index}
    if "block_size_mm" in files:
        out["block_size_mm"] = np.asarray(arrays["block_size_mm"], float)
    out.update({k: float(arrays[k]) for k in BOX_ARRAYS})
    return out


def bond_cohesions(bond_block, block_size_mm, materials: dict):
    """YADE cohesions (Pa) of each bond: its block's size class's, else ``materials["block"]``'s.

    Parameters
    ----------
    bond_block : array_like of int (B,)
        Block (``ball_owner``) of each bond.
    block_size_mm : array_like (K,) or None
        Size D of every block (``sample.npz`` ``block_size_mm``); None: every bond takes the
        ``block`` material's strengths.
    materials : dict
        ``spec["materials"]``, with the optional ``block_bond_classes`` rows (``BOND_CLASS_KEYS``).

    Returns
    -------
    (ndarray (B,), ndarray (B,))
        ``normal_cohesion`` and ``shear_cohesion`` of each bond.

    Raises
    ------
    SpecError
        A bond's block has no size (``block_size_mm`` too short) while size classes are given.
    """
    k = np.asarray(bond_block, int).reshape(-1)
    sn = np.full(len(k), float(materials["block"]["normal_cohesion"]))
    ss = np.full(len(k), float(materials["block"]["shear_cohesion"]))
    rows = materials.get("block_bond_classes") or []
    if not rows or not len(k) or block_size_mm is None:
        return sn, ss
    size = np.asarray(block_size_mm, float).reshape(-1)
    if k.min() < 0 or k.max() >= len(size):
        raise SpecError("spec.json materials.block_bond_classes: bonds of blocks outside "
                        "0..%d of sample.npz block_size_mm; rebuild the sample" % (len(size) - 1))
    d = size[k]
    done = np.zeros(len(k), bool)
    for r in rows:
        hi = math.inf if r["D_max_mm"] is None else float(r["D_max_mm"])
        sel = ~done & (d > float(r["D_min_mm"])) & (d <= hi)
        sn[sel], ss[sel] = float(r["normal_cohesion"]), float(r["shear_cohesion"])
        done |= sel
    return sn, ss


# --------------------------------------------------------------------------- rigid clumps
def sphere_moments(pos, rad):
    """Volume, centroid and second-moment tensor about the centroid of a set of spheres.

    ``V = sum v_i``, ``c = sum v_i x_i / V``, ``S = sum v_i ((x_i - c)(x_i - c)^T + r_i^2 / 5 E)``
    (each ball's own second moment is ``v r^2 / 5`` on every axis); overlaps count twice, as in a
    YADE clump built with ``appendClumped`` (no discretization). Times the density: mass, centre of
    mass; the inertia tensor is ``rho (tr(S) E - S)``.
    """
    pos = np.asarray(pos, float).reshape(-1, 3)
    rad = np.asarray(rad, float).ravel()
    v = (4.0 / 3.0) * math.pi * rad ** 3
    V = float(v.sum())
    c = (v[:, None] * pos).sum(0) / V
    d = pos - c
    S = np.einsum("i,ij,ik->jk", v, d, d) + np.eye(3) * float((v * rad * rad).sum()) / 5.0
    return V, c, S


def inertia_of_moments(S):
    """Inertia tensor per unit density of a second-moment tensor: ``tr(S) E - S``."""
    S = np.asarray(S, float)
    return np.trace(S) * np.eye(3) - S


def clump_ghosts(pos, rad, owner, buried):
    """Stand-in spheres for the members a rigid clump leaves out.

    For each block, the members marked ``buried`` are replaced by ``6 q`` equal spheres of their
    total volume, ``q`` on each side of their centroid along each principal axis of their
    second-moment tensor ``S`` (:func:`sphere_moments`), at the distance that gives the set the same
    ``S``: ``a_k^2 = 3 (lambda_k - V r_g^2 / 5) / V``. Volume, centroid and second moments, hence a
    clump's mass, centre of mass and inertia tensor, are those of the whole block (to round-off);
    ``q`` doubles (the spheres shrink) until every ``a_k^2 >= 0``, which holds once ``r_g`` is no
    larger than the smallest buried ball. The stand-ins are unbounded in YADE: they never touch
    anything.

    Returns
    -------
    (ndarray, ndarray, ndarray)
        ``ghost_pos (G, 3)``, ``ghost_radius (G)``, ``ghost_owner (G)`` (the block of each).
    """
    pos = np.asarray(pos, float)
    rad = np.asarray(rad, float)
    own = np.asarray(owner, int)
    buried = np.asarray(buried, bool)
    out_pos, out_rad, out_own = [], [], []
    for k, members in block_members(np.where(buried, own, SOIL)):
        V, c, S = sphere_moments(pos[members], rad[members])
        lam, vec = np.linalg.eigh(S)
        q = 1
        while True:
            n = 6 * q
            r_g = (3.0 * V / n / (4.0 * math.pi)) ** (1.0 / 3.0)
            a2 = 3.0 * (lam - V * r_g * r_g / 5.0) / V
            if a2.min() >= 0.0:
                break
            if q > 1 << 20:  # cannot happen: r_g below the smallest buried ball always fits
                raise ValueError("clump_ghosts: block %d: no stand-in set matches its buried members' "
                                 "second moments (eigenvalues %s)" % (k, lam))
            q *= 2
        a = np.sqrt(a2)
        for axis in range(3):
            for sign in (1.0, -1.0):
                out_pos.extend([c + sign * a[axis] * vec[:, axis]] * q)
        out_rad.extend([r_g] * n)
        out_own.extend([k] * n)
    if not out_rad:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0, int)
    return np.array(out_pos), np.array(out_rad), np.array(out_own, int)


# --------------------------------------------------------------------------- numerics
def critical_timestep(radius, owner, materials: dict, variant: str) -> float:
    """P-wave critical time step of the stiffest ball: min r sqrt(rho / E_eff) (s).

    ``E_eff`` is the largest YADE modulus a ball meets: its own material's (``soil``; block
    balls ``clump`` for ``unbreakable``, else ``block``) and, when both soil and block balls are
    present, the soil-block pair modulus. Same formula as ``utils.PWaveTimeStep``.
    """
    rad, own = np.asarray(radius, float), np.asarray(owner, int)
    has_soil, has_blocks = bool(np.any(own == SOIL)), bool(np.any(own >= 0))
    e_sb = float(materials["soil_block"]["young"]) if (has_soil and has_blocks) else 0.0
    block_mat = "clump" if variant == "unbreakable" else "block"
    out = math.inf
    for sel, name in ((own == SOIL, "soil"), (own >= 0, block_mat)):
        if np.any(sel):
            m = materials[name]
            e = max(float(m["young"]), e_sb)
            out = min(out, float(np.min(rad[sel])) * math.sqrt(float(m["density"]) / e))
    return out


def soil_timestep(radius, owner, materials: dict) -> float:
    """P-wave step of the smallest soil ball against the stiffest modulus it can meet (s): its
    own material's, or the soil-block pair modulus when block balls are present. The step of a
    soil ball without contacts (the ``stiffness`` rule's cap); ``critical_timestep`` of the
    balls when there is no soil."""
    rad, own = np.asarray(radius, float), np.asarray(owner, int)
    soil = own == SOIL
    if not np.any(soil):
        return critical_timestep(rad, own, materials, "intact")
    e = float(materials["soil"]["young"])
    if np.any(own >= 0):
        e = max(e, float(materials["soil_block"]["young"]))
    return float(np.min(rad[soil])) * math.sqrt(float(materials["soil"]["density"]) / e)


def pair_kn(young: float, r1, r2, mode: str = "pfc"):
    """Normal stiffness (N/m) of a contact between balls ``r1``, ``r2`` of YADE modulus ``young``.

    ``"pfc"``: PFC's linear contact by the deformability method, kn = A E* / L with A = pi r_min^2,
    L = R1 + R2 and E* = 2 young / pi, i.e. ``2 young r_min^2 / (R1 + R2)``; ``"yade"``:
    ``Ip2_CohFrictMat_CohFrictMat_CohFrictPhys``'s ``2 young R1 R2 / (R1 + R2)``. Both are
    ``young r`` for equal balls.
    """
    r1, r2 = np.asarray(r1, float), np.asarray(r2, float)
    if mode == "pfc":
        return 2.0 * young * np.minimum(r1, r2) ** 2 / (r1 + r2)
    if mode == "yade":
        return 2.0 * young * r1 * r2 / (r1 + r2)
    raise SpecError("pair_stiffness %r: use one of %s" % (mode, ", ".join(PAIR_STIFFNESS)))


def parallel_bond_stresses(fn, fs, mb, mt, rbar, beta: float = 1.0):
    """Normal and shear stress of PFC's parallel bond (Pa), tension positive.

    sigma = -Fn / A + beta |Mb| Rb / I,  tau = |Fs| / A + beta |Mt| Rb / J, with A = pi Rb^2,
    I = pi Rb^4 / 4, J = pi Rb^4 / 2 (Potyondy & Cundall 2004; PFC 5 linear parallel bond).

    Parameters
    ----------
    fn : array_like
        Normal force (N), compression positive (YADE's ``normalForce . normal``).
    fs, mb, mt : array_like
        Magnitudes of the shear force (N), bending and twisting moments (N m).
    rbar : array_like
        Bond radius Rb = lambda min(R1, R2) (m).
    beta : float
        Moment-contribution factor (PFC default 1; 0 = no moment terms).
    """
    rb = np.asarray(rbar, float)
    area = math.pi * rb * rb
    sigma = -np.asarray(fn, float) / area + beta * np.asarray(mb, float) * 4.0 / (math.pi * rb ** 3)
    tau = np.asarray(fs, float) / area + beta * np.asarray(mt, float) * 2.0 / (math.pi * rb ** 3)
    return sigma, tau


def parallel_bond_failures(fn, fs, mb, mt, rbar, tensile_limit_n, shear_limit_n,
                           beta: float = 1.0):
    """Which bonds fail PFC's parallel-bond criterion, and how.

    ``tensile_limit_n`` and ``shear_limit_n`` are the bond strengths times the bond area (N; YADE's
    ``normalAdhesion``, ``shearAdhesion``). Returns ``(tensile, shear)`` boolean arrays: tensile
    where sigma A >= tensile limit, shear where tau A >= shear limit and not tensile.
    """
    sigma, tau = parallel_bond_stresses(fn, fs, mb, mt, rbar, beta)
    area = math.pi * np.asarray(rbar, float) ** 2
    tensile = sigma * area >= np.asarray(tensile_limit_n, float)
    shear = ~tensile & (tau * area >= np.asarray(shear_limit_n, float))
    return tensile, shear


def peak_of(shear_disp_mm, shear_stress_kpa, target_mm=None) -> dict:
    """Peak of a τ–δ curve: the first maximum, and whether it is really the end of the test.

    Parameters
    ----------
    shear_disp_mm, shear_stress_kpa : array_like
        The curve in record order (non-finite τ ignored).
    target_mm : float, optional
        The test's shear displacement; default the last record's.

    Returns
    -------
    dict
        ``index`` (into the inputs; -1 if no finite τ), ``shear_stress_kpa``,
        ``shear_disp_mm``, ``at_end``: True when the maximum lies within the last
        :data:`PEAK_AT_END_FRACTION` of the shear displacement (the curve still rises or is flat
        at the end, so the value is the end value, a lower bound of the strength).
    """
    d = np.asarray(shear_disp_mm, float)
    t = np.asarray(shear_stress_kpa, float)
    ok = np.isfinite(t) & np.isfinite(d)
    if not np.any(ok):
        return {"index": -1, "shear_stress_kpa": float("nan"), "shear_disp_mm": float("nan"),
                "at_end": False}
    k = int(np.flatnonzero(ok)[np.argmax(t[ok])])
    d0, d1 = float(d[ok][0]), float(d[ok][-1])
    end = float(target_mm) if target_mm is not None else d1
    at_end = bool(d[k] >= end - PEAK_AT_END_FRACTION * (end - d0) - 1e-12)
    return {"index": k, "shear_stress_kpa": float(t[k]), "shear_disp_mm": float(d[k]),
            "at_end": at_end}


def shear_rate_profile(z, vx, z_lo, z_hi, bin_width, min_balls=3):
    """Largest shear rate of a sample's horizontal-velocity profile, and where it is.

    The ball centres ``z`` (m) and x-velocities ``vx`` (m/s) are binned in horizontal slabs of
    ``bin_width`` between ``z_lo`` and ``z_hi``; each slab holding at least ``min_balls`` balls
    gives its mean v_x at its balls' mean height, and the shear rate is the difference quotient
    between neighbouring slabs (exact for a linear profile). Returns ``(gamma_dot_max,
    z_at_max)`` in 1/s and m (``(0.0, nan)`` with fewer than two slabs). For a profile
    v0 (1 + tanh((z - zc) / w)) / 2 it gives v0 w ln cosh(b / w) / b^2 for slabs b (zc on a slab
    edge), i.e. v0 / (2 w) within 4 % for b <= w / 2 and 0.66 v0 / (2 w) at b = 2 w: a DST's
    band (10-13 mm in the paper) in slabs of one soil-ball diameter is smeared, so the result is
    a lower bound of the band's rate.
    """
    z = np.asarray(z, float)
    vx = np.asarray(vx, float)
    n_bins = max(int(math.floor((z_hi - z_lo) / bin_width)), 1)
    edges = z_lo + bin_width * np.arange(n_bins + 1)
    idx = np.searchsorted(edges, z, side="right") - 1
    ok = (idx >= 0) & (idx < n_bins)
    cnt = np.bincount(idx[ok], minlength=n_bins)
    tot = np.bincount(idx[ok], weights=vx[ok], minlength=n_bins)
    zsum = np.bincount(idx[ok], weights=z[ok], minlength=n_bins)
    keep = cnt >= min_balls
    if np.count_nonzero(keep) < 2:
        return 0.0, float("nan")
    zc = zsum[keep] / cnt[keep]
    vm = tot[keep] / cnt[keep]
    g = np.abs(np.diff(vm) / np.diff(zc))
    k = int(np.argmax(g))
    return float(g[k]), float(0.5 * (zc[k] + zc[k + 1]))
