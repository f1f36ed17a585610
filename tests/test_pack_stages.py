"""Stage records: CPU time per stage counts this process and its finished children."""
from __future__ import annotations

import subprocess
import sys
import time

import pytest

from srmyade.pack.stages import cpu_seconds, stage_done, stage_start


def _spin(seconds: float) -> None:
    t0 = time.process_time()
    x = 0
    while time.process_time() - t0 < seconds:
        x += 1


def test_cpu_time_of_a_busy_stage_an_idle_stage_and_a_child():
    _spin(0.3)  # CPU spent before the first stage does not count in it
    stages: list = []
    first = stage_start()
    t = stage_done(stages, "start", first)
    _spin(0.4)
    t = stage_done(stages, "busy", t)
    time.sleep(0.4)
    t = stage_done(stages, "idle", t)
    subprocess.run([sys.executable, "-c",
                    "import time\nt=time.process_time()\nwhile time.process_time()-t<0.4: pass"],
                   check=True)
    end = stage_done(stages, "child", t)
    start, busy, idle, child = stages
    assert start["cpu_s"] < 0.05
    assert 0.38 <= busy["cpu_s"] <= busy["wall_s"] + 0.05  # one core kept busy
    assert idle["cpu_s"] < 0.1 and idle["wall_s"] >= 0.4  # waiting costs no CPU
    assert child["cpu_s"] >= 0.38  # a finished child's CPU counts (block workers, YADE)
    # the stages tile the span: their sums are the span's wall and CPU time
    assert sum(s["wall_s"] for s in stages) == pytest.approx(end[0] - first[0])
    assert sum(s["cpu_s"] for s in stages) == pytest.approx(end[1] - first[1])
    assert cpu_seconds() >= end[1]
