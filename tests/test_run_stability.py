"""Numerical stability of the DST script with the real YADE (issue 12): divergence detection,
energy bookkeeping, quasi-static warnings, bit-identical repeat runs at -j1."""
from __future__ import annotations

import json

import numpy as np
import pytest

from srmyade.config import load_config
from srmyade.errors import DivergenceError
from srmyade.run import export_dst
from srmyade.run.synthetic import make_test_sample
from srmyade.run.yade_runner import run_yade

pytestmark = pytest.mark.yade


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    d = tmp_path_factory.mktemp("stab_sample")
    make_test_sample(d, diameter=0.05, height=0.03, soil_radius=(0.0024, 0.0025), seed=3)
    return d


def _export(sample, out, *, spec_numerics=None, **dst):
    base = {"record_interval_mm": 0.1, "shear_strain": 0.01}
    base.update(dst)
    run_dir = export_dst(sample, out, variant="soil", normal_stress_kpa=100.0,
                         cfg=load_config("paper", overrides={"dst": base}))
    if spec_numerics:
        spec = json.loads((run_dir / "spec.json").read_text())
        spec["numerics"].update(spec_numerics)
        (run_dir / "spec.json").write_text(json.dumps(spec))
    return run_dir


def test_too_large_timestep_is_detected(sample, tmp_path):
    run_dir = _export(sample, tmp_path / "div", timestep_safety=3.0)
    with pytest.raises(DivergenceError, match="diverged"):
        run_yade(run_dir, "run_dst.py", threads=1, show_progress=False)
    summ = json.loads((run_dir / "summary.json").read_text())
    assert summ["status"] == "diverged"
    assert "reduce numerics.timestep_safety" in summ["error"]
    assert summ["timestep_s"] == pytest.approx(3.0 * summ["critical_timestep_s"])
    # it stopped early, left its last checkpoint, and wrote no garbage rows
    assert summ["steps"] < 2000
    assert summ["last_checkpoint"] and (run_dir / "checkpoint.yade.gz").is_file()
    ts = (run_dir / "timeseries.csv")
    assert not ts.exists() or len(ts.read_text().splitlines()) <= 1


def test_energy_balance_of_consolidation(sample, tmp_path):
    # without local damping every term is tracked: boundary + gravity work = kinetic + elastic
    # + friction + rolling dissipation (YADE's nonviscDamp tally is not used here)
    run_dir = _export(sample, tmp_path / "energy", max_consolidation_steps=2500,
                      spec_numerics={"energy_check": True, "damping": 0.0})
    summ = run_yade(run_dir, "run_dst.py", threads=1, show_progress=False)
    e = summ["energy_consolidation"]
    assert e["boundary_work_j"] > 0.01  # the plate did real work
    assert e["elastic_j"] > 0.1 * e["input_j"] and e["friction_dissipation_j"] > 0
    assert e["damping_dissipation_j"] == 0.0
    assert e["relative_error"] < 0.02, e


def test_quasi_static_warning_when_sheared_too_fast(sample, tmp_path):
    run_dir = _export(sample, tmp_path / "fast", spec_numerics={"shear_velocity": 1.5})
    summ = run_yade(run_dir, "run_dst.py", threads=1, show_progress=False)
    assert summ["status"] == "ok"
    assert summ["inertial_number_max"] > 5e-3
    assert any("quasi-static" in w and "inertial number" in w for w in summ["warnings"])


def test_same_seed_same_machine_bit_identical(sample, tmp_path):
    texts = []
    for k in range(2):
        run_dir = _export(sample, tmp_path / f"rep{k}", shear_strain=0.01)
        run_yade(run_dir, "run_dst.py", threads=1, show_progress=False)
        texts.append((run_dir / "timeseries.csv").read_bytes())
    assert len(texts[0].splitlines()) > 4
    assert texts[0] == texts[1]
    a = np.genfromtxt(tmp_path / "rep0" / "timeseries.csv", delimiter=",", names=True)
    assert np.all(np.isfinite(a["shear_stress_kpa"]))


@pytest.fixture(scope="module")
def block_sample(tmp_path_factory):
    d = tmp_path_factory.mktemp("ds_sample")
    make_test_sample(d, diameter=0.05, height=0.03, soil_radius=(0.0024, 0.0025),
                     blocks=[((0.0, 0.0, 0.015), 0.008)], block_ball_radius=0.0015, seed=4)
    return d


def test_density_scaling_keeps_the_consolidated_column_and_raises_the_time_step(block_sample, tmp_path):
    """YADE density scaling changes inertia, not weight: the consolidated column carries the same
    load (floor reaction = plate force + weight) within 1 %, with a larger time step."""
    runs = {}
    for on in (False, True):
        # Table 3's soil: the test balls (r 2.4-2.5 mm) are not the soil calibration's
        cfg = load_config("paper", overrides={"materials": {"profile": "table3"}, "dst": {
            "record_interval_mm": 0.1, "shear_strain": 0.004, "density_scaling": on,
            "density_scaling_factor": 3.0, "consolidation_unbalanced": 0.01,
            "gravity_m_s2": 100.0}})  # a weight ~ 1/7 of the plate force, so a scaled weight would show
        rd = export_dst(block_sample, tmp_path / f"ds_{on}", variant="fractured", normal_stress_kpa=50.0,
                        cfg=cfg)
        summ = run_yade(rd, "run_dst.py", threads=1, show_progress=False)
        ts = np.genfromtxt(rd / "timeseries.csv", delimiter=",", names=True)
        runs[on] = (summ, ts[0])
    (s0, r0), (s1, r1) = runs[False], runs[True]
    assert s0["density_scaling"]["enabled"] is False and s1["density_scaling"]["enabled"] is True
    assert s1["density_scaling"]["target_timestep_s"] == pytest.approx(3.0 * s0["timestep_s"])
    assert s1["timestep_s"] > 1.5 * s0["timestep_s"]
    assert s1["density_scaling"]["scaling_min"] < 1.0  # some balls got heavier inertia
    for key in ("floor_force_kn", "normal_force_kn"):
        assert r1[key] == pytest.approx(r0[key], rel=0.01), key
    # the weight is unchanged: the balls push the floor down (force < 0) by the plate force plus
    # the sample's weight, in both runs
    w0, w1 = -r0["floor_force_kn"] - r0["normal_force_kn"], -r1["floor_force_kn"] - r1["normal_force_kn"]
    assert w0 > 0.005  # kN: the sample's weight at 100 m/s^2 (~6.6 N)
    assert w1 == pytest.approx(w0, rel=0.1)
