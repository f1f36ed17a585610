"""Stage records: CPU time per stage counts this process and its finished children."""
from __future__ import annotations

import subprocess
import sys
import time

import pytest

from srmyade.pack.stages import cpu_seconds, stage_done


def _spin(seconds: float) -> None:
    t0 = time.process_time()
    x = 0
    while time.process_time() - t0 < seconds:
        x += 1


def test_cpu_time_of_a_busy_stage_an_idle_stage_and_a_child():
    stages: list = []
    t = stage_done(stages, "start", time.time())
    _spin(0.4)
    t = stage_done(stages, "busy", t)
    time.sleep(0.4)
    t = stage_done(stages, "idle", t)
    subprocess.run([sys.executable, "-c",
                    "import time\nt=time.process_time()\nwhile time.process_time()-t<0.4: pass"],
                   check=True)
    stage_done(stages, "child", t)
    busy, idle, child = stages[1:]
    assert 0.38 <= busy["cpu_s"] <= busy["wall_s"] + 0.05  # one core kept busy
    assert idle["cpu_s"] < 0.1 and idle["wall_s"] >= 0.4  # waiting costs no CPU
    assert child["cpu_s"] >= 0.38  # a finished child's CPU counts (block workers, YADE)
    assert [s["cpu_total_s"] for s in stages] == sorted(s["cpu_total_s"] for s in stages)
    assert stages[-1]["cpu_total_s"] == pytest.approx(
        stages[0]["cpu_total_s"] + sum(s["cpu_s"] for s in stages[1:]))
    assert cpu_seconds() >= stages[-1]["cpu_total_s"]


def test_a_reused_record_of_another_run_is_not_subtracted():
    stages = [{"stage": "block_models", "wall_s": 100.0, "cpu_s": 190.0,
               "cpu_total_s": 1e6, "reused_from_cache": True}]
    stage_done(stages, "next", time.time())
    assert 0 <= stages[-1]["cpu_s"] == pytest.approx(stages[-1]["cpu_total_s"])
