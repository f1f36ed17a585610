"""Direct shear test of an S-RM sample in a cylindrical split box (Zhang et al. 2021, Sec. 5.1).

Run inside a run directory exported by ``srmyade run dst``::

    yade -n -j2 -x run_dst.py            # fresh run
    yade -n -j2 -x run_dst.py --resume   # continue from checkpoint.yade.gz + checkpoint.json

Every parameter comes from ``spec.json`` (checked against ``srm_contract.DST_SPEC``: no
defaults here); the ball set from ``sample.npz``. Phases, each a function over one
:class:`DstState` (JSON-able, saved beside every checkpoint) and one :class:`Controls` (the live
helpers: recorders, servo, bond tracker, soil-block patcher):

1. :func:`build_scene` -- balls of the variant, bonds inside blocks (or rigid clumps), the box;
2. :func:`consolidate` -- the top plate is servo-controlled until sigma_n is within tolerance
   and the unbalanced force is below ``numerics.consolidation_unbalanced``;
3. :func:`shear` -- the upper ring (facets) moves along +x at ``numerics.shear_velocity`` while
   the servo keeps N / A_c(d) = sigma_n (A_c = overlap of the two ring sections) until
   ``numerics.shear_displacement``;
4. :func:`finish` -- quasi-static checks, ``summary.json``.

Outputs: ``timeseries.csv``, ``cracks.csv``, ``rotations/rot_<d>mm.csv``, ``summary.json``,
``checkpoint.yade.gz`` + ``checkpoint.json``. Exit codes: ``srm_contract.EXIT_DIVERGED`` (3,
summary status "diverged"), ``EXIT_BAD_RUN_DIR`` (2).
"""
from __future__ import annotations

import dataclasses
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)) if "__file__" in globals() else ".")
sys.path.insert(0, os.getcwd())
import srm_common as sc  # noqa: E402
from srm_contract import EXIT_BAD_RUN_DIR, EXIT_DIVERGED, SOIL, peak_of  # noqa: E402
from yade import O, geom, utils  # noqa: E402

RUN_DIR = os.getcwd()
T_START = time.time()  # the script's start: scene build time of a timed run
#: serial (``srm_common.SerialWorld``) or ``yade.mpy`` subdomains (``srm_mpi.Parallel``, main())
WORLD = sc.SerialWorld()
srm_mpi = None  # imported by main() under mpiexec (srm_mpi.py is copied for --mpi runs)
TS_COLUMNS = ["time_s", "step", "shear_disp_mm", "vertical_disp_mm", "shear_stress_kpa",
              "normal_stress_kpa", "cracks_tensile", "cracks_shear", "unbalanced_force",
              "inertial_number", "inertial_number_band", "shear_rate_band_1_s", "z_band_mm",
              "coordination", "shear_force_kn", "shear_force_lower_kn", "normal_force_kn",
              "area_mm2", "kinetic_energy_j", "floor_force_kn"]
CRACK_COLUMNS = ["time_s", "x_mm", "y_mm", "z_mm", "type", "shear_disp_mm", "phase", "block",
                 "ball1", "ball2"]
ROT_COLUMNS = ["x_mm", "y_mm", "z_mm", "radius_mm", "owner", "rot_y_rad"]


@dataclasses.dataclass
class DstState:
    """Everything a run needs to continue after ``O.load`` (written to ``checkpoint.json``)."""

    variant: str
    ball_ids: list
    owner: list
    clump_ids: list
    box: dict
    bond_pairs: list
    dropped_bonds: int
    dt_crit: float
    d_mean: float
    r_max_soil: float
    r_max: float
    r_mean: float
    phase: str = "consolidation"
    consolidation_steps: int = 0
    shear_steps: int = 0
    ts_rows: int = 0
    crack_rows: int = 0
    next_record: float = 0.0
    next_snapshot: int = 0
    next_checkpoint_d: float | None = None
    warnings: list = dataclasses.field(default_factory=list)
    wall_time_s: float = 0.0
    shear_wall_s: float = 0.0
    stats_unb: list = dataclasses.field(default_factory=list)
    stats_I: list = dataclasses.field(default_factory=list)
    stats_I_band: list = dataclasses.field(default_factory=list)
    tracker: dict | None = None
    last_checkpoint: str | None = None
    servo_vi: float = 0.0
    servo_band_violations: int = 0
    x_upper0: float = 0.0
    z_top0: float = 0.0
    H: float = float("nan")
    rho: float = float("nan")
    I_nominal: float | None = None
    n_patched: int = 0
    locked_elastic_energy_j: float = -1.0  # stored in the contacts at the first step (-1: not yet)
    resumed: int = 0
    control_time_s: dict = dataclasses.field(
        default_factory=lambda: {"tracker": 0.0, "patcher": 0.0, "checks": 0.0})
    energy_consolidation: dict | None = None
    # O.iter and O.time of YADE cannot be set: after a resume from a replay checkpoint
    # (checkpoint_replay_<step>_r<rank>.pkl, written under MPI) the run's step and time are these plus YADE's
    iter_offset: int = 0
    time_offset_s: float = 0.0
    # unbreakable without its buried clump members (spec clumps.buried_file): members left out,
    # stand-ins added, and how far the clumps' mass, centre and inertia are from the whole blocks'
    n_buried_skipped: int = 0
    n_ghosts: int = 0
    clump_check: dict | None = None
    clump_frames0: list = dataclasses.field(default_factory=list)  # [block, clump id, c0 (3) + R0 (9)]
    ghost_ids: list = dataclasses.field(default_factory=list)

    @property
    def n_balls(self):
        return len(self.ball_ids)

    @property
    def n_bonds(self):
        return len(self.bond_pairs)

    def to_json(self):
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, data):
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise sc.SpecError("checkpoint.json has unknown keys %s: it was written by another "
                               "version of run_dst.py; start the run afresh" % ", ".join(unknown))
        return cls(**data)


# --------------------------------------------------------------------------- scene
def sim_iter(st):
    """The run's step (YADE's ``O.iter`` plus the offset of a replay resume)."""
    return int(O.iter) + int(st.iter_offset)


def sim_time(st):
    """The run's simulated time in s (``O.time`` plus the offset of a replay resume)."""
    return float(O.time) + float(st.time_offset_s)


def build_box(spec, sample, mat_wall, top_z):
    """Split cylindrical box: lower/upper ring sides + flanges (facets), floor and top walls.

    The rings are polygons whose flats are at the nominal radius R (circumscribed radius
    R / cos(pi/n)). Each ring carries an outward flange at the split plane, wide enough for
    the whole shear displacement, that closes the gap uncovered when the rings offset.
    """
    R = 0.5 * sample["box_diameter"]
    z0 = sample["box_floor_z"]
    zs = z0 + sample["box_split_z"]
    nseg = int(spec["box"]["ring_segments"])
    Rc = R / math.cos(math.pi / nseg)
    rmax = float(np.max(sample["radius"]))
    flange = float(spec["numerics"]["shear_displacement"]) + 4 * rmax
    z_up_top = max(top_z, z0 + sample["box_height"]) + 0.5 * (z0 + sample["box_height"] - zs)
    kw = dict(material=mat_wall, segmentsNumber=nseg)
    lower = geom.facetCylinder((0, 0, 0.5 * (z0 + zs)), Rc, zs - z0, wallMask=4, **kw)
    lower += geom.facetCylinder((0, 0, zs), Rc + flange, 0.0, wallMask=1, radiusTopInner=Rc, **kw)
    upper = geom.facetCylinder((0, 0, 0.5 * (zs + z_up_top)), Rc, z_up_top - zs, wallMask=4, **kw)
    upper += geom.facetCylinder((0, 0, zs), Rc + flange, 0.0, wallMask=1, radiusTopInner=Rc, **kw)
    lower_ids = O.bodies.append(lower)
    upper_ids = O.bodies.append(upper)
    floor = O.bodies.append(utils.wall(z0, axis=2, sense=1, material=mat_wall))
    top = O.bodies.append(utils.wall(top_z, axis=2, sense=-1, material=mat_wall))
    for i in list(lower_ids) + list(upper_ids) + [floor, top]:
        O.bodies[i].state.blockedDOFs = "xyzXYZ"
    return {"lower": list(lower_ids), "upper": list(upper_ids), "floor": floor, "top": top,
            "R": R, "z0": z0, "zs": zs, "upper_top": z_up_top}


def timestep_rule(spec):
    """``numerics.timestep_rule`` (``srm_contract.TIMESTEP_RULES``), checked: ``stiffness`` needs
    a serial run without density scaling (the front-end refuses both too)."""
    rule = spec["numerics"]["timestep_rule"]
    if rule not in sc.TIMESTEP_RULES:
        raise sc.SpecError("spec.json numerics.timestep_rule = %r: use one of %s (dst.timestep_rule)"
                           % (rule, ", ".join(sc.TIMESTEP_RULES)))
    if rule == "stiffness" and (spec["density_scaling"]["enabled"] or WORLD.active):
        raise sc.SpecError("numerics.timestep_rule stiffness runs serial and without density scaling "
                           "(dst.density_scaling false, no MPI)")
    return rule


def stiffness_cap(spec, sample, dt_pwave):
    """The ``stiffness`` rule's largest step (s): ``timestep_safety`` x a contact-free soil
    ball's step for rigid clumps and soil (``unbreakable``, ``soil``); for bonded blocks
    (``fractured``, ``intact``) the ``pwave`` step itself, so that the stepper can only shorten
    it: YADE's stepper leaves out contacts that carry no force, and a bond starts force-free."""
    if spec["variant"] in sc.SOIL_CAPPED_VARIANTS:
        return float(spec["numerics"]["timestep_safety"]) * sc.soil_timestep(
            sample["radius"], sample["owner"], spec["materials"])
    return float(dt_pwave)


def build_scene(spec):
    """Materials, balls, bonds/clumps, box and engines; return the fresh :class:`DstState`."""
    sample = sc.load_variant(os.path.join(RUN_DIR, spec["sample"]), spec["variant"])
    if len(sample["radius"]) == 0:
        raise sc.SpecError("variant %s of %s has no balls" % (spec["variant"], spec["sample"]))
    O.reset()
    mats = sc.make_materials(spec)
    clumps = spec["variant"] == "unbreakable"
    full, ghosts = sample, None  # `full`: every member (time step, box, check); `sample`: the balls sent
    if clumps and spec["clumps"]["buried_file"]:  # serial only: run() refuses it under MPI
        sample, ghosts = sc.drop_buried(sample, os.path.join(RUN_DIR, spec["clumps"]["buried_file"]))
    balls = sc.add_balls(sample, mats, clumps=clumps, ghosts=ghosts)
    top_z = float(np.max(full["pos"][:, 2] + full["radius"])) + 0.05 * float(np.min(full["radius"]))
    box = build_box(spec, full, mats["wall"], top_z)
    safety = float(spec["numerics"]["timestep_safety"])
    dt_crit = sc.critical_timestep(full["radius"], full["owner"], spec["materials"],
                                   spec["variant"])
    cap = None
    if timestep_rule(spec) == "stiffness":
        cap = stiffness_cap(spec, sample, safety * dt_crit)
    O.engines = sc.make_engines(spec, density_scaling=spec["density_scaling"], stiffness_cap=cap)
    sc.soil_block_friction(O.engines[2].physDispatcher.functors[0], mats, spec)
    O.dt = safety * dt_crit if cap is None else cap
    bond_pairs = []
    if len(sample["bonds"]):
        bond_pairs = sc.make_bonds(sample["bonds"], balls["ball_ids"], spec, owner=sample["owner"],
                                   block_size_mm=sample.get("block_size_mm"))
    soil = full["owner"] == SOIL
    rad_soil = full["radius"][soil] if np.any(soil) else full["radius"]
    st = DstState(
        variant=spec["variant"], ball_ids=[int(i) for i in balls["ball_ids"]],
        owner=[int(v) for v in sample["owner"]], clump_ids=balls["clump_ids"], box=box,
        bond_pairs=bond_pairs, dropped_bonds=sample["dropped_bonds"], dt_crit=dt_crit,
        d_mean=float(2 * np.mean(rad_soil)), r_max_soil=float(np.max(rad_soil)),
        r_max=float(np.max(full["radius"])), r_mean=float(np.mean(full["radius"])))
    if ghosts is not None:
        st.n_ghosts = len(balls["ghost_ids"])
        st.n_buried_skipped = len(full["radius"]) - len(sample["radius"])
        st.clump_check = sc.clump_check(balls["clump_ids"], balls["clump_owner"], full["pos"], full["radius"],
                                        full["owner"], float(spec["materials"]["clump"]["density"]))
        st.ghost_ids = [int(i) for i in balls["ghost_ids"]]
        st.clump_frames0 = [[int(k), int(cid), list(O.bodies[cid].state.pos)
                             + np.array(O.bodies[cid].state.ori.toRotationMatrix()).ravel().tolist()]
                            for cid, k in zip(balls["clump_ids"], balls["clump_owner"])]
    if sample["dropped_bonds"]:
        st.warnings.append("%d bonds across blocks or with soil were dropped" % sample["dropped_bonds"])
    return st


# --------------------------------------------------------------------------- measurements
def _root_pos(body_id, axis):
    """A boundary body's coordinate, from rank 0 under MPI (it integrates the boundaries)."""
    return WORLD.bcast(O.bodies[body_id].state.pos[axis] if WORLD.is_root else None)


def shear_disp(st):
    return _root_pos(st.box["upper"][0], 0) - st.x_upper0


def plate_z(st):
    return _root_pos(st.box["top"], 2)


def set_vel(ids, vel):
    """Velocity of boundary bodies on every rank that holds them."""
    for i in ids:
        b = O.bodies[i]
        if b is not None:
            b.state.vel = vel


def progress(fraction, message):
    if WORLD.is_root:
        sc.progress(fraction, message)


def measure(st, d):
    """Forces and stresses now (N, Pa, m^2)."""
    box = st.box
    area = sc.overlap_area(box["R"], d)
    fn = WORLD.force(box["top"], 2)
    t_up = -WORLD.sum_forces(box["upper"], (1, 0, 0))
    t_lo = WORLD.sum_forces(box["lower"], (1, 0, 0))
    return {"area": area, "N": fn, "T": t_up, "T_lower": t_lo,
            "sigma": fn / area if area > 0 else float("nan"),
            "tau": t_up / area if area > 0 else float("nan")}


class Servo:
    """Top-plate PI servo on the normal force N = sigma_t A.

    Proportional part v_p = -alpha (sigma_t A - N) / (sum kn * n * dt) (the plate displacement
    that would cancel the force error through the plate contacts' stiffness, scaled by the
    gain alpha); integral part v_i += k_i v_p removes the steady lag of a contracting or
    dilating sample; v = v_p + v_i clipped to +-vmax. ``n`` = steps between updates; sum kn
    over the plate's contacts (recomputed each update). No contact: down at vmax.
    The integral state lives on the plate (``state.vel`` is saved with the scene, v_i in
    the side-car).
    """

    def __init__(self, st, target, gain, vmax, interval, ki):
        self.top = st.box["top"]
        self.st = st
        self.target, self.gain, self.vmax, self.n, self.ki = target, gain, vmax, interval, ki

    def update(self, area):
        fn = WORLD.force(self.top, 2)
        kn = WORLD.kn_sum(self.top)
        if kn <= 0:
            v = -self.vmax
            self.st.servo_vi = 0.0
        else:
            vp = -self.gain * (self.target * area - fn) / (kn * self.n * O.dt)
            vi = self.st.servo_vi + self.ki * vp
            vi = max(-self.vmax, min(self.vmax, vi))
            self.st.servo_vi = vi
            v = max(-self.vmax, min(self.vmax, vp + vi))
        set_vel([self.top], (0, 0, v))
        return fn / area


# --------------------------------------------------------------------------- helpers
def divergence_limits(spec, st):
    box = st.box
    num = spec["numerics"]
    R, z0 = box["R"], box["z0"]
    m = 2 * st.r_max + 0.01 * R + float(spec["clumps"]["ghost_overhang_m"])  # aabbExtrema sees stand-ins
    dmax = float(num["shear_displacement"])
    ke_max = float(num["ke_limit_factor"]) * float(spec["normal_stress_pa"]) * \
        math.pi * R * R * st.r_mean
    return {"ke_max": ke_max, "lo": (-R - m, -R - m, z0 - m),
            "hi": (R + dmax + m, R + m, box["upper_top"] + m)}


_BURIED = {}  # this process's cache: the left-out members' rows and their place in their clump


def buried_members(st):
    """Position, velocity and rotation of the clump members left out (``spec clumps.buried_file``),
    from their clump's rigid motion: ``p = c + R r0``, ``v = v_c + w x (p - c)``, and the rotation
    since the start of shearing that ``State.rot()`` of such a member would give (``rot_y``: the
    clump's, turned by its initial frame R0); with their ``radius`` and ``owner``."""
    if "rel" not in _BURIED:
        spec = sc.read_spec(RUN_DIR)
        full = sc.load_variant(os.path.join(RUN_DIR, spec["sample"]), spec["variant"])
        with np.load(os.path.join(RUN_DIR, spec["clumps"]["buried_file"]), allow_pickle=False) as z:
            rows = np.asarray(z["buried_index"], int)
        sel = np.isin(full["index"], rows)
        own = np.asarray(full["owner"])[sel]
        frames = {int(k): (cid, np.array(f[:3]), np.array(f[3:]).reshape(3, 3)) for k, cid, f in st.clump_frames0}
        cids = np.array([frames[int(k)][0] for k in own])
        rel = np.array([frames[int(k)][2].T @ (p - frames[int(k)][1]) for k, p in zip(own, full["pos"][sel])])
        _BURIED.update(rel=rel, cids=cids, radius=np.asarray(full["radius"])[sel], owner=own,
                       R0={cid: R0 for cid, _, R0 in frames.values()})
    rel, cids = _BURIED["rel"], _BURIED["cids"]
    pos, vel, rot_y = np.zeros_like(rel), np.zeros_like(rel), np.zeros(len(rel))
    for cid in np.unique(cids):
        s = O.bodies[int(cid)].state
        j = cids == cid
        R = np.array(s.ori.toRotationMatrix())
        c = np.array(s.pos)
        pos[j] = c + rel[j] @ R.T
        vel[j] = np.array(s.vel) + np.cross(np.array(s.angVel), pos[j] - c)
        # a member's State.rot() is in its own frame: the clump's turned by the clump's initial frame R0
        rot_y[j] = (_BURIED["R0"][int(cid)] @ np.array(s.rot()))[1]
    return {"pos": pos, "vel": vel, "rot_y": rot_y, "radius": _BURIED["radius"], "owner": _BURIED["owner"]}


def _rot_row(p, radius, owner, rot_y):
    """One ``rotations/rot_*.csv`` line (``ROT_COLUMNS``): position and radius in mm."""
    return "%.6g,%.6g,%.6g,%.6g,%d,%.6g\n" % (1e3 * p[0], 1e3 * p[1], 1e3 * p[2], 1e3 * radius, owner, rot_y)


def rotation_snapshot(st, d_mm):
    """Write ``rotations/rot_<d>mm.csv``: balls of the mid-section slab |y| < 2 r_max,soil.

    ``rot_y_rad`` = y component of the rotation vector since the start of shearing
    (right-handed about +y: clockwise for a viewer looking along +y, i.e. standing at -y
    with x to the right and z up; the shear band rotates positive when the upper ring moves +x).
    """
    os.makedirs(os.path.join(RUN_DIR, "rotations"), exist_ok=True)
    path = os.path.join(RUN_DIR, "rotations", "rot_%07.2fmm.csv" % d_mm)
    half = 2.0 * st.r_max_soil
    rows = []
    for k, (bid, own) in enumerate(zip(st.ball_ids, st.owner)):
        if not WORLD.owns(bid):
            continue
        s = O.bodies[bid].state
        p = s.pos
        if abs(p[1]) < half:
            rows.append((k, _rot_row(p, O.bodies[bid].shape.radius, own, s.rot()[1])))
    if st.n_buried_skipped:  # the members left out, where their clump's rigid motion puts them
        b = buried_members(st)
        for j in np.flatnonzero(np.abs(b["pos"][:, 1]) < half):
            rows.append((len(st.ball_ids) + int(j), _rot_row(b["pos"][j], b["radius"][j], b["owner"][j],
                                                              b["rot_y"][j])))
    rows = WORLD.gather(rows)
    if not WORLD.is_root:
        return
    with open(path, "w") as fh:
        fh.write(",".join(ROT_COLUMNS) + "\n")
        for _, line in sorted(rows):
            fh.write(line)


def vtk_snapshot(st, tag):
    """VTK spheres (radius, velocity, rotation) + facets in ``vtk/`` for ParaView: the balls sent
    (not the stand-ins of a run that left buried clump members out; those members are not shown)."""
    from yade import export
    os.makedirs(os.path.join(RUN_DIR, "vtk"), exist_ok=True)
    vtk = export.VTKExporter(os.path.join(RUN_DIR, "vtk", "dst_" + tag))
    vtk.exportSpheres(ids=list(st.ball_ids) if st.ghost_ids else "all",
                      what={"radius": "b.shape.radius", "velocity": "b.state.vel", "rotation": "b.state.rot()"})
    vtk.exportFacets()


class Controls:
    """The live helpers of a run (rebuilt after a resume): recorders, servo, bond tracker,
    soil-block patcher, divergence limits, and the per-step control code they share."""

    def __init__(self, spec, st, resumed):
        num = spec["numerics"]
        self.spec, self.st = spec, st
        self.target = float(spec["normal_stress_pa"])
        self.every = {k: max(1, int(num[k])) for k in (
            "servo_interval_steps", "crack_interval_steps", "patch_interval_steps",
            "check_interval_steps")}
        n_bodies = len(O.bodies)
        if WORLD.active:  # subdomain bodies sit after the serial scene's ids
            n_bodies = max(n_bodies, WORLD.n_bodies_serial + WORLD.size)
        owner_body = sc.owner_lookup(st.ball_ids, np.array(st.owner), n_bodies)
        radius_body = np.zeros(n_bodies)
        for bid in st.ball_ids:
            if O.bodies[bid] is not None:
                radius_body[bid] = O.bodies[bid].shape.radius
        self.has_soil = any(o == SOIL for o in st.owner)
        has_block = any(o >= 0 for o in st.owner)
        block_mat = "clump" if spec["variant"] == "unbreakable" else "block"
        self.patcher = (sc.ContactPatcher(spec, owner_body, radius_body, block_mat)
                        if self.has_soil and has_block else None)
        self.tracker = None
        law = spec["materials"]["bond_law"]  # the same criterion (with its moment terms) serial or MPI
        if st.bond_pairs and WORLD.active:  # each rank follows the bonds of its own blocks
            alive = set(st.tracker["alive"]) if resumed and st.tracker else None
            self.tracker = sc.BondTracker([p for k, p in enumerate(st.bond_pairs)
                                           if (alive is None or k in alive) and WORLD.owns(p[0])],
                                          owner_body, law=law)
            if alive is not None and WORLD.is_root:  # the counters so far, on one rank
                self.tracker.n_tensile, self.tracker.n_shear = map(int, st.tracker["counts"])
                self.tracker.n_moment = int(st.tracker.get("moment_breaks", 0))
        elif st.bond_pairs:
            if resumed and st.tracker:
                self.tracker = sc.BondTracker.restore(
                    st.bond_pairs, st.tracker["alive"], st.tracker["counts"], owner_body,
                    law=law, n_moment=st.tracker.get("moment_breaks", 0))
            else:
                self.tracker = sc.BondTracker(st.bond_pairs, owner_body, law=law)
        if WORLD.is_root:
            self.ts = sc.CsvRecorder(os.path.join(RUN_DIR, "timeseries.csv"), TS_COLUMNS,
                                     keep_rows=st.ts_rows if resumed else None)
            self.cr = sc.CsvRecorder(os.path.join(RUN_DIR, "cracks.csv"), CRACK_COLUMNS,
                                     keep_rows=st.crack_rows if resumed else None)
        else:  # under MPI only rank 0 writes
            self.ts = srm_mpi.NullRecorder(st.ts_rows if resumed else 0)
            self.cr = srm_mpi.NullRecorder(st.crack_rows if resumed else 0)
        self.limits = divergence_limits(spec, st)
        self.e_start = None  # elastic energy at the first step, added to ke_max (after_step)
        self.servo = Servo(st, self.target, float(num["servo_gain"]),
                           float(num["servo_max_velocity"]), self.every["servo_interval_steps"],
                           ki=float(num["servo_integral_gain"]))
        self.t_start = time.time() - st.wall_time_s

    def wall(self):
        self.st.wall_time_s = time.time() - self.t_start

    def counts(self):
        if self.tracker is None:
            return [0, 0]
        if WORLD.active:
            return [int(v) for v in WORLD.allsum(np.array(self.tracker.state()["counts"]))]
        return self.tracker.state()["counts"]

    def tracker_state(self):
        """The tracker's side-car state; under MPI the counters summed over the ranks."""
        state = self.tracker.state()
        if WORLD.active:
            state = {"alive": [], "counts": self.counts(),
                     "moment_breaks": int(WORLD.allsum(state.get("moment_breaks", 0)))}
        return state

    def track_cracks(self, d, phase):
        new = self.tracker.check()
        rows = sc.crack_rows(new, {"time_s": sim_time(self.st), "shear_disp_mm": 1e3 * d,
                                   "phase": phase}) if new else []
        if WORLD.active:  # rank 0 writes every rank's cracks, in (ball1, ball2) order per check
            rows = sorted(WORLD.gather(rows), key=lambda r: (r["ball1"], r["ball2"]))
        if rows:
            for row in rows:
                self.cr.add(row)
            self.st.crack_rows = self.cr.n

    def checkpoint(self, d=0.0, phase="shear"):
        """Save scene + side-car; the bond set is brought up to date first so that it is exact."""
        if self.tracker is not None:
            self.track_cracks(d, phase)
        if WORLD.active:
            self.mpi_checkpoint()
            return
        if self.tracker is not None:
            self.st.tracker = self.tracker.state()
        sc.save_checkpoint(RUN_DIR, self.st.to_json(), sim_iter(self.st), sim_time(self.st))
        self.st.last_checkpoint = os.path.join(RUN_DIR, "checkpoint.yade.gz")

    def mpi_checkpoint(self):
        """A checkpoint of a distributed scene (collective), as a replay of the scene saved
        before the split: each rank writes its own bodies and interactions
        (:func:`srm_common.scene_replay`) to ``checkpoint_replay_<step>_r<rank>.pkl``; rank 0
        then writes ``checkpoint.json`` with their names, the alive bonds and the summed crack
        and patch counters. YADE 2023.02a cannot merge a scene with clumps
        (docs/mpi/merge_aborts_on_clumps.py), hence the replay."""
        st = self.st
        if st.phase == "consolidation" and st.consolidation_steps == 0:
            return  # the scene written before the split is this state
        if self.tracker is not None:
            pairs = WORLD.gather([self.tracker.pairs[k] for k in self.tracker.alive])
            state = self.tracker_state()  # the counters summed over the ranks
            if WORLD.is_root:
                index = {tuple(map(int, p)): k for k, p in enumerate(st.bond_pairs)}
                st.tracker = dict(state, alive=sorted(index[tuple(map(int, p))] for p in pairs))
        patched = int(WORLD.allsum(st.n_patched))  # each rank counts its own patches
        rank = WORLD.rank
        part = sc.scene_replay(WORLD.n_bodies_serial, owns=lambda b: b.subdomain == rank and not b.isSubdomain)
        names = WORLD.gather([sc.write_replay_part(RUN_DIR, part, sim_iter(st), rank)])
        if WORLD.is_root:
            st.last_checkpoint = os.path.join(RUN_DIR, "checkpoint.json")
            sc.write_replay_index(RUN_DIR, sorted(names), dict(st.to_json(), n_patched=patched),
                                  sim_iter(st), sim_time(st))

    def patch(self):
        if self.patcher is not None:
            self.st.n_patched += self.patcher.patch_all()

    def after_step(self, step, d, phase):
        """Crack tracking, soil-block patching and divergence checks at their intervals."""
        st, every, cost = self.st, self.every, self.st.control_time_s
        if self.tracker is not None and step % every["crack_interval_steps"] == 0:
            t0 = time.time()
            self.track_cracks(d, phase)
            cost["tracker"] += time.time() - t0
        if self.patcher is not None and step % every["patch_interval_steps"] == 0:
            t0 = time.time()
            self.patch()
            cost["patcher"] += time.time() - t0
        if self.e_start is None and step >= 1:
            # energy is not created: the kinetic energy may reach what the packing stores at its
            # start (a sample balanced under a locked-in stress, soil.protocol paper) on top of
            # the boundary-work allowance, but not more; a resumed run keeps the store measured
            # at the run's first step
            if st.locked_elastic_energy_j < 0:
                e = sc.elastic_energy()
                st.locked_elastic_energy_j = float(WORLD.allsum(e)) if WORLD.active else e
            self.e_start = st.locked_elastic_energy_j
            self.limits["ke_max"] += self.e_start
        if step % every["check_interval_steps"] == 0:
            t0 = time.time()
            why = (srm_mpi.check_divergence(WORLD, self.limits) if WORLD.active
                   else sc.check_divergence(self.limits))
            cost["checks"] += time.time() - t0
            if why:
                self.wall()
                if self.tracker is not None:
                    st.tracker = self.tracker_state()
                diverge(self.spec, st, why)

    def close(self):
        self.ts.close()
        self.cr.close()


# --------------------------------------------------------------------------- phases
def consolidate(spec, st, c, resumed):
    """Servo the top plate to sigma_n at rest; then start the shear (upper ring velocity)."""
    num = spec["numerics"]
    if not resumed:
        c.checkpoint(0.0, "consolidation")  # a divergence always leaves a checkpoint
    max_steps = int(num["max_consolidation_steps"])
    cu = float(num["consolidation_unbalanced"])
    tol = float(num["stress_tolerance"])
    R = st.box["R"]
    area0 = math.pi * R * R
    target, every = c.target, c.every
    ok_count = 0
    book = sc.EnergyBook([st.box["top"]]) if num["energy_check"] else None
    while st.consolidation_steps < max_steps:
        O.step()
        if book is not None:
            book.step()
        st.consolidation_steps += 1
        k = st.consolidation_steps
        if k % every["servo_interval_steps"] == 0:
            c.servo.update(area0)
        c.after_step(k, 0.0, "consolidation")
        if k % every["check_interval_steps"] == 0:
            sig = WORLD.force(st.box["top"], 2) / area0
            err = abs(sig - target) / target
            unb = WORLD.unbalanced_force()
            ok_count = ok_count + 1 if (err < 0.5 * tol and unb < cu) else 0
            if k % (10 * every["check_interval_steps"]) == 0:
                progress(0.1 * min(1.0, max(sig, 0.0) / target),
                            "consolidation step %d sigma %.1f kPa unbalanced %.3g" % (k, sig / 1e3, unb))
            if ok_count >= 3:
                break
    else:
        st.warnings.append("consolidation stopped at max_consolidation_steps = %d before "
                           "balance (unbalanced force %.3g)" % (max_steps, WORLD.unbalanced_force()))
    if book is not None:
        st.energy_consolidation = book.balance()
        O.trackEnergy = False
    c.patch()
    # start of shear
    st.phase = "shear"
    st.x_upper0 = _root_pos(st.box["upper"][0], 0)
    st.z_top0 = plate_z(st)
    st.H = st.z_top0 - st.box["z0"]
    mat = "soil" if c.has_soil else ("clump" if st.clump_ids else "block")
    st.rho = float(spec["materials"][mat]["density"])
    v = float(num["shear_velocity"])
    st.I_nominal = v / st.H * st.d_mean * math.sqrt(st.rho / target)
    for b in O.bodies:
        if b is not None:
            b.state.refOri = b.state.ori
    set_vel(st.box["upper"], (v, 0, 0))
    c.wall()
    c.checkpoint(0.0, "consolidation")


def band_shear_rate(st):
    """(largest shear rate 1/s, its height m) of the balls' v_x profile between floor and lid,
    in slabs one soil-ball diameter thick (``srm_contract.shear_rate_profile``; a granular band
    is no thinner than a few diameters); under MPI the balls of every rank, on rank 0."""
    rows = []
    for bid in st.ball_ids:
        if WORLD.owns(bid):
            s = O.bodies[bid].state
            rows.append((s.pos[2], s.vel[0]))
    if st.n_buried_skipped:  # the members left out move with their clump
        b = buried_members(st)
        rows.extend(zip(b["pos"][:, 2].tolist(), b["vel"][:, 0].tolist()))
    rows = WORLD.gather(rows)
    z_top = plate_z(st)  # a collective under MPI: every rank calls it, before any rank returns
    if not WORLD.is_root or not rows:
        return 0.0, float("nan")
    zv = np.asarray(rows, float)
    return sc.contract.shear_rate_profile(zv[:, 0], zv[:, 1], st.box["z0"], z_top, st.d_mean)


def record(spec, st, c, d, v):
    """One ``timeseries.csv`` row at shear displacement ``d``; servo-band bookkeeping."""
    tol = float(spec["numerics"]["stress_tolerance"])
    m = measure(st, d)
    c.wall()
    unb = WORLD.unbalanced_force()
    I = v / st.H * st.d_mean * math.sqrt(st.rho / max(m["sigma"], 1e-9))
    # the inertial number where the sample shears (issue 18): the band's own shear rate
    g_band, z_band = band_shear_rate(st)
    I_band = g_band * st.d_mean * math.sqrt(st.rho / max(m["sigma"], 1e-9))
    counts = c.counts()
    coord, ke = WORLD.coordination(), WORLD.kinetic_energy()
    if st.n_buried_skipped:  # 2 C / N over the bodies of the scene with every member (serial only)
        coord *= len(O.bodies) / float(len(O.bodies) + st.n_buried_skipped - st.n_ghosts)
    floor = WORLD.force(st.box["floor"], 2)
    vdisp = plate_z(st) - st.z_top0
    c.ts.add({"time_s": sim_time(st), "step": sim_iter(st), "shear_disp_mm": 1e3 * d,
              "vertical_disp_mm": 1e3 * vdisp,
              "shear_stress_kpa": m["tau"] / 1e3, "normal_stress_kpa": m["sigma"] / 1e3,
              "cracks_tensile": counts[0], "cracks_shear": counts[1],
              "unbalanced_force": unb, "inertial_number": I, "inertial_number_band": I_band,
              "shear_rate_band_1_s": g_band, "z_band_mm": 1e3 * z_band,
              "coordination": coord, "shear_force_kn": m["T"] / 1e3,
              "shear_force_lower_kn": m["T_lower"] / 1e3, "normal_force_kn": m["N"] / 1e3,
              "area_mm2": 1e6 * m["area"], "kinetic_energy_j": ke,
              "floor_force_kn": floor / 1e3})
    st.ts_rows = c.ts.n
    if d > 0:
        st.stats_unb.append(unb)
        st.stats_I.append(I)
        st.stats_I_band.append(I_band)
        if abs(m["sigma"] - c.target) > tol * c.target:
            st.servo_band_violations += 1
    return m


def shear(spec, st, c):
    """Move the upper ring to ``numerics.shear_displacement``, recording and checkpointing."""
    num, out = spec["numerics"], spec["output"]
    D = float(num["shear_displacement"])
    rec = float(num["record_interval"])
    snaps = sorted(float(s) for s in out["rotation_snapshots_mm"])
    v = float(num["shear_velocity"])
    ckpt_s = 60.0 * float(out["checkpoint_minutes"])
    ckpt_mm = out["checkpoint_interval_mm"]
    R = st.box["R"]
    t_shear0 = time.time() - st.shear_wall_s
    t_ckpt = time.time()
    steps_total = max(1, int(math.ceil(D / (v * O.dt))))
    while True:
        d = shear_disp(st)
        if d >= st.next_record - 1e-12 or d >= D:
            m = record(spec, st, c, d, v)
            st.next_record = (math.floor(d / rec + 1e-9) + 1) * rec
            progress(0.1 + 0.9 * min(1.0, d / D), "shear %.2f/%.2f mm tau %.1f kPa sigma %.1f kPa"
                        % (1e3 * d, 1e3 * D, m["tau"] / 1e3, m["sigma"] / 1e3))
            if d >= D:
                break
            if ckpt_mm and (st.next_checkpoint_d is None or d >= st.next_checkpoint_d):
                if st.next_checkpoint_d is not None:
                    st.shear_wall_s = time.time() - t_shear0
                    c.checkpoint(d)
                st.next_checkpoint_d = (math.floor(1e3 * d / float(ckpt_mm) + 1e-9) + 1) * float(ckpt_mm) / 1e3
        while st.next_snapshot < len(snaps) and 1e3 * d >= snaps[st.next_snapshot] - 1e-9:
            rotation_snapshot(st, snaps[st.next_snapshot])
            if out["vtk"] and not WORLD.active:
                vtk_snapshot(st, "%07.2fmm" % snaps[st.next_snapshot])
            st.next_snapshot += 1
        O.step()
        st.shear_steps += 1
        k = st.shear_steps
        if k % c.every["servo_interval_steps"] == 0:
            c.servo.update(sc.overlap_area(R, shear_disp(st)))
        c.after_step(k, d, "shear")
        if k % 200 == 0 and WORLD.bcast(time.time() - t_ckpt > ckpt_s):  # rank 0's clock decides
            st.shear_wall_s = time.time() - t_shear0
            c.wall()
            c.checkpoint(d)
            t_ckpt = time.time()
        if k > 3 * steps_total + 1000:
            st.warnings.append("shear stopped after %d steps without reaching %.2f mm" % (k, 1e3 * D))
            break
    st.shear_wall_s = time.time() - t_shear0


def finish(spec, st, c):
    """Last crack check, quasi-static and servo checks, benchmark loops; ``summary.json``."""
    num, out = spec["numerics"], spec["output"]
    if out["vtk"] and not WORLD.active:
        vtk_snapshot(st, "end")
    if c.tracker is not None:
        c.track_cracks(shear_disp(st), "shear")
        st.tracker = c.tracker_state()
    max_I = float(num["max_inertial_number"])
    max_unb = float(num["max_unbalanced_force"])
    if st.stats_unb:
        med = float(np.median(st.stats_unb))
        if med > max_unb:
            st.warnings.append("quasi-static check: median unbalanced force during shear %.3g "
                               "> %.3g; lower the shear velocity" % (med, max_unb))
        if max(st.stats_I) > max_I:
            st.warnings.append("quasi-static check: inertial number reached %.3g > %.3g; "
                               "lower the shear velocity" % (max(st.stats_I), max_I))
        if st.stats_I_band and max(st.stats_I_band) > max_I:
            st.warnings.append("quasi-static check: inertial number in the shear band reached "
                               "%.3g > %.3g (the band shears faster than v/H); lower the shear "
                               "velocity (dst.inertial_number)" % (max(st.stats_I_band), max_I))
    if st.servo_band_violations:
        st.warnings.append("normal stress outside +-%.0f %% at %d of %d records"
                           % (100 * float(num["stress_tolerance"]), st.servo_band_violations,
                              len(st.stats_unb)))
    c.close()
    extra = {}
    bare = int(num["bare_loop_steps"])
    if WORLD.active:
        extra["mpi"] = mpi_stats(st)
    elif bare > 0:  # benchmark: the same scene stepped without any of our control code
        t0 = time.time()
        for _ in range(bare):
            O.step()
        extra["bare_loop_particle_steps_per_s"] = st.n_balls * bare / (time.time() - t0)
        t0 = time.time()
        O.run(bare, True)  # YADE's own loop (its thread), no Python at all
        extra["bare_orun_particle_steps_per_s"] = st.n_balls * bare / (time.time() - t0)
    c.wall()
    return summary(spec, st, "ok", extra)


# --------------------------------------------------------------------------- outputs
def summary(spec, st, status, extra=None):
    """Write ``summary.json`` (the contract's keys and the run's diagnostics)."""
    ts = os.path.join(RUN_DIR, "timeseries.csv")
    peak = {"shear_stress_kpa": float("nan"), "shear_disp_mm": float("nan"), "at_end": False}
    if os.path.isfile(ts):
        try:
            arr = np.atleast_1d(np.genfromtxt(ts, delimiter=",", names=True))
            if arr.size and "shear_stress_kpa" in arr.dtype.names:
                peak = peak_of(arr["shear_disp_mm"], arr["shear_stress_kpa"],
                               1e3 * float(spec["numerics"]["shear_displacement"]))
        except ValueError:
            pass
    num = spec["numerics"]
    tr = st.tracker or {"counts": [0, 0]}
    n_clumps_end = WORLD.allsum(sum(1 for b in O.bodies if b is not None and b.isClump
                                    and WORLD.owns(b.id)))
    n_patched = WORLD.allsum(st.n_patched)
    if not WORLD.is_root:  # under MPI rank 0 writes the summary
        return {}
    out = {
        "status": status, "test": "dst", "variant": spec["variant"],
        "materials_profile": spec["materials_profile"], "yade_version": sc.yade_version(),
        "normal_stress_kpa": float(spec["normal_stress_pa"]) / 1e3,
        "peak_shear_stress_kpa": peak["shear_stress_kpa"],
        "shear_disp_at_peak_mm": peak["shear_disp_mm"], "peak_at_end": peak["at_end"],
        "n_balls": st.n_balls, "n_bonds": st.n_bonds,
        "n_clumps": len(st.clump_ids), "n_clumps_end": n_clumps_end,
        "clumps": dict(spec["clumps"], n_buried_members_skipped=st.n_buried_skipped, n_ghost_bodies=st.n_ghosts,
                       check=st.clump_check),
        "cracks_tensile": int(tr["counts"][0]), "cracks_shear": int(tr["counts"][1]),
        "cracks_by_moment": int(tr.get("moment_breaks", 0)),
        "bond_law": spec["materials"]["bond_law"],
        "steps": sim_iter(st), "consolidation_steps": st.consolidation_steps,
        "shear_steps": st.shear_steps, "wall_time_s": round(st.wall_time_s, 2),
        "shear_wall_time_s": round(st.shear_wall_s, 2),
        "particle_steps_per_s": (st.n_balls * st.shear_steps / st.shear_wall_s
                                 if st.shear_wall_s > 0 else None),
        "timestep_s": O.dt, "critical_timestep_s": st.dt_crit,
        "timestep_rule": spec["numerics"]["timestep_rule"],
        "timestep_mean_s": sim_time(st) / max(1, sim_iter(st)),
        "density_scaling": dict(spec["density_scaling"], **(
            density_scaling_stats() if spec["density_scaling"]["enabled"] else {})),
        "shear_velocity_m_s": float(num["shear_velocity"]),
        "inertial_number_target": float(num["inertial_number"]),
        "inertial_number": st.I_nominal,
        "inertial_number_max": max(st.stats_I) if st.stats_I else None,
        "inertial_number_band_max": max(st.stats_I_band) if st.stats_I_band else None,
        "inertial_number_band_median": (float(np.median(st.stats_I_band)) if st.stats_I_band
                                        else None),
        "unbalanced_force_median_shear": float(np.median(st.stats_unb)) if st.stats_unb else None,
        "sample_height_mm": 1e3 * st.H,
        "contacts_patched": n_patched,
        "locked_elastic_energy_j": (st.locked_elastic_energy_j
                                    if st.locked_elastic_energy_j >= 0 else None),
        "threads": int(os.environ.get("OMP_NUM_THREADS", "0") or 0),
        "last_checkpoint": st.last_checkpoint, "warnings": st.warnings,
        "resumed": st.resumed,
        "control_time_s": {k: round(v, 3) for k, v in st.control_time_s.items()},
    }
    if st.energy_consolidation:
        out["energy_consolidation"] = st.energy_consolidation
    if extra:
        out.update(extra)
    sc.write_json(os.path.join(RUN_DIR, "summary.json"), out)
    return out


def timed_steps(spec, st, n):
    """``numerics.timing_steps`` = n: step the freshly built scene once (the collider's first
    sort, timed apart), then n times in YADE's own loop (the engines of the run, none of our
    control code), and write the cost to summary.json (status ``timed``; ``srmyade run dst
    --time-steps N``, docs/yade.md)."""
    import resource

    t_built = time.time()
    progress(0.0, "timing %d steps of %d balls, %d bonds" % (n, st.n_balls, st.n_bonds))
    O.run(1, True)  # the collider's first sort and contact search: a one-off, reported apart
    t_first = time.time()
    O.run(n, True)
    wall = time.time() - t_first
    st.wall_time_s = time.time() - T_START
    timing = {"steps": int(n), "wall_s": wall, "s_per_step": wall / n,
              "particle_steps_per_s": st.n_balls * n / wall,
              "first_step_s": t_first - t_built, "scene_build_s": t_built - T_START,
              "n_interactions": int(O.interactions.countReal()),
              "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}
    res = summary(spec, st, "timed", {"timing": timing})
    progress(1.0, "timed: %.3g s per step, %.3g particle-steps/s" % (wall / n,
                                                                     timing["particle_steps_per_s"]))
    return res


def density_scaling_stats():
    """Smallest and median ``state.densityScaling`` of the balls (1 = unscaled; 1/x = x times
    the inertia)."""
    vals = [b.state.densityScaling for b in O.bodies
            if b is not None and b.dynamic and not b.isClumpMember]
    if not vals:
        return {"scaling_min": None, "scaling_median": None}
    return {"scaling_min": float(min(vals)), "scaling_median": float(np.median(vals))}


def diverge(spec, st, reason):
    st.warnings.append("diverged: " + reason)
    summary(spec, st, "diverged", {"reason": reason, "error": "simulation diverged at step %d (t = %.4g s): %s; "
                                            "reduce numerics.timestep_safety" % (sim_iter(st), sim_time(st), reason)})
    if WORLD.is_root:
        print("srmyade: DIVERGED: %s" % reason)
    WORLD.abort(EXIT_DIVERGED)  # under MPI every rank reached the same decision


def mpi_stats(st):
    """Summary block of an MPI run: ranks, balls per rank, lost bodies, communication share."""
    comm = WORLD.gather([WORLD.comm_time()])
    return {"ranks": WORLD.size, "workers": WORLD.size - 1,
            "balls_per_rank": st.mpi["balls_per_rank"], "slab_edges_m": st.mpi["edges"],
            "n_balls_end": WORLD.count_owned_balls(st.ball_ids),
            "comm_time_s_per_rank": [round(t, 3) for t in comm],
            "comm_share": (float(np.mean(comm[1:])) / st.wall_time_s
                           if WORLD.is_root and st.wall_time_s > 0 and len(comm) > 1 else None)}


def start_mpi(spec, st, replay=None):
    """Decompose and distribute the scene (every rank built it identically); after a resume
    from a replay, put back the interactions across subdomains that the split dropped."""
    if spec["density_scaling"]["enabled"] or spec["numerics"]["energy_check"] or \
            int(spec["numerics"]["bare_loop_steps"]) > 0 or \
            int(spec["numerics"]["timing_steps"]) > 0:
        raise sc.SpecError("density scaling, numerics.energy_check, bare_loop_steps and "
                           "timing_steps are not supported under MPI; run without --mpi")
    box = st.box
    st.mpi = srm_mpi.assign_subdomains(WORLD, st.ball_ids, st.owner, st.clump_ids,
                                       box["lower"] + box["upper"] + [box["floor"], box["top"]])
    r_min = min(O.bodies[i].shape.radius for i in st.ball_ids)
    srm_mpi.split(WORLD, 0.5 * r_min)
    if replay is not None and WORLD.rank > 0:
        rank = WORLD.rank
        sc.restore_split_interactions(replay, lambda b: b.subdomain == rank and not b.isSubdomain)


# --------------------------------------------------------------------------- main
def main():
    global WORLD, srm_mpi
    if sc.mpi_world_size() <= 1:
        return run()
    import srm_mpi as mpi_module
    srm_mpi = mpi_module
    WORLD = srm_mpi.make_world()
    try:
        run()
    except SystemExit:
        raise
    except BaseException as exc:  # one rank failing must not leave the others waiting
        WORLD.fail(exc)


def run():
    resumed = "--resume" in sys.argv[1:]
    try:
        spec = sc.read_spec(RUN_DIR)
        if WORLD.active and spec["clumps"]["buried_file"]:  # a by-hand mpiexec, fresh or resumed
            raise sc.SpecError("spec.json clumps.buried_file: buried clump members are left out only in a "
                               "serial run; resume it serially, or export the run directory for MPI "
                               "(srmyade run dst --mpi N)")
        if resumed:
            timestep_rule(spec)  # build_scene checks a fresh run; a resume's saved scene holds the stepper
            side = sc.load_checkpoint(RUN_DIR)
            replay = side.pop("replay", None)
            replay = sc.read_replay(RUN_DIR, replay) if replay else None
            it, tm = side.get("iter", 0), side.get("time", 0.0)  # the run's step and time
            for k in ("scene", "iter", "time", "scene_token", "saved_utc"):
                side.pop(k, None)
            st = DstState.from_json(side)
            st.resumed += 1
            if replay:  # a checkpoint written under MPI: the start scene + its replay
                sc.apply_replay(replay)
                st.iter_offset, st.time_offset_s = int(it) - int(O.iter), float(tm) - float(O.time)
        else:
            st = build_scene(spec)
            replay = None
        if WORLD.active:
            if resumed and replay is None and (st.phase != "consolidation" or st.consolidation_steps):
                # a serial mid-run checkpoint: its interactions, put back after the split
                replay = sc.scene_replay(len(O.bodies))
            if resumed and not WORLD.is_root:
                st.n_patched = 0  # the count so far, on rank 0 only (summed at the end)
            if WORLD.is_root and not resumed:  # the only checkpoint of an MPI run: before the split
                sc.save_checkpoint(RUN_DIR, st.to_json())
                st.last_checkpoint = os.path.join(RUN_DIR, "checkpoint.yade.gz")
            start_mpi(spec, st, replay)
    except sc.SpecError as exc:
        if WORLD.is_root:
            print("srmyade: error: %s" % exc)
        WORLD.abort(EXIT_BAD_RUN_DIR)
    n_timed = int(spec["numerics"]["timing_steps"])
    if n_timed > 0 and not resumed and not WORLD.active:
        timed_steps(spec, st, n_timed)
        WORLD.abort(0)
        return
    progress(0.0, "variant %s, %d balls%s, %d bonds, dt %.3g s%s" % (
        spec["variant"], st.n_balls,
        " (%d buried clump members left out)" % st.n_buried_skipped if st.n_buried_skipped else "",
        st.n_bonds, O.dt, " (resumed)" if resumed else ""))
    c = Controls(spec, st, resumed)
    if st.phase == "consolidation":
        consolidate(spec, st, c, resumed)
    shear(spec, st, c)
    res = finish(spec, st, c)
    if WORLD.is_root:
        progress(1.0, "done: peak %.1f kPa at %.2f mm%s" % (
            res["peak_shear_stress_kpa"], res["shear_disp_at_peak_mm"],
            " (still rising at the end)" if res["peak_at_end"] else ""))
    WORLD.abort(0)


main()
