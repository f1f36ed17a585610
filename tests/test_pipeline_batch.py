"""Parallel DST batches: local pool and Dask distributed; a failing run does not stop the others."""
from __future__ import annotations

import json

import pytest

from srmyade.pipeline import file_hash, run_dst_batch, run_key

OK_SCRIPT = '''
import json, time
from yade import O, utils
O.bodies.append(utils.sphere((0, 0, 0), 0.01))
O.dt = 1e-5
O.run(100, True)
json.dump({"status": "ok", "steps": O.iter, "tag": open("tag.txt").read()}, open("summary.json", "w"))
'''


def _make_runs(tmp_path, n, fail=()):
    dirs = []
    for i in range(n):
        d = tmp_path / f"run{i}"
        d.mkdir()
        (d / "tag.txt").write_text(f"run{i}")
        (d / "run_dst.py").write_text("raise RuntimeError('forced failure')\n" if i in fail else OK_SCRIPT)
        dirs.append(d)
    return dirs


@pytest.mark.yade
def test_local_pool_runs_all_and_reports_the_failure(tmp_path):
    dirs = _make_runs(tmp_path, 3, fail={1})
    res = run_dst_batch(dirs, jobs=2, threads=1, show_progress=False, timeout_s=300)
    assert set(res) == {"run0", "run1", "run2"}
    assert res["run0"]["status"] == "ok" and res["run0"]["tag"] == "run0" and res["run0"]["steps"] == 100
    assert res["run2"]["status"] == "ok" and res["run2"]["tag"] == "run2"
    assert res["run1"]["status"] == "failed" and "forced failure" in res["run1"]["error"]


@pytest.mark.yade
def test_dask_local_cluster_runs_through_the_scheduler(tmp_path):
    distributed = pytest.importorskip("distributed")
    dirs = _make_runs(tmp_path, 2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        res = run_dst_batch(dirs, threads=1, scheduler=cluster.scheduler_address, timeout_s=300)
    assert {k: v["tag"] for k, v in res.items()} == {"run0": "run0", "run1": "run1"}
    assert all(json.loads((d / "summary.json").read_text())["status"] == "ok" for d in dirs)


def test_run_key_and_file_hash(tmp_path):
    assert run_key("fractured", 100.0) == "fractured_100kpa"
    assert run_key("intact", 250.5) == "intact_250.5kpa"
    (tmp_path / "a").write_bytes(b"abc")
    h1 = file_hash(tmp_path / "a")
    (tmp_path / "a").write_bytes(b"abd")
    assert file_hash(tmp_path / "a") != h1


MPI_SCRIPT = '''
import json
from mpi4py import MPI
comm = MPI.COMM_WORLD
ranks = comm.gather(comm.rank, root=0)
if comm.rank == 0:
    json.dump({"status": "ok", "ranks": comm.size, "seen": ranks}, open("summary.json", "w"))
'''


@pytest.mark.yade
def test_batch_with_mpi_runs_each_directory_under_mpiexec(tmp_path):
    """``dst.mpi_ranks`` in a batch: every run directory is one ``mpiexec -n N+1 yade`` job."""
    from srmyade.errors import YadeNotFound
    from srmyade.run.mpi import check_mpi
    from srmyade.run.yade_runner import find_yade
    try:
        check_mpi(find_yade())
    except YadeNotFound:
        pytest.skip("MPI missing: apt-get install python3-mpi4py openmpi-bin")
    dirs = _make_runs(tmp_path, 2)
    for d in dirs:
        (d / "run_dst.py").write_text(MPI_SCRIPT)
    res = run_dst_batch(dirs, jobs=1, threads=1, show_progress=False, timeout_s=300, mpi=2)
    for name, d in zip(("run0", "run1"), dirs):
        assert res[name]["status"] == "ok" and res[name]["ranks"] == 3
        assert sorted(res[name]["seen"]) == [0, 1, 2]
        assert (d / "mpiyade.sh").is_file()
