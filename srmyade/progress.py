"""Progress bars for long work, silenced by ``--quiet`` or when not on a terminal in CI."""
from __future__ import annotations

import logging
import os
from collections.abc import Iterable
from typing import TypeVar

T = TypeVar("T")
_QUIET = False

__all__ = ["set_quiet", "progress", "progress_disabled", "get_logger"]


def set_quiet(quiet: bool) -> None:
    """Turn progress bars off (``True``) or on."""
    global _QUIET
    _QUIET = bool(quiet)


def progress_disabled() -> bool:
    """True after ``-q`` (:func:`set_quiet`) or with ``SRMYADE_NO_PROGRESS=1``."""
    return _QUIET or os.environ.get("SRMYADE_NO_PROGRESS") == "1"


def progress(iterable: Iterable[T] | None = None, *, total: int | None = None, desc: str = "",
             unit: str = "it"):
    """A tqdm progress bar (to stderr) unless quiet; usable as iterator or context manager."""
    import sys

    from tqdm.auto import tqdm

    if progress_disabled():
        return tqdm(iterable, total=total, desc=desc, unit=unit, disable=True)
    if not sys.stderr.isatty():  # a log (nohup, a batch job): plain lines, not carriage returns
        return _LineProgress(iterable, total=total, desc=desc, unit=unit)
    return tqdm(iterable, total=total, desc=desc, unit=unit, leave=False, mininterval=0.5,
                dynamic_ncols=True)


class _LineProgress:
    """Progress for a log file: one line per tenth of the total (at most one per ``MIN_GAP_S``),
    or every ``MAX_GAP_S`` while work goes on, with the time left; tqdm's ``update``,
    ``set_postfix_str``, ``close``, iteration and context-manager use."""

    MIN_GAP_S = 5.0
    MAX_GAP_S = 300.0

    def __init__(self, iterable=None, *, total=None, desc="", unit="it"):
        import time

        self._clock = time.time
        self.iterable, self.desc, self.unit = iterable, desc or "progress", unit
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)
        self.total, self.n, self.postfix = total, 0, ""
        self.t0 = self._last = self._clock()
        self._last_n = 0
        self._closed = False

    def _line(self, final: bool = False) -> None:
        import sys

        el = self._clock() - self.t0
        if final:
            msg = f"{self.desc}: done, {self.n} {self.unit} in {el:.0f} s"
        elif self.total:
            left = el * (self.total - self.n) / self.n if self.n else float("nan")
            msg = (f"{self.desc}: {self.n}/{self.total} {self.unit} "
                   f"({100 * self.n / self.total:.0f} %), {el:.0f} s, ~{left:.0f} s left")
        else:
            msg = f"{self.desc}: {self.n} {self.unit}, {el:.0f} s"
        if self.postfix:
            msg += f" [{self.postfix}]"
        print(msg, file=sys.stderr, flush=True)
        self._last, self._last_n = self._clock(), self.n

    def update(self, n: int = 1) -> None:
        self.n += n
        now = self._clock()
        step = 0.1 * self.total if self.total else float("inf")
        if ((self.n - self._last_n >= step and now - self._last >= self.MIN_GAP_S)
                or now - self._last >= self.MAX_GAP_S):
            self._line()

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None:
        self.postfix = s

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            if self.n:
                self._line(final=True)

    def __iter__(self):
        for x in self.iterable:
            yield x
            self.update(1)
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is not None and not self._closed:  # an error: no "done" line
            self._closed = True
            return
        self.close()


def get_logger(name: str) -> logging.Logger:
    """The package logger ``srmyade.<name>``."""
    return logging.getLogger(f"srmyade.{name}")
