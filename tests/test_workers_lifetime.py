"""Worker processes die with their parent (also on SIGKILL); a lost Dask scheduler is a clear exit 4 that keeps the
points finished so far; scheduler addresses and worker counts are checked before anything runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rpo.cli import main
from rpo.problem.workers import ClusterLost

ROOT = Path(__file__).resolve().parents[1]
FLAGSHIP = ROOT / "problems" / "lma_cn60_worn.yaml"
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}

_PARENT = """
import os, time
from rpo.problem.workers import LocalProcesses
pool = LocalProcesses(2)
futs = [pool.submit(time.sleep, 0.5) for _ in range(2)]
print(" ".join(str(p) for p in pool.pool._processes), flush=True)
time.sleep(120)
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_die_when_their_parent_is_killed(tmp_path):
    parent = subprocess.Popen([sys.executable, "-c", _PARENT], env=ENV, stdout=subprocess.PIPE, text=True)
    pids = [int(p) for p in parent.stdout.readline().split()]
    assert len(pids) == 2 and all(_alive(p) for p in pids)
    parent.kill()  # SIGKILL: no handler of the parent runs
    parent.wait()
    deadline = time.monotonic() + 20.0  # the kernel signals at once; the margin is for a loaded machine
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(p) for p in pids)


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--workers", "0"], "--workers 0: expected at least 1"),
        (["--workers", "-3"], "--workers -3: expected at least 1"),
        (["--scheduler", "localhost"], "--scheduler 'localhost': expected [SCHEME://]HOST:PORT"),
        (["--scheduler", "tcp://localhost:99999"], "port 99999 is outside 1-65535"),
        (["--scheduler", "http://localhost:8786"], "unknown scheme 'http'"),
        (["--load-factors", "0.3,x"], "--load-factors '0.3,x': expected comma-separated numbers"),
        (["--knee-rrd-error-loaded-pct", "0"], "--knee-rrd-error-loaded-pct: Input should be greater than 0"),
    ],
)
def test_pareto_options_are_checked_before_anything_runs(tmp_path, monkeypatch, capsys, argv, says):
    monkeypatch.chdir(tmp_path)
    t0 = time.perf_counter()
    assert main(["pareto", str(FLAGSHIP), *argv]) == 2
    assert time.perf_counter() - t0 < 5.0  # refused at once, not after a connection timeout
    (line,) = [x for x in capsys.readouterr().err.splitlines() if x.strip()]
    assert says in line
    assert list(tmp_path.iterdir()) == []


def test_a_scheduler_nobody_runs_is_refused_naming_it(tmp_path, monkeypatch, capsys):
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.chdir(tmp_path)
    assert main(["pareto", str(FLAGSHIP), "--scheduler", f"127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err
    (line,) = [x for x in err.splitlines() if x.strip()]
    assert f"--scheduler tcp://127.0.0.1:{port}: no Dask scheduler answers there" in line and "Traceback" not in err


class _LosesTheCluster:
    """An executor whose cluster goes away at its ``lose_at``-th wait: the tasks finished before are results."""

    capacity, ticks = None, False

    def __init__(self, lose_at: int) -> None:
        self.lose_at, self.waits, self.submitted = lose_at, 0, 0

    def submit(self, fn, *args, priority=0):
        from concurrent.futures import Future

        self.submitted += 1
        fut = Future()
        group = args[1]
        if fn.__name__ == "solve_chain":
            fut.set_result([({"id": p.id, "status": "ok"}, None) for p in group])  # solved, not verified
        return fut

    def wait(self, futures, timeout):
        self.waits += 1
        if self.waits >= self.lose_at:
            raise ClusterLost("tcp://127.0.0.1:8786", self.waits - 1, self.submitted)
        return {next(iter(futures))}

    def drain(self, *a, **k):
        return 0


def test_a_lost_cluster_keeps_the_points_finished_so_far(tmp_path, monkeypatch, capsys):
    from rpo.cli.pareto import keep_partial
    from rpo.optimize.pareto_set import SweepPoint
    from rpo.problem import sweep as pareto

    groups = [[SweepPoint(id=f"w{k}{j}", weights={}, epsilon={}, kind="weighted") for j in range(2)] for k in range(3)]
    with pytest.raises(ClusterLost) as lost:
        pareto._pipeline(_LosesTheCluster(3), "p.yaml", groups, None, lambda: None, lambda *a: None, 12)
    # two chains ended before the third wait: their four points are kept, in the table's order
    assert [r["id"] for r, _ in lost.value.rows] == ["w00", "w01", "w10", "w11"]
    assert "went away after 4 of 6 points" in str(lost.value)

    class Lp:
        path = tmp_path / "p.yaml"

    keep_partial(lost.value, Lp(), tmp_path / "front")
    assert (tmp_path / "front" / "pareto_partial.csv").read_text().splitlines()[0].split(",")[:2] == ["id", "status"]
    assert json.loads((tmp_path / "front" / "summary.json").read_text())["complete"] is False
    assert f"kept in {tmp_path / 'front' / 'pareto_partial.csv'}" in str(lost.value)
    assert lost.value.exit_code == 4


@pytest.mark.slow
def test_a_dask_scheduler_that_dies_is_cluster_lost_without_a_traceback(tmp_path):
    pytest.importorskip("distributed")
    from rpo.problem.workers import DaskCluster

    sched = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--scheduler-file", str(tmp_path / "s.json")],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "s.json").exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads((tmp_path / "s.json").read_text())["address"]
        worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        with DaskCluster(address) as cluster:
            cluster.client.wait_for_workers(1, timeout=60)
            first = cluster.submit(time.sleep, 0)
            assert cluster.wait({first}, 60) == {first} and first.result() is None
            slow = cluster.submit(time.sleep, 60)
            sched.send_signal(signal.SIGKILL)
            with pytest.raises(ClusterLost, match=f"scheduler at {address} went away after 1 of 2 tasks"):
                t0 = time.monotonic()
                while time.monotonic() - t0 < 60:
                    cluster.wait({slow}, 1.0)
    finally:
        for p in (sched, worker):
            if p is not None:
                p.kill()
                p.wait()


def _write(path: Path, text: str) -> None:
    path.write_text(text)


def _fail() -> None:
    raise ValueError("no figure")


def _vanish() -> None:
    os._exit(3)


def _slow(path: Path) -> None:
    time.sleep(3.0)
    path.write_text("too late")


def test_beside_runs_alongside_and_raises_its_failure_here(tmp_path):
    """`beside` runs its function in another process while the block runs: its file is there after the block;
    its exception is raised here after the block's own work is done; a process that vanishes is an RpoError
    naming what it was doing."""
    from rpo.errors import RpoError
    from rpo.problem.workers import beside

    with beside("writing the note", _write, tmp_path / "note.txt", "beside"):
        (tmp_path / "main.txt").write_text("main")
    assert (tmp_path / "note.txt").read_text() == "beside"
    with pytest.raises(ValueError, match="no figure"):
        with beside("drawing the figures", _fail):
            (tmp_path / "still.txt").write_text("done")
    assert (tmp_path / "still.txt").is_file()
    with pytest.raises(RpoError, match="drawing the figures failed in its process .exit code 3"):
        with beside("drawing the figures", _vanish):
            pass


def test_beside_ends_its_process_when_the_block_fails(tmp_path):
    """A failing block, or an interrupt while the block waits for the process, ends the process at once: it
    writes nothing afterwards."""
    import threading

    from rpo.problem.workers import beside

    with pytest.raises(KeyError):
        with beside("writing late", _slow, tmp_path / "late.txt"):
            raise KeyError("the block failed")
    # Ctrl-C while the block waits for the process
    threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
    with pytest.raises(KeyboardInterrupt):
        with beside("writing late", _slow, tmp_path / "later.txt"):
            pass
    time.sleep(3.5)
    assert not (tmp_path / "late.txt").exists() and not (tmp_path / "later.txt").exists()
