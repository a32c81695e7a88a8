"""The Dask path of the executor, against a distributed.LocalCluster on loopback (in-process workers)."""

from __future__ import annotations

import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")

from studies import cli  # noqa: E402
from studies.dask_executor import TasksLost, run_on_dask  # noqa: E402
from studies.executor import run_tasks  # noqa: E402


def square_worker(task, report):  # noqa: ANN001, ANN201
    report(0.5)
    if task.get("fail"):
        raise RuntimeError("worker died")
    return [{"k": task["k"], "value": task["k"] ** 2}]


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as c:
        yield c


class _Bar:
    def __init__(self) -> None:
        self.seen = []

    def update(self, done: float) -> None:
        self.seen.append(done)


def test_results_stream_to_on_done(cluster):
    got, bar = [], _Bar()
    tasks = [{"k": k} for k in range(6)]
    run_on_dask(tasks, square_worker, lambda t, rows: got.extend(rows), scheduler=cluster.scheduler_address,
                weights=[1.0] * 6, bar=bar)
    assert sorted(r["value"] for r in got) == [k * k for k in range(6)]
    assert bar.seen[-1] == 6.0 and bar.seen == sorted(bar.seen)


def test_lost_task_keeps_the_others(cluster):
    got = []
    tasks = [{"k": k, "fail": k == 2} for k in range(4)]
    with pytest.raises(TasksLost, match="1 of 4"):
        run_on_dask(tasks, square_worker, lambda t, rows: got.extend(rows), scheduler=cluster.scheduler_address,
                    weights=None, bar=None)
    assert sorted(r["k"] for r in got) == [0, 1, 3]


def test_run_tasks_with_scheduler(cluster):
    got = []
    run_tasks([{"k": 3}], square_worker, lambda t, rows: got.extend(rows), scheduler=cluster.scheduler_address)
    assert got == [{"k": 3, "value": 9}]


def test_study_on_dask_matches_local_and_resumes(cluster, tmp_path, capsys):
    common = ["--n", "2,3", "--periods", "1", "--settle", "0", "--seeds", "1", "--seeds-pymunk", "1",
              "--only", "baseline,no_friction", "--engines", "pymunk", "--n-boot", "10"]
    local, remote = tmp_path / "local", tmp_path / "dask"
    assert cli.main(["study", "ablation", *common, "--jobs", "1", "--out", str(local)]) == 0
    # a first, partial run on the cluster, then the rest: the table fills up and nothing is redone
    assert cli.main(["study", "ablation", *common[:-4], "--only", "baseline", "--engines", "pymunk", "--n-boot",
                     "10", "--scheduler", cluster.scheduler_address, "--out", str(remote)]) == 0
    assert len(pd.read_csv(remote / "runs.csv")) == 2
    capsys.readouterr()
    assert cli.main(["study", "ablation", *common, "--scheduler", cluster.scheduler_address,
                     "--out", str(remote)]) == 0
    assert "2 runs to do" in capsys.readouterr().err
    a = pd.read_csv(local / "runs.csv").sort_values(["variant", "n"]).reset_index(drop=True)
    b = pd.read_csv(remote / "runs.csv").sort_values(["variant", "n"]).reset_index(drop=True)
    assert len(b) == 4
    pd.testing.assert_series_equal(a["f"], b["f"])  # pymunk is deterministic for a given seed


@pytest.mark.slow
def test_killed_worker_loses_only_its_task(tmp_path):
    """Two worker processes; one is SIGKILLed after the first result: every run still arrives exactly once."""
    import os
    import signal
    import threading
    import time

    from studies import engines
    from studies.sweep import Task, run_task

    cfg = engines.get("pymunk").default_config().to_dict()
    tasks = [Task("pymunk", cfg, ((8, s),), 4.0, 0.0, "test", traj_dir=str(tmp_path)) for s in range(6)]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=":0") as c, distributed.Client(c) as client:
        pids = list(client.run(os.getpid).values())
        got, killed = [], []

        def kill_one() -> None:
            deadline = time.time() + 60
            while not got and time.time() < deadline:
                time.sleep(0.02)
            os.kill(pids[0], signal.SIGKILL)
            killed.append(len(got))

        killer = threading.Thread(target=kill_one, daemon=True)
        killer.start()
        run_on_dask(tasks, run_task, lambda t, rows: got.extend(rows), scheduler=c.scheduler_address,
                    weights=None, bar=None)
        killer.join(timeout=5)
    assert killed and killed[0] < len(tasks)  # the worker died while tasks were still running
    assert sorted(r["seed"] for r in got) == list(range(6))
    assert all(r["status"] == "ok" for r in got)


# ---- addresses that are not a Dask scheduler, and a cluster without workers ------------------------------


def _server(reply: bytes):  # noqa: ANN202
    """A TCP service on 127.0.0.1 that sends ``reply`` (or nothing) to each connection and keeps it open."""
    import socket
    import threading

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    conns = []

    def serve() -> None:
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            conns.append(conn)
            if reply:
                conn.sendall(reply)

    threading.Thread(target=serve, daemon=True).start()
    return srv, f"tcp://127.0.0.1:{srv.getsockname()[1]}"


# The wait: 2 s where the service answers at once (room for a loaded machine); 0.5 s where it never answers
# (the refusal comes when the wait is over, twice here, whatever its length).
@pytest.mark.parametrize("reply, expect, wait", [
    (b"SSH-2.0-OpenSSH_9.6\r\n", "is not a Dask scheduler (it sent b'SSH-2.0-'", 2.0),
    (b"", "no Dask handshake within 0.5 s", 0.5),  # an HTTP server waits for a request: it sends nothing
])  # fmt: skip
def test_scheduler_that_is_not_dask_is_refused_in_one_line(reply, expect, wait, tmp_path, capsys, monkeypatch):
    import time

    from studies import dask_executor

    monkeypatch.setattr(dask_executor, "HANDSHAKE_S", wait)
    srv, address = _server(reply)
    try:
        t0 = time.perf_counter()
        with pytest.raises(ValueError, match=expect.replace("(", r"\(").replace("[", r"\[")):
            run_on_dask([{"k": 1}], square_worker, lambda t, rows: None, scheduler=address)
        assert time.perf_counter() - t0 < 30
        code = cli.main(["study", "ablation", "--n", "2", "--periods", "1", "--settle", "0", "--seeds", "1",
                         "--engines", "pymunk", "--only", "baseline", "--scheduler", address, "--out",
                         str(tmp_path / "x")])
    finally:
        srv.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith(f"swirl: error: --scheduler {address}:"), err
    assert not (tmp_path / "x" / "settings.json").exists()


def test_waiting_without_workers_is_said(capsys, monkeypatch):
    """A cluster with no worker: the study says so while it waits, and goes on once a worker joins."""
    import threading
    import time

    from studies import dask_executor

    monkeypatch.setattr(dask_executor, "NO_WORKER_S", 0.5)
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as c:
        got = []
        runner = threading.Thread(target=run_on_dask, args=([{"k": 2}], square_worker,
                                                            lambda t, rows: got.extend(rows)),
                                  kwargs={"scheduler": c.scheduler_address}, daemon=True)
        runner.start()
        deadline = time.time() + 30
        seen = ""
        while time.time() < deadline and "no Dask worker is connected" not in seen:
            time.sleep(0.2)
            seen += capsys.readouterr().err
        assert f"waiting: no Dask worker is connected to {c.scheduler_address} (1 task(s) not finished)" in seen
        c.scale(1)
        runner.join(timeout=60)
        assert not runner.is_alive() and got == [{"k": 2, "value": 4}]
