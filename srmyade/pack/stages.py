"""Stage records of a build (wall time, CPU time and peak memory per stage) and its seed tree."""
from __future__ import annotations

import time

import numpy as np

from srmyade.progress import get_logger

__all__ = ["peak_rss_mb", "cpu_seconds", "stage_start", "stage_done", "seedseq"]

_log = get_logger("pack")


def peak_rss_mb() -> dict:
    """Peak resident memory so far (MB) of this process and of its finished children
    (the block-model workers)."""
    import resource

    return {"self": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "children": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0}


def cpu_seconds() -> float:
    """User + system CPU time so far (s) of this process and of its finished children (the
    block-model workers, YADE)."""
    import resource

    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def stage_start() -> tuple[float, float]:
    """The mark a stage starts from: ``(wall clock, cpu_seconds())`` now (s)."""
    return time.time(), cpu_seconds()


def stage_done(stages: list, name: str, start: tuple[float, float]) -> tuple[float, float]:
    """Append ``{stage, wall_s, cpu_s, peak_rss_mb}`` for the stage begun at ``start`` (a
    :func:`stage_start` mark) to ``stages``, log it, and return the mark now (the next stage's
    start).

    ``cpu_s`` is the :func:`cpu_seconds` spent since ``start``, so ``cpu_s / wall_s`` tells how
    many cores a stage kept busy (near 2 for the block models on 2 workers; well below 1 for a
    stage that shared its core). ``peak_rss_mb`` is the peak so far at the stage's end.
    """
    now = stage_start()
    wall, cpu = now[0] - start[0], now[1] - start[1]
    mem = peak_rss_mb()
    stages.append({"stage": name, "wall_s": wall, "cpu_s": cpu, "peak_rss_mb": mem})
    _log.info("stage %s: %.1f s (CPU %.1f s), peak memory %.0f MB (workers %.0f MB)", name,
              wall, cpu, mem["self"], mem["children"])
    return now


def seedseq(seed) -> np.random.SeedSequence:
    """``seed`` as a SeedSequence (a SeedSequence is passed through)."""
    return seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
