"""Exceptions the user can act on: each message names the problem and the fix."""
from __future__ import annotations

__all__ = ["SrmyadeError", "InputError", "YadeError", "YadeNotFound", "YadeTimeout", "DivergenceError"]


class SrmyadeError(RuntimeError):
    """An error the user can act on; the CLI prints it on one line and exits with 1."""


class InputError(SrmyadeError, ValueError):
    """Bad input data (scan, mesh, gradation, run directory...)."""


class YadeError(SrmyadeError):
    """YADE could not run a script or the script failed; the message carries the log tail."""


class YadeNotFound(YadeError):
    """No ``yade`` executable."""


class YadeTimeout(YadeError):
    """A YADE run exceeded its time limit."""


class YadeStopped(YadeError):
    """A YADE run stopped at its wall-time budget after writing a checkpoint: run it again."""


class DivergenceError(YadeError):
    """A simulation reported divergence (NaN, energy blow-up, balls leaving the box)."""
