"""A compacted sample's blocks pressed into the exact cylinder are pushed back rigidly
(srmyade.pack.build._push_blocks_off_walls): overlaps within half the tolerance afterwards, every
ball, the block pose and its fractures moved by the same translation, untouched blocks unmoved."""
from __future__ import annotations

import numpy as np
import pytest

from srmyade.pack.build import _push_blocks_off_walls
from srmyade.pack.relax import overlap_stats


def test_blocks_pressed_into_the_side_wall_and_floor_are_moved_back_rigidly():
    R, H, tol = 0.06, 0.08, 0.02
    r = 1e-3
    # block 0: three balls against the side wall at +x, the outermost 3 % of r beyond the circle;
    # block 1: two balls on the floor, one 5 % of r below it; block 2: free; one soil ball
    pos = np.array([[R - r + 0.03 * r, 0, 0.04], [R - 3 * r, 0, 0.04], [R - r, 1.5 * r, 0.04],
                    [0, 0, r - 0.05 * r], [0.002, 0, r], [0, 0.02, 0.04], [-0.03, 0, 0.04]])
    rad = np.full(len(pos), r)
    own = np.array([0, 0, 0, 1, 1, 2, -1])
    arrays = {"ball_pos": pos.copy(), "ball_radius": rad, "ball_owner": own, "box_diameter": 2 * R,
              "box_height": H, "box_floor_z": 0.0, "block_pos": np.array([[R - 2 * r, 0, 0.04], [0.001, 0, r],
                                                                          [0, 0.02, 0.04]]),
              "frac_block": np.array([0, 2]), "frac_center_world": np.array([[R - 2 * r, 0, 0.04], [0, 0.02, 0.04]])}
    before = overlap_stats(pos, rad, own, diameter=2 * R, height=H)["block_wall"]["max"]
    assert before > tol
    assert _push_blocks_off_walls(arrays, tol) == 2
    after = overlap_stats(arrays["ball_pos"], rad, own, diameter=2 * R, height=H)["block_wall"]
    assert after["max"] <= 0.5 * tol + 1e-9
    d = arrays["ball_pos"] - pos
    for k in (0, 1):  # rigid: one translation per block, the pose and fractures with it
        sel = own == k
        assert np.allclose(d[sel], d[sel][0], atol=1e-15)
        assert np.allclose(arrays["block_pos"][k] - [[R - 2 * r, 0, 0.04], [0.001, 0, r]][k], d[sel][0])
    assert np.allclose(arrays["frac_center_world"][0] - [R - 2 * r, 0, 0.04], d[own == 0][0])
    assert d[own == 0][0][0] < 0 and d[own == 1][0][2] > 0  # inward, upward
    assert np.all(d[own == 2] == 0) and np.all(d[own < 0] == 0)
    assert np.allclose(arrays["frac_center_world"][1], [0, 0.02, 0.04])


def test_a_full_size_compaction_with_blocks_pressed_together_is_refused_with_the_next_target():
    from srmyade.config import load_config
    from srmyade.pack.build import CompactionJammed, CompactionOverlapping, _after_compaction

    R, H, r = 0.06, 0.08, 1e-3
    # two blocks whose balls press into each other by 3 % of r (the D/20 demo's 2.9 % under the
    # stiffness step at a target 0.001 above its jam), one free soil ball; nothing at a wall
    pos = np.array([[0.0, 0, 0.04], [2 * r - 0.03 * r, 0, 0.04], [0.0, 0.02, 0.04]])
    own = np.array([0, 1, -1])
    arrays = {"ball_pos": pos, "ball_radius": np.full(3, r), "ball_owner": own, "box_diameter": 2 * R,
              "box_height": H, "box_floor_z": 0.0, "block_pos": pos[:2].copy(), "frac_block": np.zeros(0, int),
              "frac_center_world": np.zeros((0, 3)), "ball_in_void": np.zeros(3, bool)}
    cfg = load_config("demo")
    cfg.soil.target_porosity = 0.470
    summary = {"jammed": False, "status": "max_iter", "alpha_reached": 1.0}
    balanced = dict(arrays, ball_pos=pos.copy(), ball_radius=np.full(3, r))
    try:
        _after_compaction(arrays, balanced, summary, cfg, seed=1)
    except CompactionOverlapping as e:
        assert isinstance(e, CompactionJammed)  # the build's jam handling (record, advice) applies
        assert "block_block 3.00 %" in str(e) and "too close to what the compaction reaches" in str(e)
        v_box = np.pi * R ** 2 * H
        assert e.lowest == pytest.approx(1 - 3 * 4 / 3 * np.pi * r ** 3 / v_box, rel=1e-12)
    else:
        raise AssertionError("a sample with blocks pressed 3 % into each other was accepted")
    # within the tolerance: accepted as it is
    ok = dict(arrays, ball_pos=np.array([[0.0, 0, 0.04], [2 * r - 0.01 * r, 0, 0.04], [0.0, 0.02, 0.04]]))
    out = _after_compaction(ok, dict(ok), dict(summary, status="converged"), cfg, seed=1)
    assert np.allclose(out["ball_pos"], ok["ball_pos"])
