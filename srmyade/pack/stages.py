"""Stage records of a build (wall time, CPU time and peak memory per stage) and its seed tree."""
from __future__ import annotations

import time

import numpy as np

from srmyade.progress import get_logger

__all__ = ["peak_rss_mb", "cpu_seconds", "stage_done", "seedseq"]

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


def stage_done(stages: list, name: str, t_start: float) -> float:
    """Append ``{stage, wall_s, cpu_s, cpu_total_s, peak_rss_mb}`` to ``stages``, log it, and
    return the time now (the next stage's start).

    ``cpu_total_s`` is :func:`cpu_seconds` at the stage's end, ``cpu_s`` its growth since the
    previous record made in this run (records ``reused_from_cache`` are another run's; since
    the process started for the first), so ``cpu_s /
    wall_s`` tells how many cores a stage kept busy (near 2 for the block models on 2 workers;
    well below 1 for a stage that shared its core). ``peak_rss_mb`` is the peak so far at the
    stage's end.
    """
    now = time.time()
    mem = peak_rss_mb()
    cpu = cpu_seconds()
    prev = next((st["cpu_total_s"] for st in reversed(stages)
                 if "cpu_total_s" in st and not st.get("reused_from_cache")), 0.0)
    cpu_stage = cpu - prev if cpu >= prev else cpu  # a record of another process: count afresh
    stages.append({"stage": name, "wall_s": now - t_start, "cpu_s": cpu_stage,
                   "cpu_total_s": cpu, "peak_rss_mb": mem})
    _log.info("stage %s: %.1f s (CPU %.1f s), peak memory %.0f MB (workers %.0f MB)", name,
              now - t_start, cpu_stage, mem["self"], mem["children"])
    return now


def seedseq(seed) -> np.random.SeedSequence:
    """``seed`` as a SeedSequence (a SeedSequence is passed through)."""
    return seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
