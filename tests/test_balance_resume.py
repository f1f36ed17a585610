"""Checkpoint and resume of the YADE balancing (``yade_scripts/balance.py --resume``): a run
stopped at its wall budget and resumed ends where the uninterrupted run ends, in the
frictionless compaction and in the frictional balancing; a checkpoint of another run is
never resumed."""
from __future__ import annotations

import json

import numpy as np
import pytest
from test_pack_protocols import _small

from srmyade.errors import YadeStopped
from srmyade.pack import build_sample
from srmyade.run.balance import CHECKPOINT, balance_sample, resume_args
from srmyade.yade_scripts import srm_contract as contract


def _arrays_of(protocol: str, porosity: float, tmp_path):
    """The arrays a build hands to its balancing, and the config (the build itself stops there)."""
    cfg, gs = _small(protocol, porosity)
    seen = {}

    class _Captured(Exception):
        pass

    def capture(arrays, cfg_, work_dir):
        seen["arrays"] = {k: np.copy(v) if isinstance(v, np.ndarray) else v for k, v in arrays.items()}
        raise _Captured

    with pytest.raises(_Captured):
        build_sample(cfg, gs, tmp_path / "build", seed=2, balance=capture)
    return seen["arrays"], cfg


def _stopped_then_resumed(arrays, cfg, work):
    """One balancing stopped at its first check (wall budget 0) and run again to the end."""
    cfg.sample.balance_wall_minutes = 0.0
    with pytest.raises(YadeStopped, match="run the same command again to resume"):
        balance_sample(arrays, cfg, work)
    stopped = json.loads((work / "summary.json").read_text())
    with np.load(work / CHECKPOINT) as z:
        at_stop = np.array(z["ball_pos"])
        state = json.loads(str(z["state_json"]))
    cfg.sample.balance_wall_minutes = None
    out, summary = balance_sample(arrays, cfg, work)
    return stopped, state, at_stop, out, summary


def _check_every(cfg) -> int:
    return int(cfg.sample.balance_check_every)


@pytest.mark.yade
@pytest.mark.parametrize("rule", ["pwave", "stiffness"])
def test_compaction_stopped_and_resumed_ends_where_the_uninterrupted_run_ends(tmp_path, rule):
    arrays, cfg = _arrays_of("compacted", 0.45, tmp_path)
    cfg.sample.balance_timestep = rule
    c = _check_every(cfg)
    cfg.sample.compaction_max_iter = 1 + 2 * c  # the growth ends after two checks (then: jammed)
    ref, ref_summary = balance_sample(arrays, cfg, tmp_path / "straight")
    stopped, state, at_stop, out, summary = _stopped_then_resumed(arrays, cfg, tmp_path / "resumed")
    assert stopped["status"] == "stopped" and stopped["phase"] == "grow"
    assert state["phase"] == "grow" and state["iter"] == 1 + c and state["loop"]["checks"] == 1
    assert summary["resumed"] == 1 and ref_summary["resumed"] == 0
    assert summary["iterations_run"] == ref_summary["iterations_run"] == 1 + 2 * c
    assert summary["growth_checks"] == ref_summary["growth_checks"] == 2
    assert summary["alpha_reached"] == pytest.approx(ref_summary["alpha_reached"], rel=1e-12)
    assert not (tmp_path / "resumed" / CHECKPOINT).exists()  # a finished run removes it
    np.testing.assert_allclose(out["ball_radius"], ref["ball_radius"], rtol=1e-12)
    # bodies, soil radii and contacts put back: the resumed second leg moves the balls as the
    # uninterrupted one does, to within a small part of the leg's own motion
    leg, diff = _leg_and_difference(tmp_path, at_stop, out, ref)
    print("compaction (%s): leg motion %.3g m, resumed - uninterrupted %.3g m" % (rule, leg, diff))
    assert diff < 1e-9 * leg  # measured 1e-15 m of 7e-4 m: the frictionless leg is replayed exactly


def _leg_and_difference(tmp_path, at_stop, out, ref):
    """Largest motion of a ball in the second leg (uninterrupted run, the balls sent to YADE)
    and largest distance between the resumed and the uninterrupted end positions (all balls)."""
    with np.load(tmp_path / "straight" / "balanced.npz") as z:
        leg = float(np.linalg.norm(z["ball_pos"] - at_stop, axis=1).max())
    return leg, float(np.linalg.norm(out["ball_pos"] - ref["ball_pos"], axis=1).max())


@pytest.mark.yade
def test_frictional_balancing_stopped_and_resumed_ends_near_the_uninterrupted_run(tmp_path, monkeypatch):
    # the paper protocol's overlapping assembly: far from rest for many checks, friction on
    arrays, cfg = _arrays_of("paper", 0.40, tmp_path)
    c = _check_every(cfg)
    cfg.sample.balance_max_iter = 2 * c
    ref, ref_summary = balance_sample(arrays, cfg, tmp_path / "straight")
    stopped, state, at_stop, out, summary = _stopped_then_resumed(arrays, cfg, tmp_path / "resumed")
    assert state["phase"] == "relax" and state["iter"] == 1 + c
    assert ref_summary["status"] == summary["status"] == "max_iter"
    assert summary["iterations"] == ref_summary["iterations"] == 2 * c
    assert summary["max_overlap_start"] == pytest.approx(ref_summary["max_overlap_start"], rel=1e-12)
    # contacts, stiffnesses and shear forces are put back: the second legs agree to within a
    # small part of the leg's motion (0.75 % measured; the shear history dropped on resume gave
    # 160 %, the clumps' angular momentum dropped 44 %)
    leg, diff = _leg_and_difference(tmp_path, at_stop, out, ref)
    print("frictional: leg motion %.3g m, resumed - uninterrupted %.3g m" % (leg, diff))
    # run again on the finished work directory: the balancing is reused, YADE is not started
    import srmyade.run.balance as bal

    def no_yade(*args, **kwargs):
        raise AssertionError("YADE started for a balancing already finished")

    monkeypatch.setattr(bal, "run_yade", no_yade)
    again, again_summary = balance_sample(arrays, cfg, tmp_path / "resumed")
    assert again_summary["reused"] is True and again_summary["iterations_run"] == summary["iterations_run"]
    np.testing.assert_array_equal(again["ball_pos"], out["ball_pos"])
    cfg.sample.balance_max_iter = 3 * c  # another spec: not reused
    with pytest.raises(AssertionError, match="YADE started"):
        balance_sample(arrays, cfg, tmp_path / "resumed")
    assert diff < 0.02 * leg
    # a few wall-facet contacts YADE's functor will not rebuild at a facet's edge: made afresh
    assert 0 <= summary["contacts_not_rebuilt"] < 0.01 * len(out["ball_pos"])


def test_a_checkpoint_resumes_only_its_own_spec_and_sample(tmp_path):
    work = tmp_path / "w"
    work.mkdir()
    np.savez(work / "sample.npz", ball_pos=np.zeros((3, 3)), ball_radius=np.ones(3), ball_owner=-np.ones(3, int))
    spec = {"sample": "sample.npz", "mode": "grow", "grow_rate": 0.002, "checkpoint_minutes": 30.0,
            "wall_minutes": None}

    def resume(spec_):  # as balance_sample calls it: the digest of the spec and the sample on disk
        return resume_args(work, contract.balance_digest(spec_, str(work / "sample.npz")))

    assert resume(spec) == []  # no checkpoint: a fresh run

    def write_checkpoint(digest):
        np.savez(work / CHECKPOINT, ball_pos=np.zeros((3, 3)),
                 state_json=np.array(json.dumps({"digest": digest, "iter": 401, "phase": "grow", "wall_s": 12.0})))

    write_checkpoint(contract.balance_digest(spec, str(work / "sample.npz")))
    # the run keys (checkpoint cadence, wall budget) do not change the result: still resumed
    assert resume(dict(spec, checkpoint_minutes=5.0, wall_minutes=60.0)) == ["--resume"]
    assert (work / CHECKPOINT).exists()
    assert resume(dict(spec, grow_rate=0.004)) == []  # another spec: removed
    assert not (work / CHECKPOINT).exists()
    write_checkpoint(contract.balance_digest(spec, str(work / "sample.npz")))
    np.savez(work / "sample.npz", ball_pos=np.zeros((3, 3)), ball_radius=np.full(3, 1.0 + 1e-9),
             ball_owner=-np.ones(3, int))
    assert resume(spec) == []  # another sample: removed
    assert not (work / CHECKPOINT).exists()
    for bad in (b"not an npz", b""):  # unreadable (a truncated zip, an empty file): removed, fresh start
        (work / CHECKPOINT).write_bytes(bad)
        assert resume(spec) == []
        assert not (work / CHECKPOINT).exists()
    np.savez(work / CHECKPOINT, ball_pos=np.zeros((3, 3)))  # no state: not a checkpoint of ours
    assert resume(spec) == [] and not (work / CHECKPOINT).exists()


@pytest.mark.yade
def test_a_build_stopped_at_its_wall_budget_resumes_when_run_again(tmp_path):
    cfg, gs = _small("compacted", 0.45)
    cfg.sample.balance_wall_minutes = 0.0
    with pytest.raises(YadeStopped, match="stopped at its wall-time budget"):
        build_sample(cfg, gs, tmp_path, seed=2, balance=balance_sample)
    assert (tmp_path / "balance" / CHECKPOINT).exists() and not (tmp_path / "sample.npz").exists()
    cfg.sample.balance_wall_minutes = None
    build_sample(cfg, gs, tmp_path, seed=2, balance=balance_sample)  # the same command again
    meta = json.loads((tmp_path / "sample.json").read_text())
    bal = meta["balance"]
    assert bal["resumed"] == 1 and bal["status"] == "converged" and bal["alpha_reached"] == 1.0
    assert bal["iterations_run"] > 1 + cfg.sample.balance_check_every
    assert abs(meta["porosity_paper"] - 0.45) <= 0.002
    for kind, v in meta["max_overlap"].items():
        assert v <= cfg.sample.max_overlap, kind
    assert not (tmp_path / "balance" / CHECKPOINT).exists()
