"""Progress bars for long work, silenced by ``--quiet`` or when not on a terminal in CI."""
from __future__ import annotations

import logging
import os
from typing import Iterable, TypeVar

T = TypeVar("T")
_QUIET = False

__all__ = ["set_quiet", "progress", "get_logger"]


def set_quiet(quiet: bool) -> None:
    """Turn progress bars off (``True``) or on."""
    global _QUIET
    _QUIET = bool(quiet)


def progress(iterable: Iterable[T] | None = None, *, total: int | None = None, desc: str = "",
             unit: str = "it"):
    """A tqdm progress bar (to stderr) unless quiet; usable as iterator or context manager."""
    from tqdm.auto import tqdm

    disable = _QUIET or os.environ.get("SRMYADE_NO_PROGRESS") == "1"
    return tqdm(iterable, total=total, desc=desc, unit=unit, disable=disable, leave=False,
                mininterval=0.5, dynamic_ncols=True)


def get_logger(name: str) -> logging.Logger:
    """The package logger ``srmyade.<name>``."""
    return logging.getLogger(f"srmyade.{name}")
