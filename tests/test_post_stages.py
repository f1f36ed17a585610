"""Peak, residual, stages O-A-B-C and run parsing on curves with known answers."""
import json

import numpy as np
import pandas as pd
import pytest

from srmyade.errors import InputError
from srmyade.post import detect_stages, find_peak, read_run, residual_stress, run_metrics, write_synthetic_run


def _piecewise():
    """τ: 0 -> 100 kPa at δ=2, down to 60 at δ=6, flat to δ=10; δv: -0.5 mm at δ=1, then +0.1/mm."""
    d = np.round(np.arange(0.0, 10.0 + 1e-9, 0.01), 10)
    tau = np.interp(d, [0, 2, 6, 10], [0, 100, 60, 60])
    dv = np.interp(d, [0, 1, 10], [0, -0.5, 0.4])
    return d, tau, dv


def test_peak_and_residual_of_a_known_curve():
    d, tau, _ = _piecewise()
    p = find_peak(d, tau)
    assert p["shear_disp_mm"] == pytest.approx(2.0)
    assert p["shear_stress_kpa"] == pytest.approx(100.0)
    assert not p["at_end"]
    assert residual_stress(d, tau) == pytest.approx(60.0)
    # linear tail: mean over the last 10 % of [0, 10] is the midpoint value 9.5
    assert residual_stress(d, d) == pytest.approx(9.5, abs=1e-9)
    assert residual_stress(d, d, fraction=0.5) == pytest.approx(7.5, abs=1e-9)


def test_stages_of_a_known_curve():
    d, tau, dv = _piecewise()
    st = detect_stages(d, dv, tau)
    assert st["O"]["shear_disp_mm"] == 0.0
    assert st["A"]["shear_disp_mm"] == pytest.approx(1.0)
    assert st["A"]["vertical_disp_mm"] == pytest.approx(-0.5)
    assert st["B"]["shear_disp_mm"] == pytest.approx(2.0)
    assert st["C"]["shear_disp_mm"] == pytest.approx(10.0)
    assert st["notes"] == []


def test_stage_edge_cases_are_noted():
    d = np.linspace(0.0, 10.0, 201)
    # dilation from the start, peak at 5: A = O
    st = detect_stages(d, 0.05 * d, np.interp(d, [0, 5, 10], [0, 50, 40]))
    assert st["A"]["index"] == 0 and any("dilates from the start" in n for n in st["notes"])
    # still contracting after the peak: A is the maximum contraction up to B
    dv = -0.1 * d
    st = detect_stages(d, dv, np.interp(d, [0, 4, 10], [0, 50, 40]))
    assert st["A"]["shear_disp_mm"] == pytest.approx(4.0) == st["B"]["shear_disp_mm"]
    assert any("contraction continues after the peak" in n for n in st["notes"])
    # hardening to the end: B = C
    st = detect_stages(d, dv, d)
    assert st["B"]["index"] == st["C"]["index"] == 200
    assert any("still hardening" in n for n in st["notes"])


def test_curve_input_errors():
    with pytest.raises(InputError, match="at least 2"):
        find_peak([1.0], [2.0])
    with pytest.raises(InputError, match="non-finite"):
        find_peak([0.0, 1.0], [0.0, np.nan])
    with pytest.raises(InputError, match="must be in"):
        residual_stress([0, 1, 2], [0, 1, 2], fraction=0.0)


def test_synthetic_run_metrics(tmp_path):
    run_dir = write_synthetic_run(tmp_path, variant="intact", normal_stress_kpa=200.0, cohesion_kpa=25.0,
                                  friction_deg=40.0, peak_disp_mm=4.0, contraction_disp_mm=1.5,
                                  contraction_mm=0.3, total_disp_mm=15.0)
    run = read_run(run_dir)
    assert run.complete and run.status == "ok" and run.variant == "intact"
    assert run.normal_stress_kpa == 200.0
    assert run.shear_plane_z_mm == pytest.approx(50.0)
    m = run_metrics(run)
    assert m["peak_shear_stress_kpa"] == pytest.approx(25.0 + 200.0 * np.tan(np.radians(40.0)), rel=1e-5)
    assert m["shear_disp_at_peak_mm"] == pytest.approx(4.0)
    assert m["disp_A_mm"] == pytest.approx(1.5)
    assert m["max_contraction_mm"] == pytest.approx(0.3, rel=1e-5)
    assert (m["cracks_tensile"], m["cracks_shear"], m["cracks_total"]) == (240, 60, 300)
    assert m["tensile_fraction"] == pytest.approx(0.8)
    assert m["normal_stress_dev_pct"] == pytest.approx(0.5, abs=0.01)
    # every crack gets a displacement, from the time series where the file lacks it
    cr = pd.read_csv(run_dir / "cracks.csv").drop(columns="shear_disp_mm")
    cr.to_csv(run_dir / "cracks.csv", index=False)
    again = read_run(run_dir)
    np.testing.assert_allclose(again.cracks["shear_disp_mm"], run.cracks["shear_disp_mm"], atol=1e-3)


def test_early_stopped_and_diverged_runs_are_marked(tmp_path):
    killed = read_run(write_synthetic_run(tmp_path / "a", stop_at_mm=6.0))
    assert not killed.complete and killed.status == "incomplete"
    assert any("6.00 of 15.00 mm" in n for n in killed.notes)
    assert killed.timeseries["shear_disp_mm"].max() == pytest.approx(6.0)
    diverged = read_run(write_synthetic_run(tmp_path / "b", stop_at_mm=3.0, status="diverged"))
    assert not diverged.complete and diverged.status == "diverged"
    m = run_metrics(diverged)
    assert m["peak_at_end"]  # stopped before the 4 mm peak


def test_truncated_last_line_is_tolerated(tmp_path):
    run_dir = write_synthetic_run(tmp_path, stop_at_mm=5.0)
    ts = run_dir / "timeseries.csv"
    ts.write_text(ts.read_text() + "2000,5.05,0.1")  # a record cut mid-write
    run = read_run(run_dir)
    assert run.timeseries["shear_disp_mm"].max() == pytest.approx(5.0)


def test_bad_run_directories(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_run(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no timeseries.csv"):
        read_run(tmp_path / "empty")
    run_dir = write_synthetic_run(tmp_path)
    df = pd.read_csv(run_dir / "timeseries.csv").drop(columns="cracks_shear")
    df.to_csv(run_dir / "timeseries.csv", index=False)
    with pytest.raises(InputError, match="cracks_shear"):
        read_run(run_dir)


def test_identity_falls_back_to_directory_name(tmp_path):
    run_dir = write_synthetic_run(tmp_path, variant="soil", normal_stress_kpa=150.0)
    (run_dir / "summary.json").unlink()
    (run_dir / "spec.json").write_text(json.dumps({"test": "dst"}))
    run = read_run(run_dir)
    assert (run.variant, run.normal_stress_kpa) == ("soil", 150.0)


def test_shear_plane_from_index_before_sample(tmp_path):
    run_dir = write_synthetic_run(tmp_path)
    assert read_run(run_dir).shear_plane_z_mm == pytest.approx(50.0)  # from sample.npz
    (run_dir / "rotations").mkdir()
    (run_dir / "rotations" / "rotations.json").write_text(json.dumps({"shear_plane_z_mm": 42.0}))
    assert read_run(run_dir).shear_plane_z_mm == pytest.approx(42.0)
