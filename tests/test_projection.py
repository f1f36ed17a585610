"""The paper-scale projection (issue 18 item 5): its ball counts, boundary layers and step model."""
from __future__ import annotations

import math

import numpy as np
import pytest
from test_pack_assembly import _sphere_set

from srmyade.config import load_config
from srmyade.pack import build_block_models
from srmyade.run.estimate import consolidation_time_per_height, paper_scale_estimate
from srmyade.run.projection import (
    PAPER_BOX,
    class_ball_counts,
    face_layer_balls,
    mpi_step_time,
    project_dst,
    subset_generated,
)


def _two_class_set():
    gs = _sphere_set(np.array([12.0, 16.0, 30.0, 34.0, 14.0, 32.0]), n_frac_block=3)
    gs.block_class[:] = [0, 0, 1, 1, 0, 1]
    return gs


def test_subset_keeps_the_blocks_and_their_fractures():
    gs = _two_class_set()  # fractures on the three largest blocks: 34, 32, 30 mm (indices 3, 5, 2)
    sub = subset_generated(gs, [2, 4, 5])
    assert list(sub.block_D_mm) == [30.0, 14.0, 32.0]
    assert sub.n_blocks == 3 and sub.n_fractures == 2
    # each kept fracture points at its own block in the new numbering
    old = {int(b): gs.frac_half_extents[i] for i, b in enumerate(gs.frac_block)}
    for i, b in enumerate(sub.frac_block):
        orig = [2, 4, 5][int(b)]
        assert np.allclose(sub.frac_half_extents[i], old[orig])


def test_class_counts_are_the_filled_blocks_and_scale_as_the_cube_of_the_resolution():
    gs = _two_class_set()
    bb = load_config("demo", overrides={"block_balls": {"rmax_over_D": 0.1, "jobs": 1}}).block_balls
    rows = class_ball_counts(gs, bb, per_class=3, seed=5)
    for r in rows:  # every block sampled: the counts are exactly the filled models' (fractured)
        ks = np.flatnonzero(gs.block_class == r["class"])
        assert r["n_blocks"] == r["n_sampled"] == 3
        assert r["D_min_mm"] == pytest.approx(gs.block_D_mm[ks].min())
        assert r["r_min_mm"] == pytest.approx(bb.rmin_over_rmax * 0.1 * r["D_min_mm"])
        models = build_block_models(subset_generated(gs, ks), bb, seed=5, jobs=1).models
        assert r["balls"] == sum(m.n - int(m.in_void.sum()) for m in models)
        assert r["bonds"] == pytest.approx(sum(len(m.bonds) for m in models))
    # halving r_max multiplies the balls of a block by about 2^3 (volume / r^3 at a fixed
    # solid fraction; the wall layer makes it a little more): two 12 mm spheres, no fractures
    small = subset_generated(_sphere_set(np.array([12.0, 12.5])), [0, 1])
    n = [class_ball_counts(small, load_config("demo", overrides={"block_balls": {
        "rmax_over_D": res, "jobs": 1}}).block_balls, per_class=2, seed=5)[0]["balls"]
        for res in (0.1, 0.05)]
    assert 6.0 < n[1] / n[0] < 12.0


def test_class_counts_follow_a_resolution_policy():
    gs = _two_class_set()
    bb = load_config("demo", overrides={"block_balls": {
        "rmax_over_D": 0.1, "jobs": 1,
        "resolution_by_size": [{"d_max_mm": 20.0, "rmax_over_D": 0.2}]}}).block_balls
    rows = {r["class"]: r for r in class_ball_counts(gs, bb, per_class=2, seed=1)}
    assert rows[0]["rmax_over_D"] == 0.2 and rows[1]["rmax_over_D"] == 0.1
    assert rows[0]["n_sampled"] == 2 and rows[0]["n_blocks"] == 3
    assert rows[0]["balls"] == pytest.approx(rows[0]["balls_per_block"] * 3)
    assert rows[0]["r_min_mm"] == pytest.approx(bb.rmin_over_rmax * 0.2 * 12.0)
    # the 12-16 mm blocks at D/5 have fewer balls per block than the 30-34 mm ones at D/10
    assert rows[0]["balls_per_block"] < rows[1]["balls_per_block"] / 4


def test_face_layer_is_the_ball_count_of_a_uniform_cloud_within_one_diameter_of_the_face():
    rng = np.random.default_rng(0)
    n = 2_000_000  # Poisson scatter of the count: 0.3 %
    R, H, d = PAPER_BOX["diameter_m"] / 2, PAPER_BOX["height_m"], PAPER_BOX["soil_d_max_m"]
    r = R * np.sqrt(rng.random(n))
    a = 2 * np.pi * rng.random(n)
    x = r * np.cos(a)
    # the layer of the face x = 0 through the axis, one diameter either side
    counted = np.count_nonzero(np.abs(x) < d)
    expected = face_layer_balls(n)
    # the model takes the full chord (the layer is thin against the box): exact to O((d/R)^2);
    # 1 % is 3 standard deviations of the count
    assert counted == pytest.approx(expected, rel=0.01)
    assert math.isclose(expected, n * 2 * d * 2 * R * H / (math.pi * R ** 2 * H))


def test_mpi_step_model():
    n, c = 1e6, 1e-6
    assert mpi_step_time(n, c, 0) == pytest.approx(1.0)
    assert mpi_step_time(n, c, 1, sync_s=2e-3) == pytest.approx(1.0 + 2e-3)  # one slab: no faces
    ex = 1e-6 * 2 * face_layer_balls(n)
    assert mpi_step_time(n, c, 4, sync_s=0.0) == pytest.approx(0.25 + ex)
    # many workers: the step cost tends to the fixed cost plus one slab's exchange
    assert mpi_step_time(n, c, 10 ** 7, sync_s=1e-3) == pytest.approx(1e-3 + ex, rel=1e-3)


def test_project_dst_density_scaling_divides_the_steps():
    # the projection's default sample is the paper preset's: compacted, consolidated to 100 kPa
    base = paper_scale_estimate(n_balls=1_000_000, block_r_min=2e-4, inertial_number=1e-3,
                                consolidation_s_per_m=consolidation_time_per_height("compacted", 100.0))
    p1 = project_dst(1e6, 2e-4, s_per_ball_step=1e-6)
    p2 = project_dst(1e6, 2e-4, s_per_ball_step=1e-6, density_scaling_factor=2.0)
    assert p1["steps"] == base["steps"] and p1["timestep_s"] == pytest.approx(base["timestep_s"])
    assert p2["steps"] == pytest.approx(p1["steps"] / 2)
    assert p2["timestep_s"] == pytest.approx(2 * p1["timestep_s"])
    assert p1["wall_time_s"] == pytest.approx(p1["steps"] * 1.0)
    # a coarser smallest ball: dt grows with r_min, the steps fall as 1 / r_min
    p3 = project_dst(1e6, 4e-4, s_per_ball_step=1e-6)
    assert p3["steps"] == pytest.approx(p1["steps"] / 2, rel=1e-4)


def test_consolidation_counts_the_simulated_time_of_the_samples_protocol():
    """steps = shear / (v dt) + (s per m) x 0.4 m / dt: a compacted sample's consolidation is the
    measured one (linear in the stress between 100 and 500 kPa), a loose one's 0.6 s/m."""
    loose = consolidation_time_per_height(None, 100.0)
    assert loose == 0.6 and consolidation_time_per_height("relaxed", 500.0) == 0.6
    assert consolidation_time_per_height("paper", 300.0) == 0.6
    lo, hi = consolidation_time_per_height("compacted", 100.0), consolidation_time_per_height("compacted", 500.0)
    assert (lo, hi) == (0.049, 0.129) and hi < loose  # docs/benchmarks.md, the 280 mm compacted sample
    assert consolidation_time_per_height("compacted", 300.0) == pytest.approx((lo + hi) / 2)
    assert consolidation_time_per_height("compacted", 20.0) == lo  # constant outside the measured range
    assert consolidation_time_per_height("compacted", 900.0) == hi
    a = paper_scale_estimate(n_balls=10 ** 6, block_r_min=2e-4, consolidation_s_per_m=0.6)
    b = paper_scale_estimate(n_balls=10 ** 6, block_r_min=2e-4, consolidation_s_per_m=0.1)
    assert a["steps"] - b["steps"] == pytest.approx(0.5 * 0.4 / a["timestep_s"], abs=1)
    p_c = project_dst(1e6, 2e-4, normal_stress_kpa=500.0)
    p_l = project_dst(1e6, 2e-4, normal_stress_kpa=500.0, soil_protocol=None)
    assert p_l["steps"] - p_c["steps"] == pytest.approx((loose - hi) * 0.4 / p_c["timestep_s"], abs=1)
    assert p_c["consolidation_s_per_m"] == hi and p_l["consolidation_s_per_m"] == loose
    for bad in (0.0, float("nan")):
        with pytest.raises(ValueError, match="consolidation_s_per_m"):
            paper_scale_estimate(consolidation_s_per_m=bad)
    with pytest.raises(ValueError, match="normal_stress_kpa"):
        project_dst(1e6, 2e-4, normal_stress_kpa=-100.0)


def test_bad_projection_inputs_are_named():
    from srmyade.run.projection import project_dst

    with pytest.raises(ValueError, match="density_scaling_factor"):
        project_dst(1e6, 2e-4, density_scaling_factor=0.0)
    with pytest.raises(ValueError, match="block_r_min_m"):
        project_dst(1e6, 0.0)
