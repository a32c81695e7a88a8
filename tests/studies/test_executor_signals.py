"""The process pool of studies.executor under signals, in subprocesses: SIGTERM of a study is handled like
Ctrl-C; after SIGTERM or SIGKILL of the parent no pool worker stays alive; a killed pool worker costs only
a rerun of the tasks it was running, every other row arrives once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from studies.executor import TasksLost, run_tasks

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="reads /proc for the process tree")


def children(pid: int) -> list[int]:
    """The pids whose parent is ``pid``."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def start_study(out: Path, *extra: str) -> subprocess.Popen:
    # 100 periods: ~2 s a run, so seconds of study are left after the first row for the signal to land in
    # (at 12 periods the rest could finish in under a second after it: a race under load).
    argv = [sys.executable, "-m", "studies.cli", "study", "reversal", "--engines", "pymunk", "--n", "4-11", "--seeds",
            "1", "--periods", "100", "--settle", "0", "--jobs", "2", "--n-boot", "10", "--out", str(out), *extra]
    return subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_workers(proc: subprocess.Popen, out: Path, rows: int = 1) -> list[int]:
    """The pool's two workers, once ``rows`` rows are written (so the study is well under way)."""
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        kids = children(proc.pid)
        table = out / "runs.csv"
        if len(kids) >= 2 and table.exists() and len(table.read_text().splitlines()) > rows:
            return kids
        time.sleep(0.1)
    raise AssertionError(f"no pool under way (rc {proc.poll()}): {proc.stderr.read() if proc.poll() else ''}")


def gone_within(pids: list[int], seconds: float) -> bool:
    deadline = time.time() + seconds
    while time.time() < deadline:
        if not any(alive(p) for p in pids):
            return True
        time.sleep(0.05)
    return False


@pytest.mark.slow
def test_sigterm_is_handled_like_ctrl_c_and_ends_the_workers(tmp_path):
    out = tmp_path / "term"
    proc = start_study(out)
    workers = wait_for_workers(proc, out)
    proc.send_signal(signal.SIGTERM)  # to the parent only, as a batch system or `kill` does
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "terminated (SIGTERM); finished results are kept" in err
    assert gone_within(workers, 10), "pool workers outlived the terminated study"
    kept = pd.read_csv(out / "runs.csv")
    assert 1 <= len(kept) < 8 and (kept["status"] == "ok").all()
    import json

    entry = json.loads((out / "provenance.json").read_text())[-1]
    assert "interrupted" in entry and entry["finished_runs"] == len(kept)
    assert not (out / ".swirl.lock").exists()


@pytest.mark.slow
def test_sigkill_of_the_parent_takes_the_workers_with_it(tmp_path):
    out = tmp_path / "kill"
    proc = start_study(out)
    workers = wait_for_workers(proc, out)
    proc.kill()
    proc.communicate(timeout=60)
    assert gone_within(workers, 10), "pool workers outlived the SIGKILLed study (PPID 1)"


@pytest.mark.slow
def test_a_killed_worker_costs_a_rerun_of_its_task_only(tmp_path):
    """One pool worker is SIGKILLed mid-study: a warning names the tasks it stopped, they run again, and the
    study ends normally with every run exactly once."""
    out = tmp_path / "one"
    proc = start_study(out)
    workers = wait_for_workers(proc, out)
    os.kill(workers[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "Traceback" not in err and "warning: a worker process died while running task" in err
    table = pd.read_csv(out / "runs.csv")
    assert sorted(table["n"]) == list(range(4, 12)) and (table["status"] == "ok").all()


def _kill_self(task, report):  # noqa: ANN001, ANN202
    if task["k"] == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.2)
    return [{"k": task["k"]}]


def test_a_task_that_kills_its_worker_is_lost_alone(capsys):
    """A task whose worker dies every time is given up once it kills a worker running alone; the rest finish."""
    got = []
    with pytest.raises(TasksLost, match=r"1 of 6 task\(s\) did not finish: their worker process died \(task 1\)"):
        run_tasks([{"k": k} for k in range(6)], _kill_self, lambda t, rows: got.extend(rows), jobs=2)
    assert sorted(r["k"] for r in got) == [0, 2, 3, 4, 5]
    assert "running alone: given up" in capsys.readouterr().err
