"""The YADE runner against the real yade: output parsed, failures turned into clear errors."""
from __future__ import annotations

import time

import pytest

from srmyade.errors import DivergenceError, YadeError, YadeNotFound, YadeTimeout
from srmyade.run.yade_runner import find_yade, run_yade, short_message, yade_version

TRIVIAL = '''
import json
from yade import O, utils
from yade.wrapper import *
O.bodies.append(utils.sphere((0, 0, 1.0), 0.1))
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                             [Law2_ScGeom_FrictPhys_CundallStrack()]),
             NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.0)]
O.dt = 1e-4
for k in range(4):
    O.run(250, True)
    print("SRMYADE_PROGRESS %.2f falling" % ((k + 1) / 4.0))
z = O.bodies[0].state.pos[2]
json.dump({"status": "ok", "z_m": z, "t_s": O.time, "steps": O.iter}, open("summary.json", "w"))
'''


@pytest.mark.yade
def test_trivial_scene_runs_and_output_is_parsed(tmp_path):
    (tmp_path / "free_fall.py").write_text(TRIVIAL)
    out = run_yade(tmp_path, "free_fall.py", threads=1, show_progress=False, timeout_s=300)
    assert out["status"] == "ok" and out["steps"] == 1000 and out["returncode"] == 0
    # free fall from rest: z = z0 - g t^2 / 2 (symplectic Euler error ~ g t dt)
    t = out["t_s"]
    assert t == pytest.approx(0.1, rel=1e-9)
    assert out["z_m"] == pytest.approx(1.0 - 0.5 * 9.81 * t * t, abs=9.81 * t * 1e-4 * 1.01)
    log = (tmp_path / "yade.log").read_text()
    assert "SRMYADE_PROGRESS 1.00" in log
    assert yade_version().startswith("20")


@pytest.mark.yade
def test_script_that_raises_gives_the_log_tail(tmp_path):
    (tmp_path / "bad.py").write_text("print('about to fail')\nraise RuntimeError('boom in scene')\n")
    with pytest.raises(YadeError) as exc:
        run_yade(tmp_path, "bad.py", threads=1, show_progress=False, timeout_s=300)
    msg = str(exc.value)
    assert "exited with code 1" in msg and "boom in scene" in msg and str(tmp_path) in msg


@pytest.mark.yade
def test_timeout_is_enforced(tmp_path):
    (tmp_path / "slow.py").write_text("import time\nprint('sleeping')\ntime.sleep(120)\n")
    t0 = time.monotonic()
    with pytest.raises(YadeTimeout, match="time limit of 8 s"):
        run_yade(tmp_path, "slow.py", threads=1, show_progress=False, timeout_s=8)
    assert time.monotonic() - t0 < 60


@pytest.mark.yade
def test_divergence_exit_code_is_reported(tmp_path):
    (tmp_path / "div.py").write_text(
        "import json, sys\njson.dump({'status': 'diverged', 'reason': 'kinetic energy blow-up'},"
        " open('summary.json', 'w'))\nsys.exit(3)\n")
    with pytest.raises(DivergenceError, match="kinetic energy blow-up"):
        run_yade(tmp_path, "div.py", threads=1, show_progress=False, timeout_s=300)


def test_missing_yade_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("SRMYADE_YADE", str(tmp_path / "no-such-yade"))
    with pytest.raises(YadeNotFound, match="SRMYADE_YADE"):
        find_yade()
    monkeypatch.delenv("SRMYADE_YADE")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(YadeNotFound, match="apt-get install yade"):
        find_yade()


def test_missing_script_is_a_clear_error(tmp_path):
    with pytest.raises(YadeError, match="not found"):
        run_yade(tmp_path, "run_dst.py", show_progress=False)


def test_progress_messages_are_cut_at_a_word_boundary():
    """The bar's message keeps whole words (a budget stop's step number is never cut in two)."""
    msg = "stopped at the wall budget after step 801; run again with --resume"
    out = short_message(msg, 40)
    assert out == "stopped at the wall budget after step…" and len(out) <= 40
    assert short_message(msg, 60) == "stopped at the wall budget after step 801; run again with…"
    assert short_message(msg, 200) == msg
    assert short_message("  two   words ") == "two words"
    assert short_message("x" * 80, 10) == "x" * 9 + "…"
