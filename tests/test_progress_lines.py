"""Progress in a log (stderr not a terminal): plain lines at each tenth, with the time left."""
from srmyade.progress import _LineProgress, progress


def test_lines_at_each_tenth_with_time_left(capsys):
    t = [0.0]
    bar = _LineProgress(total=100, desc="block ball models", unit="block")
    bar._clock = lambda: t[0]
    bar.t0 = bar._last = 0.0
    with bar:
        for _ in range(100):
            t[0] += 6.0  # 6 s per block
            bar.update(1)
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 11  # 10 %, 20 %, ..., 100 %, and "done"
    assert lines[0] == "block ball models: 10/100 block (10 %), 60 s, ~540 s left"
    assert lines[4].startswith("block ball models: 50/100 block (50 %), 300 s, ~300 s left")
    assert lines[-1] == "block ball models: done, 100 block in 600 s"


def test_a_slow_stage_still_reports_every_five_minutes(capsys):
    t = [0.0]
    bar = _LineProgress(total=1000, desc="x")
    bar._clock = lambda: t[0]
    bar.t0 = bar._last = 0.0
    for _ in range(3):
        t[0] += 301.0
        bar.update(1)  # 0.1 % each: only the 300 s rule prints
    assert len(capsys.readouterr().err.strip().splitlines()) == 3


def test_progress_to_a_log_is_line_based(capsys, monkeypatch):
    # under pytest stderr is not a terminal: the log form
    monkeypatch.delenv("SRMYADE_NO_PROGRESS", raising=False)
    monkeypatch.setattr("srmyade.progress._QUIET", False)
    out = list(progress(range(20), desc="fits"))
    assert out == list(range(20))
    err = capsys.readouterr().err
    assert "\r" not in err and err.strip().splitlines()[-1].startswith("fits: done, 20 it in")
