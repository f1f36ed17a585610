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

    # no bars when stderr is not a terminal: a log would fill with carriage returns
    disable = progress_disabled() or not sys.stderr.isatty()
    return tqdm(iterable, total=total, desc=desc, unit=unit, disable=disable, leave=False,
                mininterval=0.5, dynamic_ncols=True)


def get_logger(name: str) -> logging.Logger:
    """The package logger ``srmyade.<name>``."""
    return logging.getLogger(f"srmyade.{name}")
