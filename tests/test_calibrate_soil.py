"""Soil calibration (issue 16): the tuner on synthetic responses, resume, outputs, CLI."""
from __future__ import annotations

import argparse
import csv
import json
import math

import numpy as np
import pytest
import yaml

from srmyade.calibrate import soil as cal
from srmyade.calibrate.soil import EVAL_COLUMNS, calibrate_soil, read_evaluations, tune
from srmyade.config import load_config

BOUNDS = ((0.1, 1.2), (0.0, 0.3))
TARGET, TOL = (20.8, 29.6), (3.0, 1.5)


def linear(x):
    f, r = x
    return 5 + 60 * r + 5 * f, 18 + 20 * f + 15 * r


def nonlinear(x):
    f, r = x
    return 4 + 90 * r ** 1.2 + 3 * math.sqrt(f), math.degrees(math.atan(0.25 + 0.45 * f ** 0.8 + 0.6 * r))


def _tune(fun, **kw):
    args = {"target": TARGET, "tol": TOL, "start": (0.5, 0.05), "step": (0.15, 0.05),
            "bounds": BOUNDS, "max_evaluations": 8}
    args.update(kw)
    return tune(fun, **args)


def test_tuner_linear_response_exact_after_three_points():
    res = _tune(linear)
    # the optimum of the linear response: 5 f + 60 r = 15.8, 20 f + 15 r = 11.6
    r_opt = (15.8 - 5 * 11.6 / 20) / (60 - 5 * 15 / 20)
    f_opt = (11.6 - 15 * r_opt) / 20
    assert res["converged"] and res["reason"] == "converged"
    assert res["evaluations"] == 4
    assert [h["kind"] for h in res["history"]] == ["start", "fd", "fd", "newton"]
    assert res["best"]["x"] == pytest.approx([f_opt, r_opt], abs=1e-9)
    assert res["best"]["y"] == pytest.approx(list(TARGET), abs=1e-8)


def test_tuner_nonlinear_response_within_tolerance():
    res = _tune(nonlinear)
    assert res["converged"]
    assert res["evaluations"] <= 6
    c, phi = nonlinear(res["best"]["x"])
    assert abs(c - TARGET[0]) <= TOL[0] and abs(phi - TARGET[1]) <= TOL[1]
    xs = np.array([h["x"] for h in res["history"]])
    assert np.all(xs >= [b[0] for b in BOUNDS]) and np.all(xs <= [b[1] for b in BOUNDS])


def test_tuner_unreachable_target_reports_closest_and_range():
    def weak(x):  # cohesion at most 8 kPa in the rolling range: 20.8 is out of reach
        return 5 + 10 * x[1], 18 + 20 * x[0]

    res = _tune(weak, max_evaluations=10)
    assert not res["converged"] and res["reason"] == "unreachable"
    assert res["evaluations"] < 10
    # closest: rolling at its upper bound, friction where phi = 29.6
    assert res["best"]["x"] == pytest.approx([0.58, 0.3], abs=1e-6)
    assert res["best"]["y"] == pytest.approx([8.0, 29.6], abs=1e-6)
    assert res["range_tried"][1][1] == pytest.approx(0.3)
    assert res["range_tried"][0][0] <= 0.5 <= res["range_tried"][0][1]
    assert res["bounds"] == [[0.1, 1.2], [0.0, 0.3]]


def test_tuner_bad_bounds():
    from srmyade.errors import InputError

    with pytest.raises(InputError, match="each range needs low < high"):
        _tune(linear, bounds=((0.5, 0.5), (0.0, 0.3)))


class FakeDST:
    """A synthetic soil DST: peak = c + sigma tan(phi) of :func:`linear` at the cfg's soil."""

    def __init__(self, fun=linear):
        self.calls, self.fun = [], fun

    def __call__(self, sample_dir, run_dir, cfg, sigma):
        self.calls.append((cfg.materials.soil.friction, cfg.materials.soil.rolling, sigma))
        c, phi = self.fun((cfg.materials.soil.friction, cfg.materials.soil.rolling))
        return {"status": "ok", "peak_shear_stress_kpa": c + sigma * math.tan(math.radians(phi)),
                "shear_disp_at_peak_mm": 5.0 + sigma / 100, "peak_at_end": sigma >= 500}


def _cfg(**cal_over):
    # the synthetic responses are functions of (friction, rolling): tune those (the preset's
    # default second parameter is E*)
    over = {"quick_max_evaluations": 5, "quick_box_diameter_mm": 60.0, "second_parameter": "rolling"}
    over.update(cal_over)
    return load_config("paper", overrides={"calibrate_soil": over,
                                           "soil": {"radius_mm": [2.4, 2.5]}})


def test_calibrate_soil_outputs(tmp_path):
    fake = FakeDST()
    s = calibrate_soil(_cfg(), tmp_path, quick=True, runner=fake)
    assert s["converged"] and s["reason"] == "converged"
    assert len(fake.calls) == 4 * 3  # 4 evaluations x 3 quick stresses
    with (tmp_path / "evaluations.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0].keys()) == EVAL_COLUMNS
    assert len(rows) == 12 and {float(r["normal_stress_kpa"]) for r in rows} == {100, 300, 500}
    doc = yaml.safe_load((tmp_path / "soil_calibration.yaml").read_text())
    assert set(doc["soil"]) == {"density_kg_m3", "damping", "young_mpa", "poisson", "friction",
                                "rolling", "bond_tensile_mpa", "bond_shear_mpa"}
    assert doc["soil"]["young_mpa"] == 10.0 and doc["soil"]["bond_shear_mpa"] == 0.0
    c = doc["calibration"]
    assert c["test"] == "soil_dst" and c["evaluations"] == 4 and c["box_diameter_mm"] == 60.0
    assert c["soil_radius_mm"] == [2.4, 2.5] and c["shear_strain"] == 0.1
    assert c["achieved"]["cohesion_kpa"] == pytest.approx(20.8, abs=1e-3)
    assert c["achieved"]["friction_deg"] == pytest.approx(29.6, abs=1e-3)
    assert c["target"] == {"cohesion_kpa": 20.8, "friction_deg": 29.6, "cohesion_tol_kpa": 3.0,
                           "friction_tol_deg": 1.5}
    summ = json.loads((tmp_path / "summary.json").read_text())
    assert {"versions", "config", "config_hash", "target", "achieved", "box",
            "wall_time_s"} <= set(summ)
    assert summ["achieved"]["n_peak_at_end"] == 1  # the 500 kPa test "still rising"
    assert summ["box"]["diameter_mm"] == 60.0
    assert (tmp_path / "calibration.png").stat().st_size > 10_000
    # the soil-only sample was built once and reused
    assert [p.name for p in (tmp_path / "samples").iterdir()] == ["d60mm_s1"]


def test_resume_skips_finished_evaluations(tmp_path):
    first = FakeDST()
    s1 = calibrate_soil(_cfg(), tmp_path, quick=True, runner=first)
    path = tmp_path / "evaluations.csv"
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:-4]) + "\n")  # "killed": the last 4 DSTs never finished
    again = FakeDST()
    s2 = calibrate_soil(_cfg(), tmp_path, quick=True, runner=again)
    assert len(again.calls) == 4  # only the missing ones ran
    # the DSTs run on two threads: rows land in the order they finish, so compare as sets
    removed = list(csv.DictReader([lines[0]] + lines[-4:]))
    missing = sorted((float(r["friction"]), float(r["rolling"]), float(r["normal_stress_kpa"]))
                     for r in removed)
    assert np.allclose(sorted(again.calls), missing, rtol=1e-6, atol=0)
    assert len(first.calls) == 12
    assert s2["achieved"]["friction"] == s1["achieved"]["friction"]
    assert s2["achieved"]["rolling"] == s1["achieved"]["rolling"]
    assert len(read_evaluations(path)) == 12
    third = FakeDST()
    calibrate_soil(_cfg(), tmp_path, quick=True, runner=third)
    assert third.calls == []


def _cli(tmp_path, max_evaluations: int, *args: str) -> int:
    """``srmyade calibrate soil --config CFG ARGS`` on the 60 mm quick box, soil r 2.4-2.5 mm,
    (friction, rolling) tuned: its exit code."""
    from srmyade.calibrate.soil_commands import register_soil

    cfg_file = tmp_path / "cfg.yaml"
    cfg_file.write_text(yaml.safe_dump({"soil": {"radius_mm": [2.4, 2.5]},
                                        "calibrate_soil": {"quick_box_diameter_mm": 60.0,
                                                           "second_parameter": "rolling",
                                                           "quick_max_evaluations": max_evaluations}}))
    p = argparse.ArgumentParser()
    register_soil(p.add_subparsers())
    a = p.parse_args(["soil", "--config", str(cfg_file), *args])
    return a.func(a)


def test_unreachable_target_cli_message(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cal, "run_soil_dst", FakeDST(lambda x: (5 + 10 * x[1], 18 + 20 * x[0])))
    assert _cli(tmp_path, 8, "--out", str(tmp_path / "o"), "--quick", "--verify-diameter-mm", "90") == 1
    err = capsys.readouterr().err
    assert "target is out of reach" in err and "tried friction [" in err and "rolling [" in err
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["reason"] == "unreachable" and s["range_tried"]["rolling"][1] == pytest.approx(0.3)
    # a calibration that did not reach its target is not verified (no wide-box DSTs run)
    assert s["verification"] is None and not (tmp_path / "o" / "verification.png").exists()
    assert not (tmp_path / "o" / "samples" / "d90mm_s1").exists()


def test_calibration_plan_needs_three_stresses():
    from srmyade.errors import InputError

    cfg = load_config("paper", overrides={"calibrate_soil": {"quick_normal_stresses_kpa": [100.0, 200.0]}})
    with pytest.raises(InputError, match=">= 3 different normal stresses"):
        cal.calibration_plan(cfg, quick=True)


@pytest.mark.yade
def test_soil_dst_on_a_soil_only_sample(tmp_path):
    """One short YADE DST on a soil-only sample; a finished run directory is not re-run."""
    import time

    cfg = load_config("paper", overrides={"dst": {"shear_strain": 0.04}})
    plan = cal.calibration_plan(cfg, quick=True)
    sdir = cal.soil_sample(cfg, tmp_path / "samples", diameter_mm=98.0, height_mm=70.0, seed=1)
    rcfg = cal._box_cfg(cfg, 98.0, 70.0, 0.5, 0.05)
    s = cal.run_soil_dst(sdir, tmp_path / "run", rcfg, 500.0)
    assert s["status"] == "ok"
    assert 0.2 < s["peak_shear_stress_kpa"] / 500.0 < 1.2
    assert plan["box_diameter_mm"] == 98.0
    assert s["peak_at_end"] == (s["shear_disp_at_peak_mm"] >= 0.95 * 0.04 * 98.0)
    t0 = time.time()
    again = cal.run_soil_dst(sdir, tmp_path / "run", rcfg, 500.0)  # read back, not re-run
    assert time.time() - t0 < 5 and "returncode" not in again
    assert again["peak_shear_stress_kpa"] == s["peak_shear_stress_kpa"]


def stiff(x):
    """c falls and phi rises with the modulus (as measured: E* 10 -> 30 MPa moved c -8 kPa,
    phi +6.5 deg at friction 0.41); friction raises both."""
    f, E = x
    return 33.0 + 27.0 * (f - 0.4) - 0.4 * (E - 10.0), 28.3 + 11.6 * (f - 0.4) + 0.33 * (E - 10.0)


class FakeStiffDST(FakeDST):
    def __call__(self, sample_dir, run_dir, cfg, sigma):
        s = cfg.materials.soil
        self.calls.append((s.friction, s.rolling, s.young_mpa, sigma))
        c, phi = self.fun((s.friction, s.young_mpa))
        return {"status": "ok", "peak_shear_stress_kpa": c + sigma * math.tan(math.radians(phi)),
                "shear_disp_at_peak_mm": 5.0, "peak_at_end": False}


def test_calibrate_friction_and_modulus(tmp_path):
    """``second_parameter: young_mpa``: the tuner moves friction and E* (rolling kept), the
    modulus is in every row, the run directories and the calibrated soil section."""
    cfg = _cfg(second_parameter="young_mpa", young_range_mpa=[5.0, 60.0], young_step_mpa=5.0, quick_max_evaluations=6)
    cfg.materials.soil.friction, cfg.materials.soil.rolling = 0.4, 0.0
    fake = FakeStiffDST(stiff)
    s = calibrate_soil(cfg, tmp_path, quick=True, runner=fake)
    # the exact optimum of the linear response: 27 df - 0.4 dE = -12.2, 11.6 df + 0.33 dE = 1.3
    A = np.array([[27.0, -0.4], [11.6, 0.33]])
    df, dE = np.linalg.solve(A, [20.8 - 33.0, 29.6 - 28.3])
    assert s["converged"] and s["tuned"] == ["friction", "young_mpa"]
    assert s["achieved"]["friction"] == pytest.approx(0.4 + df, abs=1e-6)
    assert s["achieved"]["young_mpa"] == pytest.approx(10.0 + dE, abs=1e-4)
    assert s["achieved"]["rolling"] == 0.0 and {c[1] for c in fake.calls} == {0.0}
    assert s["evaluations"][1]["young_mpa"] == pytest.approx(10.0)       # fd in friction
    assert s["evaluations"][2]["young_mpa"] == pytest.approx(15.0)       # fd in E*: young_step_mpa
    rows = read_evaluations(tmp_path / "evaluations.csv")
    assert {round(r["young_mpa"], 6) for r in rows} == {round(c[2], 6) for c in fake.calls}
    assert all("_E" in r["run_dir"] for r in rows)
    doc = yaml.safe_load((tmp_path / "soil_calibration.yaml").read_text())
    assert doc["soil"]["young_mpa"] == pytest.approx(10.0 + dE, abs=1e-4)
    assert doc["calibration"]["tuned"] == ["friction", "young_mpa"]
    assert s["bounds"]["young_mpa"] == [5.0, 60.0]


def test_an_older_evaluations_file_resumes_and_gains_the_modulus_column(tmp_path):
    """A cache written before ``young_mpa`` existed is read as the config's modulus, not re-run,
    and rewritten with the new column when the calibration next reads it."""
    first = FakeDST()
    calibrate_soil(_cfg(), tmp_path, quick=True, runner=first)
    path = tmp_path / "evaluations.csv"
    with path.open() as fh:
        old = list(csv.DictReader(fh))
    cols = [c for c in EVAL_COLUMNS if c != "young_mpa"]
    with path.open("w", newline="") as fh:  # the old layout, minus the last 3 DSTs
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(old[:-3])
    again = FakeDST()
    calibrate_soil(_cfg(), tmp_path, quick=True, runner=again)
    missing = sorted((float(r["friction"]), float(r["rolling"]), float(r["normal_stress_kpa"]))
                     for r in old[-3:])   # rows land in the order the two threads finish them
    assert np.allclose(sorted(again.calls), missing, rtol=1e-6, atol=0)
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0].keys()) == EVAL_COLUMNS and len(rows) == len(old)
    assert {float(r["young_mpa"]) for r in rows} == {10.0}


def test_second_parameter_is_checked():
    from srmyade.config import ConfigError

    with pytest.raises(ConfigError, match="second_parameter = 'modulus': must be rolling or young_mpa"):
        _cfg(second_parameter="modulus")


def test_an_older_cache_keeps_its_modulus_when_the_modulus_is_tuned(tmp_path):
    """Rows without ``young_mpa`` ran at the config's E*: when a (friction, E*) calibration
    appends rows at other moduli, the old rows keep the config's, not the new rows' value."""
    cfg = _cfg(second_parameter="young_mpa", young_range_mpa=[5.0, 60.0], young_step_mpa=5.0, quick_max_evaluations=2)
    cfg.materials.soil.friction, cfg.materials.soil.rolling = 0.4, 0.0
    # the start and the fd step in friction, both at E* 10 MPa
    calibrate_soil(cfg, tmp_path, quick=True, runner=FakeStiffDST(stiff))
    path = tmp_path / "evaluations.csv"
    with path.open() as fh:
        old = list(csv.DictReader(fh))
    cols = [c for c in EVAL_COLUMNS if c != "young_mpa"]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(old)
    again = FakeStiffDST(stiff)
    cfg.calibrate_soil.quick_max_evaluations = 3
    calibrate_soil(cfg, tmp_path, quick=True, runner=again)
    assert {c[2] for c in again.calls} == {15.0} and len(again.calls) == 3  # only the fd in E* ran
    rows = read_evaluations(path)
    assert sorted(r["young_mpa"] for r in rows) == [10.0] * 6 + [15.0] * 3


# --------------------------------------------------------------------------- the shipped calibration
def test_the_paper_preset_carries_the_shipped_soil_calibration():
    from importlib import resources

    from srmyade.config import materials_profile_label

    shipped = yaml.safe_load(resources.files("srmyade.presets").joinpath("calibrated_soil.yaml")
                             .read_text())
    paper = load_config("paper")
    for k, v in shipped["soil"].items():
        assert getattr(paper.materials.soil, k) == v, k
    rec = shipped["calibration"]
    assert rec["soil_radius_mm"] == paper.soil.radius_mm == [4.8, 5.0]
    # what it was calibrated to, and that it met the lab's tolerances on its own box
    assert abs(rec["achieved"]["cohesion_kpa"] - 20.8) <= 3.0
    assert abs(rec["achieved"]["friction_deg"] - 29.6) <= 1.5
    label = materials_profile_label(paper.materials)
    assert "soil: srmyade/presets/calibrated_soil.yaml" in label
    assert paper.materials.calibration_not_applied == []
    # what its verification on the wider box found is in every label that names it
    ver = shipped["verification"]
    assert ver["box_diameter_mm"] >= 1.5 * rec["box_diameter_mm"] and set(ver["seeds"]) <= {1, 2}
    assert ver["width_ratio"] == pytest.approx(ver["box_diameter_mm"] / rec["box_diameter_mm"], abs=1e-3)
    assert (ver["friction"], ver["rolling"], ver["young_mpa"]) == (
        shipped["soil"]["friction"], shipped["soil"]["rolling"], shipped["soil"]["young_mpa"])
    # the record's c and phi are the fit of its own peaks, and its verdict follows from them
    from srmyade.post.mohr_coulomb import fit_mohr_coulomb
    fit = fit_mohr_coulomb([p["normal_stress_kpa"] for p in ver["peaks"]],
                           [p["peak_kpa"] for p in ver["peaks"]])
    assert fit["cohesion_kpa"] == pytest.approx(ver["cohesion_kpa"], abs=2e-3)
    assert fit["friction_angle_deg"] == pytest.approx(ver["friction_deg"], abs=2e-3)
    missed = [k for k, ok in ver["within_tolerance"].items() if not ok]
    assert (abs(ver["friction_deg"] - 29.6) <= 1.5) == ("friction" not in missed)
    assert (abs(ver["cohesion_kpa"] - 20.8) <= 3.0) == ("cohesion" not in missed)
    if missed:
        assert f"[verification on a 333.2 mm box: {', '.join(missed)} outside tolerance]" in label
    else:
        assert "verification" not in label and "not verified" not in label
    # table3 keeps the raw numbers
    t3 = load_config({"materials": {"profile": "table3"}}).materials.soil
    assert (t3.friction, t3.rolling, t3.young_mpa) == (0.5, 0.05, 10.0)


def test_another_soil_radius_keeps_table3_soil_and_says_why():
    from srmyade.config import materials_profile_label

    cfg = load_config("paper", overrides={"soil": {"radius_mm": [2.4, 2.5]}})
    t3 = load_config({"materials": {"profile": "table3"}}).materials
    assert cfg.materials.soil == t3.soil
    assert cfg.materials.block == load_config("paper").materials.block  # the block one still holds
    label = materials_profile_label(cfg.materials)
    assert "soil: table3 (srmyade/presets/calibrated_soil.yaml not applied: calibrated with soil " \
           "balls of r 4.80-5.00 mm, soil.radius_mm is [2.4, 2.5])" in label


def test_a_named_soil_calibration_must_match_the_soil_radius(tmp_path):
    from srmyade.config import ConfigError, materials_profile_label

    calibrate_soil(_cfg(), tmp_path, quick=True, runner=FakeDST())
    f = tmp_path / "soil_calibration.yaml"
    friction = yaml.safe_load(f.read_text())["soil"]["friction"]
    # at its own ball size it is the soil of the calibrated profile
    cfg = load_config("paper", overrides={"soil": {"radius_mm": [2.4, 2.5]},
                                          "materials": {"calibration_soil": str(f)}})
    assert cfg.materials.soil.friction == pytest.approx(friction) and friction != 0.5
    assert f"soil: {f}" in materials_profile_label(cfg.materials)
    # at another it is refused, with the fix
    with pytest.raises(ConfigError, match=r"r 2.40-2.50 mm, soil.radius_mm is \[4.8, 5.0\].*"
                                          r"calibrate soil"):
        load_config("paper", overrides={"materials": {"calibration_soil": str(f)}})


class BoxDST(FakeDST):
    """:class:`FakeDST` whose strength falls with the box: phi - 2 deg and c + 1 kPa on boxes
    wider than 80 mm (the synthetic analogue of the 22.5 -> 34 diameter change)."""

    def __call__(self, sample_dir, run_dir, cfg, sigma):
        self.calls.append((cfg.materials.soil.friction, cfg.materials.soil.rolling, sigma,
                           cfg.box.diameter_mm))
        c, phi = self.fun((cfg.materials.soil.friction, cfg.materials.soil.rolling))
        if cfg.box.diameter_mm > 80.0:
            c, phi = c + 1.0, phi - 2.0
        return {"status": "ok", "peak_shear_stress_kpa": c + sigma * math.tan(math.radians(phi)),
                "shear_disp_at_peak_mm": 5.0 + sigma / 100, "peak_at_end": False}


def test_verification_on_a_wider_box_is_recorded_and_labels_the_runs(tmp_path):
    from srmyade.config import materials_profile_label

    fake = BoxDST()
    cfg = _cfg(quick_verify_box_diameter_mm=90.0)
    s = calibrate_soil(cfg, tmp_path, quick=True, runner=fake)
    assert s["converged"]
    ver = s["verification"]
    # the verification is the best set's DSTs on the 90 mm box, same seeds and stresses
    on_wide = [c for c in fake.calls if c[3] == 90.0]
    assert len(on_wide) == 3 and {c[2] for c in on_wide} == {100.0, 300.0, 500.0}
    assert {(c[0], c[1]) for c in on_wide} == {(s["achieved"]["friction"], s["achieved"]["rolling"])}
    assert ver["box_diameter_mm"] == 90.0 and ver["width_ratio"] == pytest.approx(1.5)
    assert ver["height_mm"] == pytest.approx(90.0 * 0.714)
    # exact peaks of a line: the fit returns the synthetic c + 1 kPa and phi - 2 deg
    assert ver["cohesion_kpa"] == pytest.approx(s["achieved"]["cohesion_kpa"] + 1.0, abs=1e-2)
    assert ver["friction_deg"] == pytest.approx(s["achieved"]["friction_deg"] - 2.0, abs=1e-2)
    assert ver["within_tolerance"] == {"cohesion": True, "friction": False} and not s["verified"]
    doc = yaml.safe_load((tmp_path / "soil_calibration.yaml").read_text())
    assert doc["verification"]["within_tolerance"] == {"cohesion": True, "friction": False}
    assert doc["calibration"]["dst_runs"] == 12  # the calibration box's DSTs only
    assert (tmp_path / "verification.png").stat().st_size > 10_000
    assert [p.name for p in sorted((tmp_path / "samples").iterdir())] == ["d60mm_s1", "d90mm_s1"]
    # the miss is in the label of every run that uses the file
    lab = load_config("paper", overrides={"soil": {"radius_mm": [2.4, 2.5]},
                                          "materials": {"calibration_soil":
                                                        str(tmp_path / "soil_calibration.yaml")}})
    assert "[verification on a 90 mm box: friction outside tolerance]" in \
        materials_profile_label(lab.materials)
    # resumed: nothing runs again
    again = BoxDST()
    s2 = calibrate_soil(cfg, tmp_path, quick=True, runner=again)
    assert again.calls == [] and s2["verification"]["friction_deg"] == pytest.approx(ver["friction_deg"])


def test_an_unverified_soil_calibration_says_so_and_the_cli_exits_1_on_a_miss(tmp_path, monkeypatch,
                                                                             capsys):
    from srmyade.config import materials_profile_label
    from srmyade.errors import InputError

    calibrate_soil(_cfg(), tmp_path / "a", quick=True, runner=FakeDST())
    lab = load_config("paper", overrides={"soil": {"radius_mm": [2.4, 2.5]},
                                          "materials": {"calibration_soil":
                                                        str(tmp_path / "a" / "soil_calibration.yaml")}})
    assert "[not verified on a wider box]" in materials_profile_label(lab.materials)
    # a verification box not wider than the calibration box is refused before any DST
    with pytest.raises(InputError, match=r"must be wider than the calibration box \(60 mm\).*90.0 mm"):
        calibrate_soil(_cfg(quick_verify_box_diameter_mm=60.0), tmp_path / "b", quick=True,
                       runner=FakeDST())
    assert not (tmp_path / "b" / "evaluations.csv").exists()
    # a box under 1.5x runs, with a warning
    msgs: list[str] = []
    s = calibrate_soil(_cfg(quick_verify_box_diameter_mm=70.0), tmp_path / "c", quick=True,
                       runner=FakeDST(), log=msgs.append)
    assert s["verification"]["width_ratio"] == pytest.approx(70 / 60, abs=1e-3)
    assert any(m.startswith("warning: the verification box (70 mm) is only 1.17x") for m in msgs)
    assert s["verified"]  # FakeDST's strength does not depend on the box
    # verify_seeds: the verification's own samples (the calibration keeps its one)
    cfg2 = _cfg(quick_verify_box_diameter_mm=90.0, seeds=[1, 2], quick_box_diameter_mm=60.0)
    cfg2.calibrate_soil.verify_seeds = [3]
    from srmyade.calibrate.soil import calibration_plan
    from srmyade.calibrate.soil_verify import verification_plan
    full = calibration_plan(cfg2)
    assert verification_plan(cfg2, full, 330.0)["seeds"] == [3] and full["seeds"] == [1, 2]
    assert verification_plan(cfg2, calibration_plan(cfg2, quick=True), 90.0)["seeds"] == [1]
    # the CLI: a set that misses on the wide box ends with exit code 1 and says what to do
    monkeypatch.setattr(cal, "run_soil_dst", BoxDST())
    assert _cli(tmp_path, 5, "--out", str(tmp_path / "d"), "--quick", "--verify-diameter-mm", "90") == 1
    out = capsys.readouterr()
    assert "verification on the 90 mm box (1.50x, 3 DSTs)" in out.out
    assert "friction outside tolerance" in out.out
    assert "does not verify on the 90 mm box" in out.err
    # --no-verify drops the preset's verification box
    assert (tmp_path / "d" / "verification.png").is_file()
    assert _cli(tmp_path, 5, "--out", str(tmp_path / "d"), "--quick", "--no-verify") == 0
    assert "verification" not in capsys.readouterr().out
    assert not (tmp_path / "d" / "verification.png").exists()  # the earlier run's is removed
