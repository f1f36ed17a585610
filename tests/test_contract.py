"""The run-directory contract (yade_scripts/srm_contract.py): one definition on both sides of the
YADE boundary, strict spec keys, variant selection, time step, peak, progress protocol."""
from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest

from srmyade.config import VARIANTS, load_config
from srmyade.pack import sample_io
from srmyade.run import yade_runner
from srmyade.run.export import export_dst, export_ucs
from srmyade.run.synthetic import make_test_sample
from srmyade.yade_scripts import srm_contract as contract

SCRIPTS = Path(__file__).resolve().parents[1] / "yade_scripts"


@pytest.fixture
def sample_dir(tmp_path):
    make_test_sample(tmp_path / "sample", diameter=0.05, height=0.03,
                     blocks=[((0.0, 0.0, 0.015), 0.008)], block_ball_radius=0.002, fracture=True)
    return tmp_path / "sample"


def test_both_sides_use_one_definition():
    assert VARIANTS is contract.VARIANTS
    assert sample_io.REQUIRED_ARRAYS is contract.REQUIRED_ARRAYS
    assert sample_io.FORMAT_VERSION == contract.FORMAT_VERSION
    assert yade_runner.DIVERGED_EXIT_CODE == contract.EXIT_DIVERGED == 3


def test_contract_imports_only_stdlib_and_numpy():
    tree = ast.parse((SCRIPTS / "srm_contract.py").read_text())
    names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert names <= {"__future__", "math", "numpy", "hashlib", "json"}  # hashlib, json: balance_digest


def test_yade_scripts_read_no_defaults():
    """No `.get(key, default)` on the spec in the YADE scripts: every key is read strictly."""
    for name in ("run_dst.py", "run_ucs.py", "balance.py", "srm_common.py"):
        tree = ast.parse((SCRIPTS / name).read_text())
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "get" and isinstance(node.func.value, (ast.Name, ast.Subscript))):
                base = node.func.value
                root = base.id if isinstance(base, ast.Name) else ast.unparse(base)
                assert not root.startswith(("spec", "num", "out", "mats", "m[", "w", "sb")), \
                    f"{name}:{node.lineno}: {ast.unparse(node)}"


def test_exported_specs_pass_the_schema_and_copy_the_contract(sample_dir, tmp_path):
    cfg = load_config("demo")
    for variant in contract.VARIANTS:
        run = export_dst(sample_dir, tmp_path / variant, variant=variant, normal_stress_kpa=100, cfg=cfg)
        spec = json.loads((run / "spec.json").read_text())
        assert contract.check_spec(spec) is spec
        assert spec["spec_version"] == contract.SPEC_VERSION
        assert (run / "srm_contract.py").read_bytes() == (SCRIPTS / "srm_contract.py").read_bytes()
    ucs = export_ucs(sample_dir, tmp_path / "ucs", cfg=cfg)
    contract.check_spec(json.loads((ucs / "spec.json").read_text()))


def test_missing_and_unknown_keys_are_named(sample_dir, tmp_path):
    run = export_dst(sample_dir, tmp_path / "r", variant="fractured", normal_stress_kpa=100,
                     cfg=load_config("demo"))
    spec = json.loads((run / "spec.json").read_text())
    bad = json.loads(json.dumps(spec))
    del bad["numerics"]["servo_gain"]
    with pytest.raises(contract.SpecError, match=r"numerics: missing servo_gain"):
        contract.check_spec(bad)
    bad = json.loads(json.dumps(spec))
    bad["numerics"]["servo_gian"] = 0.5
    with pytest.raises(contract.SpecError, match=r"unknown servo_gian"):
        contract.check_spec(bad)
    bad = json.loads(json.dumps(spec))
    bad["materials"]["block"].pop("normal_cohesion")
    with pytest.raises(contract.SpecError, match=r"materials.block: missing normal_cohesion"):
        contract.check_spec(bad)
    with pytest.raises(contract.SpecError, match="spec_version"):
        contract.check_spec(dict(spec, spec_version=1))
    with pytest.raises(contract.SpecError, match="variant"):
        contract.check_spec(dict(spec, variant="glass"))
    with pytest.raises(contract.SpecError, match="must be > 0"):
        contract.check_spec(dict(spec, normal_stress_pa=0.0))
    # the optional bond-strength classes: every row's keys
    row = {k: 1.0 for k in contract.BOND_CLASS_KEYS}
    good = json.loads(json.dumps(spec))
    good["materials"]["block_bond_classes"] = [row]
    assert contract.check_spec(good) is good
    good["materials"]["block_bond_classes"] = [dict(row, source=None, extra=1)]
    with pytest.raises(contract.SpecError, match=r"materials.block_bond_classes\[0\]: unknown extra"):
        contract.check_spec(good)
    good["materials"]["block_bond_classes"] = row
    with pytest.raises(contract.SpecError, match="block_bond_classes must be a list"):
        contract.check_spec(good)


def test_a_balance_spec_has_no_materials_section():
    spec = {k: 1 for k in contract.BALANCE_SPEC}
    spec.update(test="balance", spec_version=contract.SPEC_VERSION)
    assert contract.check_spec(spec) is spec


def _arrays():
    # 2 soil balls, block 0 (3 balls, one in a void), block 1 (2 balls)
    own = np.array([-1, -1, 0, 0, 0, 1, 1])
    pos = np.arange(21, dtype=float).reshape(7, 3) * 1e-3
    rad = np.array([5, 5, 1, 2, 3, 1, 1], float) * 1e-3
    bonds = np.array([[2, 3], [3, 2], [5, 6], [3, 5], [0, 1]])
    bonds_intact = np.array([[2, 3], [3, 4], [5, 6]])
    return {"ball_pos": pos, "ball_radius": rad, "ball_owner": own, "bonds": bonds[[0, 1, 2, 3, 4]],
            "bonds_intact": bonds_intact, "ball_in_void": np.array([0, 0, 0, 0, 1, 0, 0], bool),
            "box_diameter": 0.1, "box_height": 0.05, "box_split_z": 0.025, "box_floor_z": 0.0}


def test_select_variant_keeps_and_reindexes():
    a = _arrays()
    soil = contract.select_variant(a, "soil")
    assert soil["index"].tolist() == [0, 1] and len(soil["bonds"]) == 0
    frac = contract.select_variant(a, "fractured")
    assert frac["index"].tolist() == [0, 1, 2, 3, 5, 6]
    # duplicate (2,3)/(3,2) merged; (3,5) across blocks and (0,1) soil dropped
    assert frac["bonds"].tolist() == [[2, 3], [4, 5]] and frac["dropped_bonds"] == 2
    intact = contract.select_variant(a, "intact")
    assert intact["bonds"].tolist() == [[2, 3], [3, 4], [5, 6]] and len(intact["index"]) == 7
    unb = contract.select_variant(a, "unbreakable")
    assert len(unb["bonds"]) == 0 and unb["index"].tolist() == [0, 1, 2, 3, 5, 6]
    assert frac["box_split_z"] == 0.025


def test_select_variant_rejects_bad_samples():
    a = _arrays()
    with pytest.raises(contract.SpecError, match="lacks arrays box_height"):
        contract.select_variant({k: v for k, v in a.items() if k != "box_height"}, "soil")
    bad = dict(a, bonds=np.array([[2, 4]]))  # ball 4 is in a void
    with pytest.raises(contract.SpecError, match="reference balls that the variant drops"):
        contract.select_variant(bad, "fractured")
    with pytest.raises(contract.SpecError, match="outside 0..6"):
        contract.select_variant(dict(a, bonds=np.array([[2, 9]])), "fractured")
    with pytest.raises(contract.SpecError, match="unknown variant"):
        contract.select_variant(a, "glass")


def test_critical_timestep_by_hand():
    mats = {"soil": {"young": 1e7, "density": 1850.0}, "block": {"young": 1e8, "density": 2500.0},
            "clump": {"young": 4e8, "density": 2500.0}, "soil_block": {"young": 2e8, "density": 0.0}}
    rad = np.array([0.004, 0.005, 0.001, 0.002])
    own = np.array([-1, -1, 0, 0])
    # block balls meet the soil-block modulus 2e8 (> 1e8): 0.001 sqrt(2500 / 2e8)
    assert contract.critical_timestep(rad, own, mats, "fractured") == pytest.approx(0.001 * math.sqrt(2500 / 2e8))
    # unbreakable: the clump material (4e8)
    assert contract.critical_timestep(rad, own, mats, "unbreakable") == pytest.approx(0.001 * math.sqrt(2500 / 4e8))
    # soil only: no soil-block pair
    assert contract.critical_timestep(rad[:2], own[:2], mats, "soil") == pytest.approx(0.004 * math.sqrt(1850 / 1e7))
    # a block alone (UCS): its own modulus
    assert contract.critical_timestep(rad[2:], own[2:], mats, "intact") == pytest.approx(0.001 * math.sqrt(2500 / 1e8))


def test_peak_of_marks_a_curve_still_rising():
    d = np.linspace(0, 15, 61)
    rising = 100 * (1 - np.exp(-d / 5))
    p = contract.peak_of(d, rising)
    assert p["at_end"] and p["index"] == 60 and p["shear_stress_kpa"] == pytest.approx(rising[-1])
    peaked = 100 * (d / 6) * np.exp(1 - d / 6)  # maximum 100 at 6 mm
    p = contract.peak_of(d, peaked)
    assert not p["at_end"] and p["shear_disp_mm"] == pytest.approx(6.0)
    assert p["shear_stress_kpa"] == pytest.approx(100.0)
    # a maximum inside the last 5 % (14.25..15 mm) is an end value; just before it is a peak
    flat = np.minimum(d, 14.5)
    assert contract.peak_of(d, flat)["at_end"]
    early = np.minimum(d, 14.0)
    assert not contract.peak_of(d, early)["at_end"]
    # against the target: a run stopped at 10 of 15 mm whose maximum is its last record
    assert not contract.peak_of(d[:41], rising[:41], target_mm=15.0)["at_end"]
    nan = contract.peak_of(d, np.full_like(d, np.nan))
    assert nan["index"] == -1 and not nan["at_end"]


def test_progress_lines_round_trip():
    line = contract.format_progress(0.4567, "shear 6.85/15.00 mm tau 45.2 kPa")
    assert line == "SRMYADE_PROGRESS 0.4567 shear 6.85/15.00 mm tau 45.2 kPa"
    assert contract.parse_progress(line + "\n") == (0.4567, "shear 6.85/15.00 mm tau 45.2 kPa")
    assert contract.parse_progress(contract.format_progress(7.0, "x")) == (1.0, "x")
    assert contract.parse_progress("SRMYADE_PROGRESS nan x") is None
    assert contract.parse_progress("Running script run_dst.py") is None
    assert contract.parse_progress("SRMYADE_PROGRESS 0.5") == (0.5, "")
