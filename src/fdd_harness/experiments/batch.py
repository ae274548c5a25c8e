"""The batch machinery every many-flight command runs on: sweeps, searches and the bench.

- **Executors**, behind one protocol (``submit(fn, arg) -> ticket``, ``wait(tickets)`` to the
  finished ``(ticket, result)`` pairs, ``close(now)``): :class:`LocalRunner`, a local process
  pool that survives a worker's death, and :class:`DaskRunner`, a Dask cluster;
  :func:`executor` picks one.
- **The record log** (:class:`RecordLog`): each finished run's record appended to its JSON
  lines file and its row to its CSV as it arrives, synced, so a crash loses only the runs in
  flight; :func:`drop_partial_last_line` repairs a file a crash cut mid-line before it is read
  or appended to; :func:`write_table` rewrites the CSV whole, in order, at the end.
- **One writer per folder** (:func:`lock`).
- **One interrupt** (:class:`Interrupted`): Ctrl-C or SIGTERM, with what was saved.

What a record holds is :mod:`fdd_harness.rows`; what a batch varies and how it is summarised
is the sweep's, the search's and the bench's own (``experiments/sweep.py``, ``search.py``,
``bench.py``).
"""

from __future__ import annotations

import csv
import ctypes
import fcntl
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from fdd_harness import rows
from fdd_harness.config import ConfigError, shown
from fdd_harness.output.record import atomic_write

POOL_RESTARTS = 2  # a local worker process that dies: its runs go to a fresh pool
MAX_WORKERS = 256
SCHEDULER_TIMEOUT_S = 5.0


class Interrupted(Exception):
    """Ctrl-C or SIGTERM during a batch: how many of its runs were saved, of how many, and
    ``where`` they are (what the command line names); each batch says it in its own words."""

    def __init__(self, saved: int, total: int, where: Path, message: str) -> None:
        super().__init__(message)
        self.saved, self.total, self.where = saved, total, where


def worker_init(parent_pid: int) -> None:
    """In each local worker: leave Ctrl-C to the parent (which stops the pool), and die
    with the parent whatever kills it (PR_SET_PDEATHSIG on Linux, and a watchdog)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass

    def watch() -> None:
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(0.5)

    threading.Thread(target=watch, daemon=True).start()


class LocalRunner:
    """Runs tasks on one local process pool kept for the runner's life (a search submits
    batch after batch; starting workers costs seconds). If a worker process dies (the pool
    breaks), the tasks it took down go to a fresh pool, each at most ``POOL_RESTARTS + 1``
    times in all; then its result is None. ``close(now=True)`` stops the workers at once."""

    def __init__(self, workers: int) -> None:
        self.workers, self.pool = workers, None
        self._tasks: dict[int, tuple[Callable, Any, int]] = {}  # ticket: (fn, arg, tries)
        self._futures: dict[Any, int] = {}
        self._next = 0

    def _start(self) -> None:
        # the workers start with Ctrl-C ignored (a terminal sends it to the whole process
        # group, and a worker still importing would print a traceback): the parent stops
        # them
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            self.pool = ProcessPoolExecutor(max_workers=self.workers,
                                            mp_context=get_context("spawn"),
                                            initializer=worker_init, initargs=(os.getpid(),))
        finally:
            signal.signal(signal.SIGINT, previous)

    def _send(self, ticket: int) -> None:
        if self.pool is None:
            self._start()
        fn, arg, tries = self._tasks[ticket]
        self._tasks[ticket] = (fn, arg, tries + 1)
        self._futures[self.pool.submit(fn, arg)] = ticket

    def submit(self, fn: Callable, arg: Any) -> int:
        ticket = self._next
        self._next += 1
        self._tasks[ticket] = (fn, arg, 0)
        self._send(ticket)
        return ticket

    def wait(self, tickets: Iterable[int]) -> list[tuple[int, Any]]:
        """Block until at least one task is done; its (ticket, result) pairs."""
        del tickets  # every task in flight is waited on
        done, _ = wait_futures(list(self._futures), return_when=FIRST_COMPLETED)
        out, broken = [], []
        for fut in done:
            ticket = self._futures.pop(fut)
            try:
                out.append((ticket, fut.result()))
            except BrokenProcessPool:
                broken.append(ticket)
            else:
                del self._tasks[ticket]
        if broken:  # every future of the broken pool fails: resend them all
            broken += [self._futures.pop(f) for f in list(self._futures)]
            stop_pool(self.pool)
            self.pool = None
            for ticket in sorted(broken):
                if self._tasks[ticket][2] > POOL_RESTARTS:
                    del self._tasks[ticket]
                    out.append((ticket, None))
                else:
                    self._send(ticket)
        return out

    def close(self, now: bool = False) -> None:
        if self.pool is not None:
            if now:
                stop_pool(self.pool)
            else:
                self.pool.shutdown(wait=True)
            self.pool = None


class DaskRunner:
    """Runs tasks on a Dask cluster (connected at once: an unreachable scheduler is a
    :class:`ConfigError` within ``SCHEDULER_TIMEOUT_S``)."""

    def __init__(self, scheduler: str) -> None:
        from distributed import Client  # Dask loads late, on purpose: only a cluster run needs it

        if not isinstance(scheduler, str) or "://" not in scheduler:
            raise ConfigError([f"--scheduler: {shown(scheduler)}: expected an address like "
                                 "tcp://127.0.0.1:8786"])
        try:
            self.client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s")
        except Exception as exc:  # refused, unreachable, or something that is not Dask
            raise ConfigError([f"--scheduler: {shown(scheduler)}: no Dask scheduler "
                                 f"answered there within {SCHEDULER_TIMEOUT_S:g} s "
                                 f"({type(exc).__name__}); expected a running `dask "
                                 "scheduler` at that address"]) from None
        self._futures: dict[int, Any] = {}
        self._next = 0

    def submit(self, fn: Callable, arg: Any) -> int:
        ticket = self._next
        self._next += 1
        self._futures[ticket] = self.client.submit(fn, arg, pure=False, retries=2)
        return ticket

    def wait(self, tickets: Iterable[int]) -> list[tuple[int, Any]]:
        from distributed import wait as dask_wait

        del tickets
        dask_wait(list(self._futures.values()), return_when="FIRST_COMPLETED")
        out = []
        for ticket, fut in list(self._futures.items()):
            if fut.done():
                del self._futures[ticket]
                out.append((ticket, fut.result()))
        return out

    def close(self, now: bool = False) -> None:
        if now:
            for fut in self._futures.values():
                fut.cancel()
        self.client.close()


def executor(workers: int, scheduler: str | None = None) -> LocalRunner | DaskRunner:
    """Where runs go: a Dask cluster at ``scheduler``, else ``workers`` local processes."""
    return DaskRunner(scheduler) if scheduler else LocalRunner(workers)


def stop_pool(pool) -> None:
    """Terminate a process pool's workers now (no waiting for their runs)."""
    procs = list(getattr(pool, "_processes", {}).values())
    for p in procs:
        try:
            p.terminate()
        except (OSError, AttributeError):
            pass
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.join(timeout=2)


class RecordLog:
    """Appends each run's record to ``runs.jsonl`` and its row to ``runs.csv`` (or the
    files named) as it arrives, flushed and synced (a crash loses only the runs in flight)."""

    def __init__(self, out: Path, cols: list[str], *, jsonl: str = "runs.jsonl",
                 csv_name: str = "runs.csv",
                 flatten: Callable[[dict], dict] = rows.flatten) -> None:
        self.out, self.cols = out, cols
        self.jsonl, self.csv_name, self.flatten = jsonl, csv_name, flatten

    def __enter__(self) -> RecordLog:
        csv_path = self.out / self.csv_name
        if csv_path.is_file():
            drop_partial_last_line(csv_path)
        self._jsonl = (self.out / self.jsonl).open("a", encoding="utf-8")
        self._csv = csv_path.open("a", newline="")
        self._writer = csv.DictWriter(self._csv, fieldnames=self.cols, extrasaction="ignore")
        if self._csv.tell() == 0:
            self._writer.writeheader()
        return self

    def add(self, rec: dict) -> None:
        self._jsonl.write(rows.dumps(rec) + "\n")
        self._jsonl.flush()
        os.fsync(self._jsonl.fileno())
        self._writer.writerow(self.flatten(rec))
        self._csv.flush()

    def __exit__(self, *exc) -> None:
        self._jsonl.close()
        self._csv.close()


def write_table(path: Path, records: list[dict], cols: list[str],
                flatten: Callable[[dict], dict] = rows.flatten) -> None:
    """runs.csv from the records, in run order, written whole (atomically); ``flatten``
    makes a record a row (a search's trials.csv adds its trial, sampler and value)."""
    def write(p: Path) -> None:
        with p.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
            w.writeheader()
            for r in records:
                w.writerow(flatten(r))

    atomic_write(path, write)


def lock(out: Path) -> int:
    """An exclusive lock on the sweep folder (a descriptor: close it to release), or a
    :class:`ConfigError` when another sweep holds it."""
    fd = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise ConfigError([f"--out: {out}: another fdd-harness sweep is writing there; "
                             "wait for it, or use another folder"]) from None
    return fd


def drop_partial_last_line(csv_path: Path) -> None:
    data = csv_path.read_bytes()
    if data and not data.endswith(b"\n"):
        csv_path.write_bytes(data[: data.rfind(b"\n") + 1])
