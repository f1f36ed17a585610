"""The bond law in YADE (issue 15): a two-ball bond with a known bending moment breaks by the
parallel-bond criterion; friction-free intact shear strength; PFC stiffness of unequal balls."""
from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.yade

SCRIPT = r'''
import json, math, os, sys
sys.path.insert(0, os.getcwd())
import srm_common as sc
from yade import O, utils
import yade

law = json.loads(sys.argv[-1]) if len(sys.argv) > 1 and sys.argv[-1].startswith("{") else None
E, r1, r2, sc_pa = 1.0e8, 1.0e-3, 0.5e-3, 1.0e6
block = {"young": E, "poisson": 0.5, "friction_angle": math.atan(0.65), "density": 2500.0,
         "eta_roll": 0.0, "alpha_kr": 0.25, "rolling": 0.0, "damping": 0.0, "label": "block",
         "normal_cohesion": math.pi * sc_pa, "shear_cohesion": math.pi * sc_pa}
spec = {"materials": {"block": block, "bond_law": law}}
mat = O.materials.append(sc._cohfrict(block, cohesive=True))
a = O.bodies.append(utils.sphere((0, 0, 0), r1, material=mat))
b = O.bodies.append(utils.sphere((0, 0, r1 + r2), r2, material=mat))
for i in (a, b):
    O.bodies[i].state.blockedDOFs = "xyzXYZ"
O.engines = [yade.wrapper.ForceResetter(),
             yade.wrapper.InsertionSortCollider([yade.wrapper.Bo1_Sphere_Aabb()]),
             yade.wrapper.InteractionLoop(
                 [yade.wrapper.Ig2_Sphere_Sphere_ScGeom6D()],
                 [yade.wrapper.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys()],
                 [yade.wrapper.Law2_ScGeom6D_CohFrictPhys_CohesionMoment(
                     always_use_moment_law=True, useIncrementalForm=True)]),
             yade.wrapper.NewtonIntegrator(damping=0.0)]
O.dt = 1e-7
pairs = sc.make_bonds([(0, 1)], [a, b], spec)
ph = O.interactions[a, b].phys
out = {"kn": ph.kn, "ks": ph.ks, "kr": ph.kr, "ktw": ph.ktw, "cdf": bool(ph.cohesionDisablesFriction),
       "normal_adhesion": ph.normalAdhesion}
tracker = sc.BondTracker(pairs, [0, 0], law=law)
# pure bending: the balls counter-rotate about x so that their surfaces roll on each other
# (w_a r1 = -w_b r2: no shear displacement); the relative rotation grows at 300 rad/s and the
# bending moment as kr * theta
O.bodies[b].state.angVel = (200.0, 0.0, 0.0)
O.bodies[a].state.angVel = (-100.0, 0.0, 0.0)
steps, broke, kind = 0, None, None
while steps < 20000:
    O.step()
    steps += 1
    mb = ph.moment_bending.norm()
    new = tracker.check()
    if new:
        broke, kind = steps, new[0][0]
        break
    out["mb_last"], out["theta_last"] = mb, 300.0 * O.dt * steps
    out["fs_last"] = ph.shearForce.norm()
out.update(steps=steps, broke_at=broke, kind=kind, n_moment=tracker.n_moment)
print("RESULT " + json.dumps(out))
sys.stdout.flush()
os._exit(0)
'''


def _run(tmp_path: Path, law: dict) -> dict:
    scripts = Path(__file__).resolve().parents[1] / "yade_scripts"
    for f in ("srm_common.py", "srm_contract.py"):
        shutil.copy(scripts / f, tmp_path / f)
    (tmp_path / "bend.py").write_text(SCRIPT)
    p = subprocess.run(["yade", "-n", "-j1", "-x", "bend.py", json.dumps(law)], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    line = [x for x in p.stdout.splitlines() if x.startswith("RESULT ")]
    assert line, p.stdout[-2000:] + p.stderr[-2000:]
    return json.loads(line[0][7:])


LAW = {"friction_while_bonded": False, "moment_strength": True, "moment_factor": 1.0,
       "radius_multiplier": 1.0, "pair_stiffness": "pfc"}


def test_bending_moment_breaks_the_bond_by_the_parallel_bond_criterion(tmp_path):
    r = _run(tmp_path, LAW)
    E, r1, r2, rb = 1.0e8, 1.0e-3, 0.5e-3, 0.5e-3
    kn = 2 * E * rb ** 2 / (r1 + r2)  # PFC: pi E* r_min^2 / (R1 + R2) with E* = 2 E / pi
    assert r["kn"] == pytest.approx(kn, rel=1e-12) and r["ks"] == pytest.approx(0.5 * kn, rel=1e-12)
    assert r["kr"] == pytest.approx(kn * rb ** 2 / 4, rel=1e-12)
    assert r["ktw"] == pytest.approx(0.5 * kn * rb ** 2 / 2, rel=1e-12)
    assert r["cdf"] is True
    # sigma = |Mb| Rb / I reaches 1 MPa at Mb = 1e6 * pi rb^3 / 4 -> theta = Mb / kr
    mb_fail = 1e6 * 3.141592653589793 * rb ** 3 / 4
    theta_fail = mb_fail / r["kr"]
    assert r["kind"] == "tensile" and r["n_moment"] == 1
    assert 300.0 * 1e-7 * r["broke_at"] == pytest.approx(theta_fail, rel=0.02)
    assert r["mb_last"] == pytest.approx(r["kr"] * r["theta_last"], rel=0.02)
    assert r["mb_last"] < mb_fail
    assert r["fs_last"] < 1e-6 * r["normal_adhesion"]  # no shear: a pure bending failure


def test_without_the_moment_term_bending_never_breaks(tmp_path):
    r = _run(tmp_path, dict(LAW, moment_strength=False, pair_stiffness="yade",
                            friction_while_bonded=True))
    assert r["broke_at"] is None and r["n_moment"] == 0
    assert r["mb_last"] > 5 * 1e6 * 3.141592653589793 * 0.5e-3 ** 3 / 4  # far past the moment limit
    assert r["kn"] == pytest.approx(2 * 1e8 * 1e-3 * 0.5e-3 / 1.5e-3, rel=1e-12)  # YADE's own kn
    assert r["cdf"] is False
