"""``bvq experiment --scheduler`` on a real Dask cluster: a scheduler and workers started with the
``dask`` CLI on the loopback interface (free ports, one thread each, killed at the end; no mocks).

A cluster run writes a local run's bytes, resumes from the cache when interrupted, loses nothing
when a worker is killed mid-run, and refuses a bad cluster in one line before touching its output.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from helpers import TINY, InlineExecutor, one_line_error
from toolchain import require, require_module

import bvq
from bvq.cli import main
from bvq.errors import BvqError
from bvq.experiments.config import load_plan
from bvq.experiments.experiment import OUTPUTS, run_experiment

#: the command every run here records in its figures' titles (run from a folder beside tiny.toml)
ARGS = ["--config", "../tiny.toml", "-o", "results"]
CMD = "bvq experiment " + " ".join(ARGS)
HOST_TIMING = ("report.md", "timing.csv", "table2_timing.csv")  #: the outputs that hold host timing
pytestmark = pytest.mark.xdist_group("cluster")  # one worker runs the local study once


@pytest.fixture(autouse=True)
def _needs_dask():
    require_module("distributed", "cluster")
    require("dask", "bvq")


class Cluster:
    """A ``dask scheduler`` and ``dask worker`` processes, each in a folder of its own (so nothing
    sees the test's working directory)."""

    def __init__(self, root: Path):
        self.root = root
        self.procs: dict[str, subprocess.Popen] = {}
        info = root / "scheduler.json"
        self._spawn("scheduler", ["dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                  "--scheduler-file", str(info)])
        self.address = _poll(lambda: json.loads(info.read_text())["address"], self.procs["scheduler"])

    def _spawn(self, name: str, argv: list[str], env: dict | None = None) -> subprocess.Popen:
        where = self.root / name
        where.mkdir(parents=True)
        log = open(where / "log.txt", "w")
        self.procs[name] = subprocess.Popen(argv, cwd=where, stdout=log, stderr=subprocess.STDOUT, env=env)
        log.close()
        return self.procs[name]

    def add_worker(self, name: str, env: dict | None = None) -> subprocess.Popen:
        return self._spawn(name, ["dask", "worker", self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                  "--host", "127.0.0.1", "--name", name, "--local-directory", "scratch"], env)

    def client(self):
        from distributed import Client

        return Client(self.address, timeout=20, set_as_default=False)

    def workers(self, n: int) -> dict[str, str]:
        """Wait for ``n`` workers; returns name -> address."""
        with self.client() as c:
            c.wait_for_workers(n, timeout=60)
            return {w["name"]: a for a, w in c.scheduler_info()["workers"].items()}

    def close(self) -> None:
        for p in reversed(list(self.procs.values())):
            p.kill()
            p.wait()


def _poll(read, proc: subprocess.Popen, limit_s: float = 60.0):
    """``read()``'s value once it stops raising, while ``proc`` lives."""
    end = time.monotonic() + limit_s
    while True:
        try:
            return read()
        except (OSError, ValueError, KeyError):
            if proc.poll() is not None or time.monotonic() > end:
                raise
            time.sleep(0.05)


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(tmp_path / "cluster")
    yield c
    c.close()


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> Path:
    """The plan run locally, as a user would: ``bvq experiment`` in a process of its own."""
    base = tmp_path_factory.mktemp("local")
    (base / "tiny.toml").write_text(TINY)
    (base / "run").mkdir()
    r = subprocess.run(["bvq", "experiment", *ARGS], cwd=base / "run", capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return base / "run" / "results"


def _plan(tmp_path: Path):
    """The tiny plan, in ``tmp_path``, and the folder (beside it) a run writes ``results`` in."""
    (tmp_path / "tiny.toml").write_text(TINY)
    (tmp_path / "run").mkdir()
    return load_plan(tmp_path / "tiny.toml"), tmp_path / "run"


def _assert_same_as_local(out: Path, local: Path) -> None:
    for name in OUTPUTS:
        if name not in HOST_TIMING:
            assert (out / name).read_bytes() == (local / name).read_bytes(), name


class Stop(Exception):
    """Interrupts a run from its progress callback."""


def test_an_interrupted_cluster_run_resumes_and_writes_the_local_bytes(cluster, local, tmp_path, monkeypatch):
    cluster.add_worker("a")
    cluster.add_worker("b")
    cluster.workers(2)
    plan, run = _plan(tmp_path)

    def stop_after_10(done, total):
        if done >= 10:
            raise Stop

    with pytest.raises(Stop):
        run_experiment(plan, run / "results", scheduler=cluster.address, on_progress=stop_after_10, command=CMD)
    assert len(list((run / "results" / "cache").rglob("*.json"))) == 10
    assert not (run / "results" / "report.md").exists()
    # the rerun, from the command line with its progress bar, in another working directory
    monkeypatch.chdir(run)
    monkeypatch.setattr(sys, "argv", ["bvq", "experiment", *ARGS, "--scheduler", cluster.address])
    r = CliRunner().invoke(main, sys.argv[1:])
    assert r.exit_code == 0, r.output
    assert "129 trials planned: 102 jobs run, 10 from the cache" in r.stdout, r.stdout
    _assert_same_as_local(run / "results", local)


def test_a_worker_killed_mid_run_costs_no_result(cluster, local, tmp_path):
    cluster.add_worker("stays")
    victim = cluster.add_worker("victim")
    address = cluster.workers(2)["victim"]
    plan, run = _plan(tmp_path)
    killed: list[int] = []
    with cluster.client() as watch:
        def kill_while_it_works(done, total):
            if not killed and done >= 20 and watch.processing(workers=[address])[address]:
                victim.kill()  # SIGKILL: the machine is gone, tasks and all
                victim.wait()
                killed.append(done)

        info = run_experiment(plan, run / "results", scheduler=cluster.address, on_progress=kill_while_it_works,
                              command=CMD)
        assert killed and killed[0] < info["ran"]
        assert list(watch.scheduler_info()["workers"]) == [cluster.workers(1)["stays"]]
    assert info["ran"] == 112 and info["cached"] == 0
    _assert_same_as_local(run / "results", local)
    rerun = InlineExecutor()  # nothing is missing from the cache either
    assert run_experiment(plan, run / "results", executor=rerun, command=CMD)["cached"] == 112
    assert rerun.submitted == 0


def test_a_task_on_a_worker_with_other_code_fails(cluster):
    from bvq.experiments import cluster as cl
    from bvq.experiments import trials as tr

    cluster.add_worker("a")
    address = cluster.workers(1)["a"]
    other = {**cl.fingerprint(), "source": "0" * 16}
    spec = tr.trial_spec("astar", tr.sim_dict("static"), 1, 1, None, {})
    with cluster.client() as c:
        assert "metrics" in c.submit(cl.run_checked, cl.fingerprint(), tr.run, spec).result()
        with pytest.raises(BvqError, match=re.escape(f"worker {address} runs bvq {bvq.__version__}, source ")):
            c.submit(cl.run_checked, other, tr.run, spec).result()


def _bvq_fails(args: list[str], cwd: Path, env: dict | None = None) -> str:
    """Run ``bvq experiment`` in a process of its own: it must end with one line on stderr
    (Dask's own logging included), exit 2 and leave no output folder."""
    r = subprocess.run(["bvq", "experiment", *args], cwd=cwd, capture_output=True, text=True, timeout=120, env=env)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("bvq: error: "), r.stderr
    assert not (cwd / "results").exists()
    return lines[0]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("listening", [False, True], ids=["nothing-listens", "not-dask-listens"])
def test_an_unreachable_scheduler_is_one_line(tmp_path, listening):
    with socket.socket() as s:  # a server that accepts and never answers hung Dask's own client
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1] if listening else _free_port()
        s.listen()
        t = time.monotonic()
        line = _bvq_fails(["--quick", "--scheduler", f"tcp://127.0.0.1:{port}", "--scheduler-timeout", "1"], tmp_path)
    assert f"tcp://127.0.0.1:{port}: no Dask scheduler answered within 1 s" in line
    assert time.monotonic() - t < 30


def test_a_cluster_without_workers_is_one_line(cluster, tmp_path):
    line = _bvq_fails(["--quick", "--scheduler", cluster.address, "--scheduler-timeout", "1"], tmp_path)
    assert f"scheduler {cluster.address} has no workers (waited 1 s)" in line


def _copy_bvq(folder: Path) -> dict:
    """A copy of this bvq's package in ``folder``; returns the environment that imports it."""
    shutil.copytree(Path(bvq.__file__).parent, folder / "bvq", ignore=shutil.ignore_patterns("__pycache__"))
    return {**os.environ, "PYTHONPATH": str(folder)}


def _touch(path: Path) -> None:
    path.write_text(path.read_text() + "\n")


def test_a_worker_with_another_bvq_is_named(cluster, tmp_path):
    env = _copy_bvq(tmp_path / "other")
    init = tmp_path / "other" / "bvq" / "__init__.py"
    init.write_text(init.read_text().replace(f'"{bvq.__version__}"', '"9.9.9"'))
    cluster.add_worker("old", env=env)
    address = cluster.workers(1)["old"]
    line = _bvq_fails(["--quick", "--scheduler", cluster.address], tmp_path)
    assert f"worker {address} runs bvq 9.9.9, source " in line
    assert f"this machine runs bvq {bvq.__version__}, source " in line


def test_a_worker_left_running_while_bvq_changed_is_refused(cluster, tmp_path):
    from bvq.experiments.cluster import loaded_fingerprint

    env = _copy_bvq(tmp_path / "tree")  # the worker and the command share this tree
    cluster.add_worker("stale", env=env)
    address = cluster.workers(1)["stale"]
    with cluster.client() as c:
        loaded = c.run(loaded_fingerprint)[address]["source"]  # the worker has run this bvq
    _touch(tmp_path / "tree" / "bvq" / "sim" / "world.py")  # then the files change (a git pull)
    line = _bvq_fails(["--quick", "--scheduler", cluster.address], tmp_path, env)
    assert f"worker {address} runs bvq {bvq.__version__}, source {loaded}; this machine runs bvq " in line
    assert line.count("source ") == 2 and f"source {loaded}:" not in line


@pytest.mark.parametrize("address", ["tcp://127.0.0.1", "127.0.0.1:99999", "http://127.0.0.1:8786", "tcp//h:1", ""])
def test_a_malformed_address_is_one_line(tmp_path, address):
    out = tmp_path / "results"
    r = CliRunner().invoke(main, ["experiment", "--quick", "-o", str(out), "--scheduler", address])
    assert "not an address like tcp://HOST:PORT" in one_line_error(r)
    assert not out.exists()


def test_without_distributed_a_cluster_run_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # what `import distributed` sees when it is missing
    out = tmp_path / "results"
    r = CliRunner().invoke(main, ["experiment", "--quick", "-o", str(out), "--scheduler", "tcp://h:1"])
    assert "needs the distributed package" in one_line_error(r)
    assert not out.exists()


def test_scheduler_with_jobs_is_one_line(tmp_path):
    out = tmp_path / "results"
    r = CliRunner().invoke(main, ["experiment", "--quick", "-o", str(out), "-j", "2", "--scheduler", "tcp://h:1"])
    assert "leave out --jobs" in one_line_error(r)
    assert not out.exists()


def test_the_figures_leave_out_where_the_run_ran():
    from bvq.cli.experiment_cmd import recorded_command

    args = ["--quick", "--scheduler", "tcp://h:1", "--scheduler-timeout=3", "-o", "my results",
            "--scheduler-timeout", "2", "--scheduler=tls://h:2"]
    assert recorded_command(args) == "bvq experiment --quick -o 'my results'"


def test_the_source_hash_sees_any_change(tmp_path):
    from bvq.experiments.cluster import source_hash

    root = Path(bvq.__file__).parent
    _copy_bvq(tmp_path)
    assert source_hash(tmp_path / "bvq") == source_hash(root)
    _touch(tmp_path / "bvq" / "sim" / "world.py")
    assert source_hash(tmp_path / "bvq") != source_hash(root)
