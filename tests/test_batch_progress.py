"""Live progress of a batch of runs: lines per run, ETA, no carriage returns in a log."""
from __future__ import annotations

import io

import pytest

from srmyade.run.batch_progress import BatchProgress, eta_seconds, format_duration


class _Clock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


@pytest.fixture
def clock(monkeypatch):
    c = _Clock()
    monkeypatch.setattr("srmyade.run.batch_progress.time.monotonic", c)
    return c


def test_eta_and_duration():
    assert eta_seconds(60.0, 0.25) == pytest.approx(180.0)
    assert eta_seconds(60.0, 0.001) is None
    assert format_duration(3725) == "1:02:05"
    assert format_duration(65.4) == "1:05"
    assert format_duration(None) == "--:--"


def test_log_mode_prints_one_line_per_tenth_without_carriage_returns(clock):
    out = io.StringIO()
    bp = BatchProgress(["fractured_100kpa", "intact_100kpa"], jobs=2, stream=out, tty=False)
    with bp:
        bp.start("fractured_100kpa")
        for k in range(1, 101):
            clock.t += 1.0
            bp.update("fractured_100kpa", 0.1 + 0.9 * k / 100,
                      f"shear {15 * k / 100:.2f}/15.00 mm tau {50 + k:.1f} kPa sigma 100.0 kPa")
        bp.finish("fractured_100kpa", "ok")
    text = out.getvalue()
    assert "\r" not in text and "\x1b" not in text
    lines = text.splitlines()
    # start, one line per tenth crossed (1..10), the end, and the closing total
    assert 11 <= len(lines) <= 14
    half = [ln for ln in lines if " 50.5 %  shear  6.75/15.00 mm  τ   95.0 kPa" in ln]
    assert len(half) == 1 and half[0].startswith("[runs] fractured_100kpa")
    # 45 s for 50.5 %: 89 s a run; a has 44 s left; (0.495 + 1) runs x 89 s / 2 jobs = 67 s
    assert half[0].endswith("ETA 0:44  |  0/2 done, 0:45 elapsed, total ETA 1:07")
    assert "fractured_100kpa       ok       in 1:40" in lines[-2]
    assert lines[-1].startswith("[runs] 1/2 done")


def test_line_and_total_eta(clock):
    bp = BatchProgress(["a", "b", "c"], jobs=1, stream=io.StringIO(), tty=False)
    bp.start("a")
    clock.t += 100.0
    bp.update("a", 0.5, "shear 7.50/15.00 mm tau 61.2 kPa sigma 99.8 kPa")
    line = bp.line("a")
    assert "50.0 %" in line and "τ   61.2 kPa" in line and "ETA 1:40" in line
    # a takes 200 s in all; 0.5 + 1 + 1 runs left at 200 s each, one at a time: 500 s
    assert bp.total_eta() == pytest.approx(500.0)
    assert bp.total_line().endswith("total ETA 8:20")
    assert bp.line("b").endswith("waiting")


def test_quiet_prints_nothing(clock):
    out = io.StringIO()
    with BatchProgress(["a"], stream=out, enabled=False, tty=False) as bp:
        bp.start("a")
        bp.update("a", 0.5, "x")
        bp.finish("a", "ok")
    assert out.getvalue() == ""


def test_terminal_mode_redraws_in_place(clock):
    out = io.StringIO()
    bp = BatchProgress(["a", "b"], stream=out, tty=True, interval_s=60.0)
    with bp:
        bp.start("a")
        bp.update("a", 0.3, "shear 4.50/15.00 mm tau 40.0 kPa sigma 100.0 kPa")
    text = out.getvalue()
    assert "\x1b[3F" in text  # cursor back up over the 3 lines (2 runs + total) before a redraw
    assert "\n" in text and "\r" not in text


def test_concurrent_runs_never_share_a_line():
    import threading

    out = io.StringIO()
    bp = BatchProgress([f"r{k}" for k in range(4)], jobs=4, stream=out, tty=False)

    def work(name):
        bp.start(name)
        for k in range(1, 201):
            bp.update(name, k / 200, f"shear {k * 0.09:.2f}/18.00 mm tau 50.0 kPa sigma 100.0 kPa")
        bp.finish(name, "ok")

    threads = [threading.Thread(target=work, args=(f"r{k}",)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    lines = out.getvalue().splitlines()
    assert all(ln.startswith("[runs] ") and ln.count("[runs]") == 1 for ln in lines)
    assert sum(" ok " in ln for ln in lines) == 4
