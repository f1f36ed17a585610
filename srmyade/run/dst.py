"""One call per test: export a run directory, print the cost estimate, run YADE, return the summary."""
from __future__ import annotations

from pathlib import Path

from srmyade.config import Config
from srmyade.errors import InputError
from srmyade.progress import get_logger
from srmyade.provenance import write_json
from srmyade.run.estimate import (
    compare_timing,
    estimate_run,
    format_estimate,
    format_paper_scale,
    format_timing,
    read_estimate,
)
from srmyade.run.export import check_timestep_rule, export_dst, export_ucs, read_spec
from srmyade.run.mpi import runner_for as _runner

__all__ = ["run_dst", "resume_dst", "run_ucs"]
_log = get_logger("run")


def run_dst(sample_dir: str | Path, out_dir: str | Path, *, variant: str, normal_stress_kpa: float,
            cfg: Config, threads: int | None = None, run: bool = True,
            show_progress: bool = True, mpi: int | None = None,
            time_steps: int = 0) -> tuple[Path, dict]:
    """Export a DST run directory and (unless ``run=False``) run it with YADE.

    ``mpi`` (default ``cfg.dst.mpi_ranks``; 0 = serial) runs one DST on that many worker
    ranks with YADE's MPI mode (``mpiexec -n mpi+1 yade -n -x run_dst.py``, docs/yade.md).
    ``time_steps`` > 0 does not shear: YADE builds the scene, steps it that many times and
    stops (``numerics.timing_steps``); the summary's ``timing`` then holds the measured cost and
    ``timing.json`` compares it with the estimate (:func:`srmyade.run.estimate.compare_timing`).

    Returns
    -------
    (Path, dict)
        Run directory and the parsed ``summary.json`` (``{}`` when not run).

    Raises
    ------
    InputError
        Bad sample / variant / stress; YadeError and subclasses from the runner
        (DivergenceError when the run diverged: its summary and last checkpoint stay).
    """
    threads = threads or cfg.dst.threads
    mpi = cfg.dst.mpi_ranks if mpi is None else mpi
    check_timestep_rule(cfg.dst, mpi)
    if time_steps and mpi:
        raise InputError(f"--time-steps times a serial run; this one asks for {mpi} MPI ranks "
                         "(--mpi / dst.mpi_ranks): use --mpi 0")
    run_dir = export_dst(sample_dir, out_dir, variant=variant, normal_stress_kpa=normal_stress_kpa,
                         cfg=cfg, threads=threads, mpi=mpi)
    est = read_estimate(run_dir) or estimate_run(run_dir, threads=threads)
    print(format_estimate(est), flush=True)
    if est["n_balls"] < 50000:
        print(format_paper_scale(threads), flush=True)
    if time_steps:
        if int(time_steps) < 1:
            raise InputError(f"--time-steps {time_steps}: must be a positive number of steps")
        spec = read_spec(run_dir)
        spec["numerics"]["timing_steps"] = int(time_steps)
        write_json(run_dir / "spec.json", spec)
    if not run:
        return run_dir, {}
    summary = _runner(mpi)(run_dir, "run_dst.py", threads=threads, timeout_s=cfg.dst.timeout_s,
                           show_progress=show_progress)
    if time_steps and summary.get("status") == "timed":
        cmp_ = compare_timing(est, summary["timing"])
        write_json(run_dir / "timing.json", cmp_)
        print(format_timing(cmp_), flush=True)
    return run_dir, summary


def resume_dst(run_dir: str | Path, *, threads: int | None = None, timeout_s: float | None = None,
               show_progress: bool = True, mpi: int | None = None) -> dict:
    """Continue a killed DST run from ``checkpoint.yade.gz`` + ``checkpoint.json``.

    ``mpi`` worker ranks resume under MPI. Any checkpoint resumes either way: a serial one
    (``O.save``) or one written under MPI (a replay of the start scene,
    ``checkpoint_replay_<step>_r<rank>.pkl``; docs/yade.md, *Checkpoint / resume under MPI*).

    Raises
    ------
    InputError
        Not a run directory, or no checkpoint yet.
    """
    run_dir = Path(run_dir)
    spec = read_spec(run_dir)
    if mpi and spec["numerics"].get("timestep_rule", "pwave") == "stiffness":
        raise InputError(f"{run_dir} runs with dst.timestep_rule stiffness, which is serial only: "
                         "resume it with --mpi 0")
    if mpi and (spec.get("clumps") or {}).get("buried_file"):
        raise InputError(f"{run_dir} left its buried clump members out (dst.skip_buried_members), which runs "
                         "serial only: resume it with --mpi 0, or export it again under MPI")
    if not (run_dir / "checkpoint.json").is_file():
        raise InputError(f"{run_dir} has no checkpoint.json: the run never reached a checkpoint; "
                         "start it again with `srmyade run dst`")
    threads = threads or int(spec.get("threads", 2))
    return _runner(mpi)(run_dir, "run_dst.py", threads=threads, timeout_s=timeout_s,
                        show_progress=show_progress, args=["--resume"], log_name="yade_resume.log")


def run_ucs(sample_dir: str | Path, out_dir: str | Path, *, cfg: Config, block: int | None = None,
            variant: str = "fractured", rate_m_s: float = 0.05, max_strain: float = 0.1,
            threads: int | None = None, run: bool = True, show_progress: bool = True) -> tuple[Path, dict]:
    """Export and run a single-block compression test (Fig. 15b-d)."""
    threads = threads or cfg.dst.threads
    run_dir = export_ucs(sample_dir, out_dir, cfg=cfg, block=block, variant=variant,
                         rate_m_s=rate_m_s, max_strain=max_strain, threads=threads)
    if not run:
        return run_dir, {}
    return run_dir, _runner()(run_dir, "run_ucs.py", threads=threads, timeout_s=cfg.dst.timeout_s,
                              show_progress=show_progress)
