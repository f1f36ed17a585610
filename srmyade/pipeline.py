"""The generate-then-run pipeline: every stage of a config, skipping what has not changed.

Stages, in data-flow order (ARCHITECTURE.md)::

    ct -> library -> generate -> sample -> runs/<variant>_<stress>kpa -> report

Each stage writes under ``OUT/<stage>/`` and is recorded in ``OUT/pipeline.json`` with the
content hash of its inputs (its config sections, its upstream stages' hashes and, for files,
their bytes). A stage whose input hash is unchanged and whose outputs exist is skipped, so a
re-run after a crash or a config change redoes only what is needed; ``force`` redoes stages.
The DST runs are independent: they run in a local thread pool (each run is a YADE
subprocess) or on a Dask ``distributed`` cluster (each task = one run directory).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from srmyade.config import Config, config_hash
from srmyade.errors import SrmyadeError
from srmyade.pack.stages import cpu_seconds
from srmyade.progress import get_logger, progress_disabled
from srmyade.provenance import provenance, write_json
from srmyade.run.estimate import format_estimate, read_estimate

__all__ = ["run_pipeline", "STAGES", "run_key", "file_hash", "run_dst_batch", "stage_table"]

STAGES = ("ct", "library", "generate", "sample", "runs", "report")
_log = get_logger("pipeline")


def file_hash(path: str | Path) -> str:
    """SHA-256 (16 hex digits) of a file's bytes, or of every file below a folder."""
    path = Path(path)
    h = hashlib.sha256()
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    for p in files:
        h.update(p.name.encode())
        with open(p, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()[:16]


def run_key(variant: str, stress_kpa: float) -> str:
    """Run directory name ``<variant>_<stress>kpa`` (``fractured_100kpa``)."""
    return f"{variant}_{stress_kpa:g}kpa"


class _Ledger:
    """``pipeline.json``: per stage the input hash, status, wall and CPU time and outputs."""

    def __init__(self, out: Path, cfg: Config, force: Iterable[str]):
        self.out = out
        self.path = out / "pipeline.json"
        self.cfg = cfg
        self.force = set(force)
        old = {}
        if self.path.exists():
            try:
                old = json.loads(self.path.read_text()).get("stages", {})
            except json.JSONDecodeError:
                old = {}
        self.old: dict[str, dict] = old
        self.stages: dict[str, dict] = {}

    def stage(self, name: str, inputs: Any, outputs: list[Path], fn: Callable[[], Any], *,
              valid: Callable[[], bool] | None = None, forced: bool = False) -> tuple[str, Any]:
        """Run ``fn`` unless its input hash and outputs are unchanged; return (hash, result).

        ``valid`` adds a check of the existing outputs (e.g. a run finished ``ok``).
        """
        h = config_hash(inputs)
        prev = self.old.get(name, {})
        forced = forced or name in self.force
        done = all(p.exists() for p in outputs) and (valid() if valid else True)
        if not forced and prev.get("input_hash") == h and done \
                and prev.get("status") in ("run", "skipped"):
            self.stages[name] = dict(prev, status="skipped", wall_time_s=0.0, cpu_time_s=0.0)
            _log.info("stage %s unchanged (hash %s): skipped", name, h)
            self.save()
            return h, None
        t0, c0 = time.monotonic(), cpu_seconds()
        result = fn()
        self.stages[name] = {"status": "run", "input_hash": h,
                             "wall_time_s": round(time.monotonic() - t0, 2),
                             "cpu_time_s": round(cpu_seconds() - c0, 2),
                             "outputs": [str(p.relative_to(self.out)) for p in outputs]}
        self.save()
        return h, result

    def save(self) -> None:
        stages = dict(self.old)
        stages.update(self.stages)
        write_json(self.path, provenance(self.cfg, stages=stages))


def _library_source(cfg: Config, ct_dir: Path | None) -> str:
    lib = cfg.sh.library
    if lib.startswith("ct") and ct_dir is None:
        raise SrmyadeError(f"sh.library = {lib!r} needs a CT scan (ct.scan) or the demo phantom")
    return lib


def _build_library(cfg: Config, ct_dir: Path | None, out: Path):
    """Library from CT meshes (``ct``), a file, the builtin set, or ``ct+builtin:vcctl``."""
    from srmyade import sh

    parts = cfg.sh.library.split("+")
    libs = []
    for part in parts:
        if part == "ct":
            meshes = sorted((ct_dir / "blocks").glob("*.stl"))
            if not meshes:
                raise SrmyadeError(f"no block meshes in {ct_dir / 'blocks'}: the CT stage found no blocks")
            libs.append(sh.fit_library(meshes, degree=cfg.sh.degree))
        else:
            libs.append(sh.load_library(part))
    lib = libs[0] if len(libs) == 1 else sh.merge_libraries(libs, degree=cfg.sh.degree)
    lib.save(out / "library.npz")
    return lib


def run_dst_batch(run_dirs: list[Path], *, jobs: int = 1, threads: int = 2,
                  scheduler: str | None = None, timeout_s: float | None = None,
                  show_progress: bool = True, mpi: int = 0) -> dict[str, dict]:
    """Run exported DST run directories in parallel; a failed run does not stop the others.

    Parameters
    ----------
    run_dirs : list of Path
        Exported run directories (each holds ``run_dst.py``).
    jobs : int
        Runs at once in the local pool.
    threads : int
        ``yade -j`` per run.
    scheduler : str, optional
        Address of a Dask ``distributed`` scheduler (``tcp://host:port``); each task runs one
        run directory on a worker, which must see the same file system; the summaries are
        gathered back.
    timeout_s : float, optional
        Per-run wall-time limit.
    show_progress : bool
        Live progress (:class:`~srmyade.run.batch_progress.BatchProgress`): one line per run
        with shear displacement, τ now and ETA, plus the batch ETA; off with ``-q``.
    mpi : int
        MPI worker ranks of each run (``cfg.dst.mpi_ranks``; 0 = serial): every run is
        ``mpiexec -n mpi+1 yade`` (:func:`srmyade.run.mpi.run_yade_mpi`), locally or on a Dask
        worker; give such a batch ``jobs`` x (mpi + 1) cores.

    Returns
    -------
    dict
        Run directory name (``parent/name`` where two share a name) -> summary (with
        ``status`` and, for failures, ``error`` holding the message and log tail).
    """
    names = _run_names(run_dirs)
    if scheduler:
        try:
            from distributed import Client
        except ImportError as exc:
            raise SrmyadeError("--scheduler needs dask distributed: pip install 'srmyade[cluster]'") from exc
        with Client(scheduler) as client:
            futures = client.map(_run_one, [str(d) for d in run_dirs], threads=threads,
                                 timeout_s=timeout_s, show_progress=False, mpi=mpi, pure=False)
            results = client.gather(futures)
    else:
        from srmyade.run.batch_progress import BatchProgress

        with BatchProgress(names, jobs=jobs, enabled=show_progress and not progress_disabled()) as bp:
            def one(item: tuple[str, Path]) -> dict:
                name, d = item
                bp.start(name)
                res = _run_one(str(d), threads=threads, timeout_s=timeout_s, show_progress=False,
                               on_progress=lambda f, msg: bp.update(name, f, msg), mpi=mpi)
                bp.finish(name, str(res.get("status", "?")))
                return res

            with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
                results = list(pool.map(one, zip(names, [Path(d) for d in run_dirs])))
    return dict(zip(names, results))


def _run_names(run_dirs: list[Path]) -> list[str]:
    """Run directory names, with the parent folder added where two runs share a name."""
    base = [Path(d).name for d in run_dirs]
    return [b if base.count(b) == 1 else f"{Path(d).parent.name}/{b}" for b, d in zip(base, run_dirs)]


def _run_one(run_dir: str, *, threads: int, timeout_s: float | None, show_progress: bool,
             on_progress: Callable[[float, str], None] | None = None, mpi: int = 0) -> dict:
    """Run one directory (serially, or on ``mpi`` MPI worker ranks); never raise (failures
    come back as a summary with the error)."""
    from srmyade.run.mpi import runner_for

    try:
        return runner_for(mpi)(run_dir, "run_dst.py", threads=threads, timeout_s=timeout_s,
                               show_progress=show_progress, on_progress=on_progress)
    except Exception as exc:  # reported per run; the batch goes on
        status = "diverged" if type(exc).__name__ == "DivergenceError" else "failed"
        return {"status": status, "error": str(exc), "run_dir": run_dir}


def run_pipeline(cfg: Config, out: str | Path, *, force: Iterable[str] = (), jobs: int | None = None,
                 scheduler: str | None = None, scan: str | Path | None = None,
                 phantom: bool = False, echo: Callable[[str], None] = print) -> dict:
    """Run every stage of ``cfg`` under ``out``; skip stages whose inputs are unchanged.

    Parameters
    ----------
    cfg : Config
        Validated configuration.
    out : path
        Output folder (laid out by stage: ``ct/``, ``library/``, ``generate/``, ``sample/``,
        ``runs/<variant>_<stress>kpa/``, ``report/``, ``pipeline.json``).
    force : iterable of str
        Stages to redo even if unchanged (names of :data:`STAGES`, or a run key).
    jobs : int, optional
        DST runs at once (default ``cfg.dst.jobs``).
    scheduler : str, optional
        Dask scheduler address for the DST runs.
    scan : path, optional
        CT scan (overrides ``cfg.ct.scan``).
    phantom : bool
        Make the demo CT phantom when no scan is given.
    echo : callable
        Where stage messages go.

    Returns
    -------
    dict
        The ``pipeline.json`` stages plus ``report`` (path) and ``runs`` (summaries).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bad = set(force) - set(STAGES) - {run_key(v, s) for v in cfg.dst.variants
                                      for s in cfg.dst.normal_stresses_kpa}
    if bad:
        raise SrmyadeError(f"--force {sorted(bad)[0]}: not a stage; stages are {', '.join(STAGES)}")
    ledger = _Ledger(out, cfg, force)
    from srmyade.run.export import check_timestep_rule

    check_timestep_rule(cfg.dst, cfg.dst.mpi_ranks)  # before hours of earlier stages
    seed = cfg.seed
    scan = scan or cfg.ct.scan

    # ---------------------------------------------------------------- ct
    ct_dir: Path | None = None
    ct_hash = None
    if scan or phantom:
        from srmyade import ct

        ct_dir = out / "ct"
        src_hash = file_hash(scan) if scan else "phantom"

        def do_ct():
            echo("[ct] segmenting " + (str(scan) if scan else "the demo CT phantom"))
            if scan:
                return ct.segment_to_dir(scan, ct_dir, cfg=cfg.ct)
            ph = cfg.ct.phantom
            vol, spacing, _truth = ct.make_phantom(
                seed=ph.seed, n_blocks=ph.n_blocks, size_range_mm=tuple(ph.size_range_mm),
                fracture_min_block_mm=ph.fracture_min_block_mm)
            return ct.segment_to_dir((vol, spacing), ct_dir, cfg=cfg.ct)

        ct_hash, _ = ledger.stage("ct", {"ct": cfg.ct, "scan": src_hash, "seed": seed},
                                  [ct_dir / "blocks.csv", ct_dir / "ct_summary.json"], do_ct)
    # ---------------------------------------------------------------- library, generate
    # a soil-only box (sample.kind soil, docs/pack.md §6) has no blocks: both stages are skipped
    gen_hash, generated = None, None
    if cfg.sample.kind == "soil":
        echo("[library] [generate] skipped: sample.kind soil (no blocks)")
    else:
        lib_dir = out / "library"
        lib_src = _library_source(cfg, ct_dir)
        lib_inputs = {"sh": cfg.sh, "ct": ct_hash if "ct" in lib_src else None,
                      "file": file_hash(p) if (p := Path(lib_src)).exists() else lib_src}

        def do_library():
            echo(f"[library] {lib_src} at degree {cfg.sh.degree}")
            return _build_library(cfg, ct_dir, lib_dir)

        lib_hash, library = ledger.stage("library", lib_inputs, [lib_dir / "library.npz"], do_library)
        # ---------------------------------------------------------------- generate
        gen_dir = out / "generate"
        gen_inputs = {k: getattr(cfg, k) for k in ("generation", "bounds", "fractures", "box", "morphology")}
        gen_inputs.update(degree=cfg.sh.degree, seed=seed, library=lib_hash)

        def do_generate():
            from srmyade import generate, sh

            lib = library if library is not None else sh.load_library(lib_dir / "library.npz")
            echo(f"[generate] blocks and fractures for {len(cfg.generation.gradation)} size classes")
            return generate.generate(cfg, lib, gen_dir, seed=seed)

        gen_hash, generated = ledger.stage("generate", gen_inputs, [gen_dir / "generated.npz"], do_generate)
    # ---------------------------------------------------------------- sample
    smp_dir = out / "sample"
    smp_inputs = {k: getattr(cfg, k) for k in ("block_balls", "soil", "sample", "box", "materials")}
    smp_inputs.update(seed=seed, generate=gen_hash)

    def do_sample():
        from srmyade import generate, pack

        if cfg.sample.kind == "soil":  # a soil-only box: no generated blocks
            gen = None
        else:
            gen = generated if generated is not None else generate.load_generated(gen_dir / "generated.npz")
        echo("[sample] ball models and assembly in the shear box")
        from srmyade.run.balance import balance_sample

        return pack.build_sample(cfg, gen, smp_dir, seed=seed,
                                 balance=balance_sample if cfg.sample.balance else None)

    smp_hash, _ = ledger.stage("sample", smp_inputs, [smp_dir / "sample.npz"], do_sample)
    # ---------------------------------------------------------------- runs
    from srmyade.run import export_dst

    runs_dir = out / "runs"
    run_inputs = {"dst": dataclasses.replace(cfg.dst, jobs=1), "materials": cfg.materials,
                  "box": cfg.box, "sample": smp_hash}
    todo: list[Path] = []
    keys = [(v, s) for v in cfg.dst.variants for s in cfg.dst.normal_stresses_kpa]
    run_hashes = {}
    for variant, stress in keys:
        key = run_key(variant, stress)
        rdir = runs_dir / key

        def do_export(rdir=rdir, variant=variant, stress=stress):
            if rdir.exists():
                shutil.rmtree(rdir)
            export_dst(smp_dir, rdir, variant=variant, normal_stress_kpa=stress, cfg=cfg)
            todo.append(rdir)

        h, _ = ledger.stage(f"runs/{key}", dict(run_inputs, variant=variant, stress=stress),
                            [rdir / "summary.json"], do_export, valid=lambda r=rdir: _run_ok(r),
                            forced="runs" in ledger.force or key in ledger.force)
        run_hashes[key] = h
    if todo:
        # longest runs first (the shear velocity grows with sqrt(sigma): low stresses take the most
        # steps), so that the last runs of the batch are the short ones and no core idles long
        todo.sort(key=lambda d: json.loads((d / "spec.json").read_text())["normal_stress_pa"])
        n_jobs = jobs or cfg.dst.jobs
        echo(f"[runs] {len(todo)} direct shear run(s), {n_jobs} at a time"
             + (f" on {scheduler}" if scheduler else "")
             + (f", each on {cfg.dst.mpi_ranks} MPI worker ranks" if cfg.dst.mpi_ranks else ""))
        for d in todo:
            est = read_estimate(d)
            if est is not None:
                echo(f"[runs] {d.name} {format_estimate(est)}")
        t0 = time.monotonic()
        results = run_dst_batch(todo, jobs=n_jobs, threads=cfg.dst.threads, scheduler=scheduler,
                                timeout_s=cfg.dst.timeout_s, mpi=cfg.dst.mpi_ranks)
        for name, res in results.items():
            entry = ledger.stages[f"runs/{name}"]
            entry["status"] = "run" if res.get("status") in ("ok", "stopped") else "failed"
            entry["run_status"] = res.get("status")
            entry["wall_time_s"] = round(res.get("wall_time_runner_s", time.monotonic() - t0), 2)
            # the ledger measured the export only; runs share the cores in parallel YADE
            # processes, so their CPU is not split per run
            entry.pop("cpu_time_s", None)
            if "error" in res:
                entry["error"] = res["error"][-2000:]
                echo(f"[runs] {name} FAILED: {res['error'].splitlines()[0]}")
        ledger.save()
    # ---------------------------------------------------------------- report
    rep_dir = out / "report"
    run_dirs = [runs_dir / run_key(v, s) for v, s in keys if (runs_dir / run_key(v, s) / "timeseries.csv").exists()]

    def do_report():
        from srmyade import post

        echo(f"[report] analysing {len(run_dirs)} run(s)")
        return post.analyze(run_dirs, rep_dir, cfg=cfg)

    if run_dirs:
        ledger.stage("report", {"runs": run_hashes, "n": [d.name for d in run_dirs]},
                     [rep_dir / "report.html"], do_report)
    stages = dict(ledger.old, **ledger.stages)
    return {"stages": stages, "report": str(rep_dir / "report.html"), "out": str(out)}


def _run_ok(rdir: Path) -> bool:
    p = rdir / "summary.json"
    if not p.exists():
        return False
    try:
        return json.loads(p.read_text()).get("status") in ("ok", "stopped")
    except json.JSONDecodeError:
        return False


def stage_table(result: dict) -> str:
    """A plain-text summary table of the stages of a pipeline result."""
    rows = [("stage", "status", "wall s")]
    for name, st in result["stages"].items():
        if isinstance(st, dict):
            rows.append((name, str(st.get("run_status") or st.get("status")), f"{st.get('wall_time_s', 0):.1f}"))
    w = [max(len(r[i]) for r in rows) for i in range(3)]
    return "\n".join(f"{a:<{w[0]}}  {b:<{w[1]}}  {c:>{w[2]}}" for a, b, c in rows)

