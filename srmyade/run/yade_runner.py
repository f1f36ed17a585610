"""Run a YADE script of a self-contained run directory as a subprocess.

The front-end and YADE (Debian's ``yade``, with its own ``/usr/bin/python3.11``) meet only
through files: the run directory holds the script, its ``spec.json`` and inputs; YADE writes
its outputs there. This module finds ``yade``, runs ``yade -n -j N -x SCRIPT`` inside the run
directory, tees everything YADE prints into ``yade.log``, turns progress lines into a
progress bar, enforces a timeout, and maps failures to clear exceptions carrying the log tail.

Progress protocol: a script prints ``SRMYADE_PROGRESS <fraction 0..1> <message>`` lines.
Divergence protocol: a script that detects a diverging simulation writes ``summary.json``
with ``"status": "diverged"`` and exits with code 3.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path

from srmyade.errors import DivergenceError, YadeError, YadeNotFound, YadeStopped, YadeTimeout
from srmyade.progress import get_logger, progress
from srmyade.yade_scripts import srm_contract as contract

__all__ = ["find_yade", "yade_version", "run_yade", "log_tail", "short_message", "DIVERGED_EXIT_CODE"]

DIVERGED_EXIT_CODE = contract.EXIT_DIVERGED
_log = get_logger("run")


def find_yade() -> str:
    """Return the ``yade`` executable: ``$SRMYADE_YADE`` if set, else ``yade`` on PATH.

    Raises
    ------
    YadeNotFound
        When neither exists, with the install command.
    """
    env = os.environ.get("SRMYADE_YADE")
    if env:
        path = shutil.which(env) or (env if Path(env).is_file() else None)
        if not path:
            raise YadeNotFound(f"SRMYADE_YADE={env!r} is not an executable; point it at yade "
                               "or unset it to use yade from PATH")
        return path
    path = shutil.which("yade")
    if not path:
        raise YadeNotFound("yade not found on PATH; install it with `apt-get install yade` "
                           "(Debian 12) or set SRMYADE_YADE to the executable")
    return path


def yade_version(exe: str | None = None, timeout_s: float = 60.0) -> str:
    """The YADE version string (e.g. ``"2023.02a"``)."""
    exe = exe or find_yade()
    try:
        out = subprocess.run([exe, "--version"], capture_output=True, text=True,
                             timeout=timeout_s).stdout
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise YadeError(f"could not run `{exe} --version`: {exc}") from exc
    m = re.search(r"Yade version:\s*(\S+)", out) or re.search(r"Yade\s+(\S+)", out)
    return m.group(1) if m else out.strip().splitlines()[0] if out.strip() else "unknown"


def log_tail(path: str | Path, n: int = 25) -> str:
    """Last ``n`` lines of a log file ('' if absent)."""
    try:
        with open(path, errors="replace") as fh:
            return "".join(deque(fh, maxlen=n))
    except OSError:
        return ""


def _read_summary(run_dir: Path) -> dict:
    p = run_dir / "summary.json"
    if not p.exists():
        return {}
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError:
        return {}



def short_message(message: str, width: int = 60) -> str:
    """A progress message cut to ``width`` characters at a word boundary, with "…" when cut (a
    number is never cut in two: "after step 801" stays whole or goes)."""
    message = " ".join(message.split())
    if len(message) <= width:
        return message
    cut = message[:width - 1]
    if message[width - 1] != " " and " " in cut:  # the last word is cut: drop it
        cut = cut[:cut.rindex(" ")]
    return cut.rstrip(" ,;:") + "…"


def run_yade(run_dir: str | Path, script: str = "run_dst.py", *, threads: int = 2,
             timeout_s: float | None = None, show_progress: bool = True,
             args: Sequence[str] = (), log_name: str = "yade.log",
             env: dict | None = None,
             on_progress: Callable[[float, str], None] | None = None) -> dict:
    """Run ``yade -n -j threads -x script [args]`` in ``run_dir``.

    Parameters
    ----------
    run_dir : path
        Self-contained run directory holding ``script``.
    script : str
        Script file name inside ``run_dir``.
    threads : int
        OpenMP threads (``-j``).
    timeout_s : float, optional
        Wall-time limit; the process group is killed when exceeded.
    show_progress : bool
        Show a progress bar driven by ``SRMYADE_PROGRESS`` lines.
    args : sequence of str
        Extra arguments passed to the script.
    log_name : str
        Log file written in ``run_dir`` (everything YADE prints).
    env : dict, optional
        Extra environment variables.
    on_progress : callable, optional
        Called with ``(fraction, message)`` for every progress line (batch progress display).

    Returns
    -------
    dict
        The parsed ``summary.json`` (empty if the script writes none) with ``returncode``,
        ``log`` (path) and ``wall_time_runner_s`` added.

    Raises
    ------
    YadeNotFound, YadeTimeout, YadeStopped, DivergenceError, YadeError
        Missing executable, timeout, a run stopped at its own wall budget (checkpoint left), a
        run reporting divergence, or any other failure; the
        message names the run directory and carries the log tail.
    """
    run_dir = Path(run_dir).resolve()
    if not (run_dir / script).is_file():
        raise YadeError(f"{run_dir / script} not found: export the run directory first "
                        "(srmyade run dst ... --no-run)")
    if threads < 1:
        raise ValueError(f"threads = {threads}: must be >= 1")
    exe = find_yade()
    cmd = [exe, "-n", f"-j{int(threads)}", "-x", script, *map(str, args)]
    log_path = run_dir / log_name
    full_env = dict(os.environ, PYTHONUNBUFFERED="1", OMP_NUM_THREADS=str(threads))
    full_env.pop("DISPLAY", None)
    if env:
        full_env.update({k: str(v) for k, v in env.items()})
    _log.info("running %s in %s", " ".join(cmd), run_dir)
    t0 = time.monotonic()
    bar = progress(total=1000, desc=f"yade {run_dir.name}", unit="‰") if show_progress else None
    state = {"done": 0}
    with open(log_path, "w") as log:
        log.write(f"# srmyade: {' '.join(cmd)}\n# cwd: {run_dir}\n")
        log.flush()
        try:
            proc = subprocess.Popen(cmd, cwd=run_dir, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    text=True, errors="replace", bufsize=1, env=full_env,
                                    start_new_session=True)
        except OSError as exc:
            raise YadeNotFound(f"could not start {exe}: {exc}") from exc

        def pump() -> None:
            assert proc.stdout is not None
            for line in proc.stdout:
                log.write(line)
                log.flush()
                parsed = contract.parse_progress(line)
                if parsed and (bar is not None or on_progress is not None):
                    frac, message = parsed
                    if on_progress is not None:
                        on_progress(frac, message)
                    if bar is None:
                        continue
                    step = int(frac * 1000) - state["done"]
                    if step > 0:
                        bar.update(step)
                        state["done"] += step
                    if message:
                        bar.set_postfix_str(short_message(message), refresh=False)

        reader = threading.Thread(target=pump, daemon=True)
        reader.start()
        timed_out = False
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            timed_out = True
            _kill_group(proc)
        except KeyboardInterrupt:
            _kill_group(proc)
            raise
        finally:
            reader.join(timeout=10)
            if bar is not None:
                bar.close()
    wall = time.monotonic() - t0
    rc = proc.returncode
    tail = log_tail(log_path)
    if timed_out:
        raise YadeTimeout(f"YADE run in {run_dir} exceeded its time limit of {timeout_s:g} s and "
                          f"was stopped; raise the timeout or resume from the last checkpoint. "
                          f"Log tail ({log_path}):\n{tail}")
    summary = _read_summary(run_dir)
    if rc == DIVERGED_EXIT_CODE or summary.get("status") == "diverged":
        raise DivergenceError(f"YADE run in {run_dir} diverged "
                              f"({summary.get('reason', 'see log')}); reduce the time step "
                              f"(dst.timestep_safety) or the shear velocity. Log tail ({log_path}):\n{tail}")
    if rc == contract.EXIT_STOPPED:
        raise YadeStopped(f"YADE run in {run_dir} stopped at its wall-time budget after step "
                          f"{summary.get('iterations_run', '?')} and left {summary.get('checkpoint', 'a checkpoint')}; "
                          f"run the same command again to resume. Log: {log_path}")
    if rc != 0:
        raise YadeError(f"YADE exited with code {rc} in {run_dir}. Log tail ({log_path}):\n{tail}")
    summary = dict(summary, returncode=rc, log=str(log_path), wall_time_runner_s=round(wall, 3))
    return summary


def _kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=5)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()
