"""Small conveniences the tests share (over the public API)."""

from __future__ import annotations

import contextlib
import io
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from fdd_harness.flight.faults import make_fault


def fault(surface: str, kind: str, start_s: float, end_s: float, **fields):
    """A fault with its angles given in radians (``position_rad``, ``amplitude_rad``,
    ``center_rad``), made into its kind's model (which takes degrees)."""
    given = {}
    for k, v in fields.items():
        if k.endswith("_rad"):
            given[k.removesuffix("_rad") + "_deg"] = math.degrees(v)
        else:
            given[k] = v
    return make_fault(surface=surface, kind=kind, start_s=start_s, end_s=end_s, **given)


def sweep_rows(out: Path) -> pd.DataFrame:
    """A sweep's ``runs.csv`` without what depends on the machine (wall time, cost per
    step): what a resumed or distributed sweep must give as the uninterrupted one."""
    df = pd.read_csv(Path(out) / "runs.csv")
    return df.drop(columns=[c for c in df.columns
                            if c == "wall_s" or c.endswith("us_per_step")])


def main_in_process(*args, cwd: Path | str | None = None,
                    env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """The CLI's ``main(argv)`` called in this process, as the console script would be: its
    exit code (argparse's ``SystemExit`` included), what it printed, and ``wall_s``. For the
    refusals (bad files, specs, arguments, environments), which need no new interpreter;
    one real subprocess per command (tests/test_cli.py and beside it) keeps the console
    script's exit code, traceback and memory checked. Leaves the working directory, the
    environment and the signal handlers (``main`` sets SIGTERM's) as they were."""
    from fdd_harness.cli import main

    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    saved_env, saved_cwd = dict(os.environ), os.getcwd()
    t0 = time.perf_counter()
    try:
        os.environ.update(env or {})
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse: bad arguments, --help, --version
                code = exc.code if isinstance(exc.code, int) else (exc.code is not None)
    finally:
        os.chdir(saved_cwd)
        os.environ.clear()
        os.environ.update(saved_env)
        for s, h in handlers.items():
            signal.signal(s, h)
    r = subprocess.CompletedProcess(["fdd-harness", *argv], int(code), out.getvalue(),
                                    err.getvalue())
    r.wall_s = time.perf_counter() - t0
    return r


@contextlib.contextmanager
def dask_cluster(workers: int = 2):
    """A local Dask scheduler and ``workers`` one-thread worker processes, each in its own
    process group: yields (the scheduler's address, the workers' processes) and kills them
    all on the way out."""
    from distributed import Client

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    addr = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).parent / "dask")
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env=env, start_new_session=True)]
    try:
        time.sleep(2)
        for _ in range(workers):
            procs.append(subprocess.Popen(
                [dask, "worker", addr, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                start_new_session=True))
        with Client(addr, timeout="30s") as c:
            c.wait_for_workers(workers, timeout=60)
        yield addr, procs[1:]
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
