"""One DST across several processes: ``mpiexec -n N+1 yade -n -x run_dst.py`` (YADE's ``yade.mpy``).

``N`` worker ranks hold the balls (x-slabs, blocks never cut), rank 0 the box; the YADE side is
``yade_scripts/srm_mpi.py`` and docs/yade.md (*MPI*). This module checks that Debian's MPI
pieces are there, builds the launcher and runs it through :func:`yade_runner.run_yade` (same
log, progress, timeout and error mapping as a serial run).
"""
from __future__ import annotations

import os
import shutil
import stat
import subprocess
import threading
from importlib import resources
from pathlib import Path

from srmyade.errors import YadeNotFound

__all__ = ["check_mpi", "mpi_env", "write_launcher", "run_yade_mpi", "runner_for", "MPI_PACKAGES"]

MPI_PACKAGES = "python3-mpi4py openmpi-bin"
_ENV_LOCK = threading.Lock()


def check_mpi(yade_exe: str) -> str:
    """Return the ``mpiexec`` path after checking YADE's Python imports ``mpi4py``.

    Raises
    ------
    YadeNotFound
        ``mpiexec`` or ``mpi4py`` missing, naming the Debian packages.
    """
    mpiexec = shutil.which("mpiexec")
    if not mpiexec:
        raise YadeNotFound(f"mpiexec not found: install Debian's MPI with `apt-get install "
                           f"{MPI_PACKAGES}` (or run without --mpi)")
    python = "/usr/bin/python3"
    head = Path(yade_exe).read_text(errors="replace").splitlines()[:1] if Path(yade_exe).is_file() else []
    if head and head[0].startswith("#!"):
        python = head[0][2:].strip().split()[0]
    try:
        ok = subprocess.run([python, "-c", "import mpi4py"], capture_output=True,
                            timeout=60).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        ok = False
    if not ok:
        raise YadeNotFound(f"mpi4py is not importable by YADE's Python ({python}): "
                           f"`apt-get install {MPI_PACKAGES}` (or run without --mpi)")
    return mpiexec


def mpi_env() -> dict:
    """Environment Debian's OpenMPI needs: as root it refuses to start without the two
    ``OMPI_ALLOW_RUN_AS_ROOT*`` variables. A rank waiting in a barrier yields its core
    (``mpi_yield_when_idle``) instead of spinning on it: with more processes than cores (a
    laptop, this machine) a spinning rank steals the time of the rank everyone waits for."""
    env = {"OMPI_MCA_rmaps_base_oversubscribe": "1", "OMPI_MCA_mpi_yield_when_idle": "1"}
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    return env


def write_launcher(run_dir: Path, ranks: int, yade_exe: str, mpiexec: str) -> Path:
    """Write ``run_dir/mpiyade.sh``: ``mpiexec [--oversubscribe] -n ranks+1 yade "$@"``.

    ``--oversubscribe`` is added when the processes outnumber the cores (a laptop, this
    2-core machine); on a cluster allocation mpiexec places them itself.
    """
    n = int(ranks) + 1
    over = " --oversubscribe" if n > (os.cpu_count() or 1) else ""
    path = Path(run_dir) / "mpiyade.sh"
    path.write_text(f"#!/bin/sh\n# srmyade --mpi {ranks}: {ranks} worker ranks + rank 0 (box)\n"
                    f"exec {mpiexec}{over} -n {n} {yade_exe} \"$@\"\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return path


def run_yade_mpi(run_dir: str | Path, ranks: int, **kwargs) -> dict:
    """Run ``run_dst.py`` of ``run_dir`` on ``ranks`` worker ranks (``ranks + 1`` processes).

    Keyword arguments go to :func:`srmyade.run.yade_runner.run_yade` (``threads`` is the
    OpenMP threads per rank, normally 1).

    Raises
    ------
    ValueError
        ``ranks < 1``.
    YadeNotFound
        yade, mpiexec or mpi4py missing.
    """
    from srmyade.run.yade_runner import find_yade, run_yade

    if int(ranks) < 1:
        raise ValueError(f"mpi ranks = {ranks}: must be >= 1 (or 0/None for a serial run)")
    run_dir = Path(run_dir).resolve()
    exe = find_yade()
    with resources.as_file(resources.files("srmyade.yade_scripts").joinpath("srm_mpi.py")) as f:
        shutil.copyfile(f, run_dir / "srm_mpi.py")  # the rank-aware helpers beside run_dst.py
    launcher = write_launcher(run_dir, int(ranks), exe, check_mpi(exe))
    env = dict(kwargs.pop("env", None) or {}, **mpi_env())
    with _ENV_LOCK:  # run_yade takes its executable from $SRMYADE_YADE
        old = os.environ.get("SRMYADE_YADE")
        os.environ["SRMYADE_YADE"] = str(launcher)
        try:
            return run_yade(run_dir, "run_dst.py", env=env, **kwargs)
        finally:
            if old is None:
                os.environ.pop("SRMYADE_YADE", None)
            else:
                os.environ["SRMYADE_YADE"] = old


def runner_for(mpi: int | None = None):
    """The runner of one DST: ``run_yade`` (serial / OpenMP), or with ``mpi`` worker ranks the
    ``mpiexec`` launcher :func:`run_yade_mpi`. Both take ``(run_dir, script, **kwargs)``.

    Parameters
    ----------
    mpi : int, optional
        Worker ranks; ``0``/``None`` = serial.
    """
    if mpi:
        return lambda run_dir, script, **kw: run_yade_mpi(run_dir, int(mpi), **kw)
    from srmyade.run.yade_runner import run_yade  # subprocess, log, progress, timeout
    return run_yade
