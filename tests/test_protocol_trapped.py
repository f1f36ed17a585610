"""``compacted`` and ``relaxed``: soil balls caged against the fixed blocks are taken out, counted
and the porosity recomputed; more than ``TRAPPED_MAX_FRACTION`` of them is not hidden."""
from __future__ import annotations

import numpy as np
import pytest

import srmyade.pack.protocol as protocol
import srmyade.pack.threshold as threshold
from srmyade.errors import InputError
from srmyade.pack.relax import TRAPPED_MAX_FRACTION, RelaxResult, caged_balls, caged_limit, may_take_out, soil_overlaps

R_SOIL = 0.005
BOX_D, BOX_H = 0.2, 0.1


def test_soil_overlaps_are_the_deepest_contact_of_each_ball():
    soil = np.array([[0.0, 0.0, 0.05], [0.012, 0.0, 0.05], [0.05, 0.05, 0.05], [0.0, 0.0, 0.003]])
    r = np.full(4, R_SOIL)
    block = np.array([[0.0085, 0.0, 0.05]])  # 1.5 mm from ball 0's surface into it ...
    rb = np.array([0.002])
    ov = soil_overlaps(soil, r, block, rb, diameter=BOX_D, height=BOX_H)
    # ball 0: block ball overlap 5 + 2 - 8.5 = -1.5 mm (clear) ... soil pair 0-1: 10 - 12 = -2 mm
    # ball 1: block ball at 3.5 mm: overlap 5 + 2 - 3.5 = 3.5 mm over the smaller radius 2 mm
    assert ov[1] == pytest.approx(3.5 / 2.0)
    # ball 3 sits 2 mm into the floor: 2 mm over its radius
    assert ov[3] == pytest.approx(2.0 / 5.0)
    # ball 2 is clear of everything: its value is its clearance from the nearest wall (< 0)
    assert ov[2] < 0 and ov[0] < 0
    # against the block balls alone: ball 1's 3.5 mm; balls 0 (1.5 mm clear of the block ball),
    # 2 and 3 touch no block ball: -1 (ball 3's floor overlap does not count)
    ovb = soil_overlaps(soil, r, block, rb, diameter=BOX_D, height=BOX_H, blocks_only=True)
    assert ovb[1] == pytest.approx(3.5 / 2.0)
    assert list(ovb[[0, 2, 3]]) == [-1.0, -1.0, -1.0]


def _scene():
    """216 soil balls on a 12 mm grid (clear of each other, the walls and the one block ball)."""
    g = np.arange(-30.0, 31.0, 12.0) * 1e-3
    x, y, z = np.meshgrid(g, g, g + 0.05, indexing="ij")
    pos = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    return pos, np.full(len(pos), R_SOIL), np.array([[0.0, 0.0, 0.05]]), np.array([0.004])


def _fake_relax(results):
    """relax_soil that returns the prepared results in turn (positions: its input, moved so that
    ball ``trapped`` overlaps the block ball on the first call)."""
    calls = []

    def fake(pos, r, block_pos, block_r, **kw):
        k = len(calls)
        calls.append(len(pos))
        x = pos.copy()
        converged, trapped = results[k]
        for i in trapped:
            x[i] = block_pos[0] + np.array([0.0, 0.0, 0.5 * (r[i] + block_r[0])])
        return RelaxResult(x, 0.0 if converged else 0.5, converged, 10, "converged" if converged
                           else "stalled")
    return fake, calls


def test_trapped_balls_are_removed_and_the_porosity_follows(monkeypatch):
    pos, r, bpos, brad = _scene()
    O = np.linspace(0.0, 0.5, len(r))
    v_box = np.pi / 4 * BOX_D ** 2 * BOX_H
    v_blocks = 4.0 / 3.0 * np.pi * brad[0] ** 3
    target = 1.0 - (v_blocks + 149.5 * 4.0 / 3.0 * np.pi * R_SOIL ** 3) / v_box  # 150 kept
    fake, calls = _fake_relax([(False, [7]), (True, [])])
    monkeypatch.setattr(protocol, "relax_soil", fake)
    ch = protocol.protocol_soil("compacted", O, pos, r, bpos, brad, np.zeros(1, int), block_centres=bpos,
                                block_volume_balls=v_blocks, box_volume=v_box,
                                target_porosity=target, diameter=BOX_D, height=BOX_H, tol=0.02,
                                max_iter=100, start_scale=0.85, seed=1)
    assert calls == [150, 149]  # relaxed again without the one trapped ball
    assert ch.trapped_removed == 1 and ch.keep.sum() == 149 and len(ch.pos) == 149
    kept_before = np.arange(150)  # O increases with the index
    assert not ch.keep[kept_before[7]] and ch.keep[np.delete(kept_before, 7)].all()
    v_soil = 149 * 4.0 / 3.0 * np.pi * R_SOIL ** 3
    assert ch.porosity == pytest.approx(1.0 - (v_blocks + v_soil) / v_box)
    assert ch.porosity > target
    assert ch.runs[-1]["trapped_removed"] == 1 and ch.runs[-1]["converged"]
    assert np.allclose(ch.radius, 0.85 * R_SOIL) and np.allclose(ch.radius_final, R_SOIL)


def test_more_trapped_balls_than_the_limit_are_not_removed(monkeypatch):
    pos, r, bpos, brad = _scene()
    O = np.linspace(0.0, 0.5, len(r))
    v_box = np.pi / 4 * BOX_D ** 2 * BOX_H
    target = 1.0 - 149.5 * 4.0 / 3.0 * np.pi * R_SOIL ** 3 / v_box
    many = list(range(0, 150, 50))  # 3 of 150 balls: 2 % > TRAPPED_MAX_FRACTION
    assert len(many) > TRAPPED_MAX_FRACTION * 150
    fake, calls = _fake_relax([(False, many)] * 10)
    monkeypatch.setattr(protocol, "relax_soil", fake)
    with pytest.raises(InputError, match="does not fit between the blocks"):
        protocol.protocol_soil("compacted", O, pos, r, bpos, brad, np.zeros(1, int), block_centres=bpos,
                               block_volume_balls=0.0, box_volume=v_box, target_porosity=target,
                               diameter=BOX_D, height=BOX_H, tol=0.02, max_iter=100,
                               start_scale=0.85, seed=1)
    assert calls == [150] * 5  # every start scale 0.85 ... 0.45 tried with all balls


def test_the_limit_holds_over_all_start_scales(monkeypatch):
    """One ball removed at 0.85 (the limit for 150 balls is 1.5); a second one caged at 0.75 is
    not removed: the start shrinks instead, and the build reports one ball."""
    pos, r, bpos, brad = _scene()
    O = np.linspace(0.0, 0.5, len(r))
    v_box = np.pi / 4 * BOX_D ** 2 * BOX_H
    target = 1.0 - 149.5 * 4.0 / 3.0 * np.pi * R_SOIL ** 3 / v_box
    # 0.85: stalls with ball 7 caged, relaxed again without it and stalls (ball 8);
    # 0.75: stalls with ball 8 caged (not removed); 0.65: converges
    fake, calls = _fake_relax([(False, [7]), (False, [8]), (False, [8]), (True, [])])
    monkeypatch.setattr(protocol, "relax_soil", fake)
    ch = protocol.protocol_soil("compacted", O, pos, r, bpos, brad, np.zeros(1, int), block_centres=bpos,
                                block_volume_balls=0.0, box_volume=v_box, target_porosity=target,
                                diameter=BOX_D, height=BOX_H, tol=0.02, max_iter=100,
                                start_scale=0.85, seed=1)
    assert calls == [150, 149, 149, 149]
    assert ch.trapped_removed == 1 and ch.keep.sum() == 149
    assert ch.start_scale == pytest.approx(0.65)


def test_caged_balls_counts_block_contacts_only_and_the_limit():
    pos, r, bpos, brad = _scene()
    x = pos.copy()
    x[3] = bpos[0] + [0.0, 0.0, 0.5 * (R_SOIL + brad[0])]  # 4.5 mm into the block ball: caged
    x[4] = x[5] + [0.0, 0.0, R_SOIL]  # half into another soil ball: not caged by a block
    res = RelaxResult(x, 0.5, False, 10, "stalled")
    kw = dict(diameter=BOX_D, height=BOX_H, tol=0.02)
    assert np.flatnonzero(caged_balls(res, r, bpos, brad, **kw)).tolist() == [3]
    x[10] = bpos[0] - [0.0, 0.0, 0.5 * (R_SOIL + brad[0])]
    assert np.flatnonzero(caged_balls(res, r, bpos, brad, **kw)).tolist() == [3, 10]
    assert not caged_balls(RelaxResult(pos, 0.0, False, 1, "stalled"), r, bpos, brad, **kw).any()
    assert caged_limit(50) == 1.0 and caged_limit(150) == pytest.approx(1.5)
    assert may_take_out(2, 200) and may_take_out(1, 50)
    assert not may_take_out(2, 150)  # more than the limit: not hidden
    assert not may_take_out(1, 150, already=1)  # the limit counts what was taken out before
    assert not may_take_out(0, 500)  # nothing caged: nothing to take out


def _relaxed(monkeypatch, fake, target):
    pos, r, bpos, brad = _scene()
    monkeypatch.setattr(threshold, "relax_soil", fake)
    O = np.linspace(0.0, 0.5, len(r))
    v_box = np.pi / 4 * BOX_D ** 2 * BOX_H
    return threshold.relaxed_threshold(O, pos, r, bpos, brad, np.zeros(1, int),
                                       block_volume_balls=0.0, box_volume=v_box,
                                       target_porosity=target, diameter=BOX_D, height=BOX_H,
                                       block_centres=bpos, tol=0.02, max_iter=100, seed=1)


def test_relaxed_takes_out_a_caged_ball_and_the_porosity_follows(monkeypatch):
    v_box = np.pi / 4 * BOX_D ** 2 * BOX_H
    v1 = 4.0 / 3.0 * np.pi * R_SOIL ** 3
    target = 1.0 - 149.5 * v1 / v_box  # 150 kept
    fake, calls = _fake_relax([(False, [7]), (True, [])])
    ch = _relaxed(monkeypatch, fake, target)
    assert calls == [150, 149]  # relaxed again without the caged ball, no threshold search
    assert ch.trapped_removed == 1 and ch.keep.sum() == 149 and len(ch.pos) == 149
    assert not ch.keep[7] and ch.keep[np.delete(np.arange(150), 7)].all() and not ch.keep[150:].any()
    assert ch.porosity == pytest.approx(1.0 - 149 * v1 / v_box)
    assert ch.threshold == pytest.approx(0.5 * 149 / 215)  # still the 150th ball's O_i
    first, again = ch.runs
    assert first["caged_retried"] and first["caged"] == 1
    assert not first["converged"] and first["n_soil"] == 150
    assert again["trapped_removed"] == 1 and again["converged"] and again["n_soil"] == 150
    assert again["porosity"] == pytest.approx(ch.porosity)
    rows = [{"n_soil": 150}, {"n_soil": 151}, {"n_soil": 120}]
    ok = [row["after_balancing_ok"] for row in threshold.curve_feasibility(rows, ch.runs)]
    assert ok == [True, None, True]


def test_relaxed_does_not_hide_more_caged_balls_than_the_limit(monkeypatch):
    """Sets above 120 balls stall with 3 of them caged (2 % of 150 > 1 %): never taken out; the
    search brackets the densest set that relaxes as before and reports its porosity."""
    calls = []
    v_box = np.pi / 4 * BOX_D ** 2 * BOX_H
    v1 = 4.0 / 3.0 * np.pi * R_SOIL ** 3

    def fake(pos, r, block_pos, block_r, **kw):
        calls.append(len(pos))
        x = pos.copy()
        ok = len(pos) <= 120
        if not ok:
            for i in (0, 50, 100):
                x[i] = block_pos[0] + np.array([0.0, 0.0, 0.5 * (r[i] + block_r[0])])
        return RelaxResult(x, 0.0 if ok else 0.5, ok, 10, "converged" if ok else "stalled")

    assert 3 > TRAPPED_MAX_FRACTION * 150
    with pytest.raises(threshold.PorosityUnreachable) as e:
        _relaxed(monkeypatch, fake, 1.0 - 149.5 * v1 / v_box)
    assert calls[0] == 150 and all(n <= 150 for n in calls)
    assert not any(run.get("trapped_removed") for run in e.value.runs)
    assert max(n for n in calls if n <= 120) == 120  # the bisection found the last relaxing set
    assert e.value.lowest == pytest.approx(1.0 - 120 * v1 / v_box)
    assert "3 of its soil balls stay caged against the fixed blocks" in str(e.value)
    assert all(run["caged"] == 3 for run in e.value.runs if not run["converged"])
