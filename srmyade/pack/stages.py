"""Stage records of a build (wall time and peak memory per stage) and its seed tree."""
from __future__ import annotations

import time

import numpy as np

from srmyade.progress import get_logger

__all__ = ["peak_rss_mb", "stage_done", "seedseq"]

_log = get_logger("pack")


def peak_rss_mb() -> dict:
    """Peak resident memory so far (MB) of this process and of its finished children
    (the block-model workers)."""
    import resource

    return {"self": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "children": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0}


def stage_done(stages: list, name: str, t_start: float) -> float:
    """Append ``{stage, wall_s, peak_rss_mb}`` (the peak so far at the stage's end) to
    ``stages``, log it, and return the time now (the next stage's start)."""
    now = time.time()
    mem = peak_rss_mb()
    stages.append({"stage": name, "wall_s": now - t_start, "peak_rss_mb": mem})
    _log.info("stage %s: %.1f s, peak memory %.0f MB (workers %.0f MB)", name, now - t_start,
              mem["self"], mem["children"])
    return now


def seedseq(seed) -> np.random.SeedSequence:
    """``seed`` as a SeedSequence (a SeedSequence is passed through)."""
    return seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
