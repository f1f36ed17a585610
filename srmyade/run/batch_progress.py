"""Live progress of a batch of YADE runs: one line per run (what, how far, tau now, ETA) and a
total ETA.

On a terminal the block of lines is redrawn in place every ``interval_s`` seconds; when the
stream is not a terminal (CI logs, ``> file``) a plain line is printed when a run crosses a
tenth of its progress, starts or ends, so a log stays readable (no carriage returns). Runs
report through :meth:`BatchProgress.update` with the fraction and message of their
``SRMYADE_PROGRESS`` lines (see :mod:`srmyade.run.yade_runner`).
"""
from __future__ import annotations

import re
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import TextIO

__all__ = ["BatchProgress", "format_duration", "eta_seconds"]

_SHEAR = re.compile(r"shear\s+([0-9.]+)/([0-9.]+)\s*mm.*?tau\s+(-?[0-9.]+|nan)\s*kPa")


def format_duration(seconds: float | None) -> str:
    """``m:ss`` (or ``h:mm:ss``) of a duration; ``--:--`` when unknown."""
    if seconds is None or seconds != seconds or seconds < 0 or seconds == float("inf"):
        return "--:--"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def eta_seconds(elapsed_s: float, fraction: float) -> float | None:
    """Remaining time of a run at constant rate: ``elapsed (1 - f) / f`` (None before 1 %)."""
    if fraction < 0.01 or elapsed_s <= 0:
        return None
    return elapsed_s * (1.0 - fraction) / fraction


@dataclass
class _Run:
    name: str
    fraction: float = 0.0
    message: str = "waiting"
    started: float | None = None
    ended: float | None = None
    status: str = "waiting"
    printed_tenth: int = -1
    extra: dict = field(default_factory=dict)

    def elapsed(self, now: float) -> float:
        if self.started is None:
            return 0.0
        return (self.ended or now) - self.started


class BatchProgress:
    """Progress lines of a batch of named runs, ``jobs`` of them at a time.

    Parameters
    ----------
    names : list of str
        Run names in display order.
    jobs : int
        Runs at once (for the total ETA).
    stream : file, optional
        Where lines go (default ``sys.stderr``).
    enabled : bool
        False prints nothing (``-q``).
    interval_s : float
        Redraw period on a terminal.
    tty : bool, optional
        Force terminal (True) or log (False) mode; default ``stream.isatty()``.
    """

    def __init__(self, names: list[str], *, jobs: int = 1, stream: TextIO | None = None,
                 enabled: bool = True, interval_s: float = 1.0, tty: bool | None = None):
        self.runs = {n: _Run(n) for n in names}
        self.jobs = max(1, int(jobs))
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.interval_s = interval_s
        self.tty = bool(self.stream.isatty()) if tty is None else tty
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._drawn = 0
        self._thread: threading.Thread | None = None
        self.t0 = time.monotonic()

    # ------------------------------------------------------------------ reporting
    def start(self, name: str) -> None:
        """Mark a run as started."""
        with self._lock:
            r = self.runs[name]
            r.started, r.status, r.message = time.monotonic(), "running", "starting YADE"
        self._log_line(name, force=True)

    def update(self, name: str, fraction: float, message: str) -> None:
        """A progress line of a run (fraction 0..1 and its message)."""
        with self._lock:
            r = self.runs[name]
            if r.started is None:
                r.started, r.status = time.monotonic(), "running"
            r.fraction = min(max(float(fraction), 0.0), 1.0)
            r.message = message
        self._log_line(name)

    def finish(self, name: str, status: str) -> None:
        """Mark a run as ended with ``status`` (ok, failed, diverged, ...)."""
        with self._lock:
            r = self.runs[name]
            r.ended, r.status = time.monotonic(), status
            if status in ("ok", "stopped"):
                r.fraction = 1.0
        self._log_line(name, force=True)

    # ------------------------------------------------------------------ ETA
    def total_eta(self, now: float | None = None) -> float | None:
        """Remaining wall time of the batch: remaining run-fractions x the mean run time,
        shared by ``jobs`` runs at a time (None until a run has an estimate)."""
        now = time.monotonic() if now is None else now
        with self._lock:
            runs = list(self.runs.values())
        totals = [r.elapsed(now) / r.fraction for r in runs
                  if r.started is not None and r.fraction >= 0.01 and r.status != "failed"]
        if not totals:
            return None
        mean = sum(totals) / len(totals)
        remaining = sum(1.0 - r.fraction for r in runs if r.status in ("waiting", "running"))
        running = [r for r in runs if r.status == "running"]
        longest_running = max((eta_seconds(r.elapsed(now), r.fraction) or 0.0 for r in running),
                              default=0.0)
        return max(remaining * mean / self.jobs, longest_running)

    # ------------------------------------------------------------------ rendering
    def line(self, name: str, now: float | None = None) -> str:
        """The display line of one run."""
        now = time.monotonic() if now is None else now
        r = self.runs[name]
        if r.status == "waiting":
            return f"{name:<22} waiting"
        if r.ended is not None:
            return f"{name:<22} {r.status:<8} in {format_duration(r.elapsed(now))}"
        m = _SHEAR.search(r.message)
        what = (f"shear {float(m.group(1)):5.2f}/{float(m.group(2)):.2f} mm  τ {m.group(3):>6} kPa"
                if m else r.message[:44])
        eta = eta_seconds(r.elapsed(now), r.fraction)
        return f"{name:<22} {100 * r.fraction:5.1f} %  {what}  ETA {format_duration(eta)}"

    def total_line(self, now: float | None = None) -> str:
        """Batch line: runs done / total, elapsed, total ETA."""
        now = time.monotonic() if now is None else now
        done = sum(1 for r in self.runs.values() if r.ended is not None)
        return (f"{done}/{len(self.runs)} done, {format_duration(now - self.t0)} elapsed, "
                f"total ETA {format_duration(self.total_eta(now))}")

    def _log_line(self, name: str, force: bool = False) -> None:
        if not self.enabled or self.tty:
            return
        r = self.runs[name]
        tenth = int(10 * r.fraction + 1e-9)
        if not force and tenth <= r.printed_tenth:
            return
        r.printed_tenth = max(r.printed_tenth, tenth)
        with self._lock:  # one write per line, under the lock: runs report from several threads
            self.stream.write(f"[runs] {self.line(name)}  |  {self.total_line()}\n")
            self.stream.flush()

    def _draw(self) -> None:
        now = time.monotonic()
        with self._lock:
            lines = [self.line(n, now) for n in self.runs] + ["[runs] " + self.total_line(now)]
        out = self.stream
        if self._drawn:
            out.write(f"\x1b[{self._drawn}F")
        for ln in lines:
            out.write("\x1b[2K" + ln + "\n")
        out.flush()
        self._drawn = len(lines)

    def _loop(self) -> None:
        while not self._stop.wait(self.interval_s):
            self._draw()

    def __enter__(self) -> BatchProgress:
        if self.enabled and self.tty:
            self._draw()
            self._thread = threading.Thread(target=self._loop, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._draw()
        elif self.enabled:
            print("[runs] " + self.total_line(), file=self.stream, flush=True)
