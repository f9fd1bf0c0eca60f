"""Where campaign flights run: local worker processes (default) or a Dask distributed cluster.

Both backends take ``(spec, indices)`` and yield result rows as flights finish (any order). A spec with a
``fly_job(index)`` method of its own (the fleet's :class:`~autopilot.campaign.fleet.FleetSpec`) flies that job;
a :class:`~autopilot.campaign.spec.CampaignSpec` flies :func:`autopilot.campaign.flights.fly_job`. Each worker process
builds its own FDM (:mod:`autopilot.campaign.flights`); nothing JSBSim crosses a process boundary, only the
picklable :class:`~autopilot.campaign.spec.CampaignSpec` and an integer index go out and a dict comes back.

Local backend (:func:`run_local`): ``workers`` processes, each fed one flight at a time through its own pipe, so
the parent always knows which flight a worker is on. A worker that dies (JSBSim's C++ side can abort the process)
costs exactly that flight: it is recorded with the exit signal as its reason and a fresh worker takes its place.
Killed from outside (SIGKILL/SIGTERM) the flight is ``lost`` (flown again by ``--resume``); any other death is the
flight's own ``failed`` result.

Dask backend (:func:`run_dask`): ``client.map`` over batches of up to :data:`DASK_BATCH_MAX` consecutive indices
(:func:`dask_batches`) on a scheduler address, or on a ``LocalCluster(n_workers=workers, threads_per_worker=1)``
(processes, forked where the platform can, so each has its own FDM); the spec is scattered to the workers once. A
batch whose worker dies is ``lost`` as a whole (flown again by ``--resume``). Needs the optional ``distributed``
package.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
from collections.abc import Iterator, Sequence
from typing import Any

from autopilot.campaign.spec import CampaignSpec
from autopilot.errors import UserInputError

EXTERNAL_SIGNALS = (signal.SIGKILL, signal.SIGTERM, signal.SIGINT)


class _Settled:
    """The worker's long-lived objects out of the cyclic garbage collector's way: after its 1st, 2nd, 4th, 8th, ...
    flight, ``gc.collect()`` then ``gc.freeze()`` (imports, FDM-independent caches, compiled laws). A full collection
    otherwise walked those 100 000 objects once every few flights (measured, c172p and f16 60-s flights: 9 ms of
    garbage collection per flight, 1 ms after the freeze). Nothing a flight computes changes."""

    def __init__(self):
        self.flights = 0

    def after_flight(self) -> None:
        import gc

        self.flights += 1
        if self.flights & (self.flights - 1) == 0 and self.flights <= 64:
            gc.collect()
            gc.freeze()


_SETTLED = _Settled()


def _fly_one(spec: CampaignSpec, index: int) -> dict[str, Any]:
    from autopilot.campaign.flights import fly_job
    from autopilot.host.jsbsim_adapter import quiet_stdout

    with quiet_stdout():
        row = spec.fly_job(index) if hasattr(spec, "fly_job") else fly_job(spec, index)
    _SETTLED.after_flight()
    return row


def _worker_main(conn, spec: CampaignSpec) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    while True:
        try:
            index = conn.recv()
        except EOFError:
            return
        if index is None:
            return
        conn.send(_fly_one(spec, index))


def _died_row(index: int, exitcode: int | None, pid: int | None) -> dict[str, Any]:
    sig = -exitcode if exitcode is not None and exitcode < 0 else None
    if sig is not None and sig in [int(s) for s in EXTERNAL_SIGNALS]:
        return {"index": index, "status": "lost", "pid": pid,
                "reason": f"worker process killed ({signal.Signals(sig).name}); flown again by --resume"}
    what = f"signal {signal.Signals(sig).name}" if sig else f"exit code {exitcode}"
    return {"index": index, "status": "failed", "pid": pid, "reason": f"crash: worker process died ({what})"}


class _Worker:
    def __init__(self, ctx, spec: CampaignSpec):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, spec), daemon=True)
        self.proc.start()
        child.close()
        self.index: int | None = None

    def send(self, index: int) -> None:
        """Hand ``index`` to the worker. A worker killed since its last result (its pipe broken) keeps the index:
        the loop then finds it dead through its sentinel and records that flight as lost."""
        self.index = index
        try:
            self.conn.send(index)
        except (BrokenPipeError, ConnectionResetError):
            pass

    def stop(self) -> None:
        try:
            self.conn.send(None)
        except (BrokenPipeError, OSError):
            pass


def run_local(spec: CampaignSpec, indices: Sequence[int], workers: int = 2,
              on_start: Any = None) -> Iterator[dict[str, Any]]:
    """Fly ``indices`` on ``workers`` local processes; yields each result row as it arrives.

    ``on_start(pids)`` is called with the worker pids once they run (tests kill one).
    """
    from multiprocessing.connection import wait

    if workers < 1:
        raise UserInputError(f"workers = {workers!r}; allowed: an integer >= 1")
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    todo = list(indices)[::-1]
    pool = [_Worker(ctx, spec) for _ in range(min(workers, max(1, len(todo))))]
    if on_start is not None:
        on_start([w.proc.pid for w in pool])
    try:
        for w in pool:
            if todo:
                w.send(todo.pop())
        while any(w.index is not None for w in pool):
            busy = [w for w in pool if w.index is not None]
            ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy])
            for w in busy:
                if w.conn in ready or w.proc.sentinel in ready:
                    row = None
                    if w.conn.poll():
                        try:
                            row = w.conn.recv()
                        except (EOFError, OSError):
                            row = None
                    if row is None:
                        w.proc.join(timeout=5)
                        row = _died_row(w.index, w.proc.exitcode, w.proc.pid)
                        w.index = None
                        pool[pool.index(w)] = nw = _Worker(ctx, spec)
                        w = nw
                    else:
                        w.index = None
                    yield row
                    if todo:
                        w.send(todo.pop())
    finally:
        for w in pool:
            w.stop()
        for w in pool:
            w.proc.join(timeout=2)
            if w.proc.is_alive():
                os.kill(w.proc.pid, signal.SIGKILL)
                w.proc.join(timeout=2)


def _dask_fly(spec: CampaignSpec, indices: Sequence[int]) -> list[dict[str, Any]]:
    """One Dask task: the flights ``indices`` one after the other in this worker (its FDMs and compiled laws kept
    between tasks, as in a local worker)."""
    return [_fly_one(spec, i) for i in indices]


DASK_BATCH_MAX: int = 4
"""Flights per Dask task at most. A task costs the scheduler, the worker and the client a few ms (measured: 300
empty tasks on a 2-worker LocalCluster took 0.8 s), a 60-s campaign flight about 0.2 s; batches of up to 4 take
that to about 1 % while keeping at least 8 tasks per worker for the balance at the end of the campaign."""


def dask_batches(indices: Sequence[int], workers: int) -> list[list[int]]:
    """``indices`` in consecutive batches of ``max(1, min(DASK_BATCH_MAX, len // (8 workers)))`` flights."""
    idx = list(indices)
    k = max(1, min(DASK_BATCH_MAX, len(idx) // (8 * max(1, workers))))
    return [idx[i:i + k] for i in range(0, len(idx), k)]


def import_distributed():
    """``distributed`` or a one-line :class:`UserInputError` saying how to install it."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise UserInputError("the Dask backend needs the 'distributed' package: pip install \"dask[distributed]\"") \
            from None
    return distributed


def local_cluster_config() -> dict[str, Any]:
    """Dask settings of the LocalCluster :func:`run_dask` starts (its workers keep them; a ``--scheduler`` cluster
    keeps its own):

    * workers forked where the platform can: they start with this process's imports, as the local backend's
      (spawned ones import numpy, scipy, jsbsim and the package again; measured: 1.5 s of a 2-worker cluster's
      start, 0.2 s forked);
    * no statistical profiler in the workers (a stack sample of the flying thread every 10 ms) and the event-loop
      health check, system and memory monitors at 0.5-2 s instead of 20-500 ms: measured in one worker, c172p and
      f16 60-s flights at load average 10, 164 ms CPU per flight (157 in the flying thread) against 153 in a
      forked local worker; 154 with these settings.
    """
    return {"distributed.worker.multiprocessing-method": "fork" if "fork" in mp.get_all_start_methods() else "spawn",
            "distributed.worker.profile.enabled": False,
            "distributed.admin.tick.interval": "500ms",
            "distributed.admin.system-monitor.interval": "2s",
            "distributed.worker.memory.monitor-interval": "500ms"}


def run_dask(spec: CampaignSpec, indices: Sequence[int], scheduler: str | None = None,
             workers: int = 2) -> Iterator[dict[str, Any]]:
    """Fly ``indices`` on a Dask cluster (``scheduler`` address, or a LocalCluster of ``workers`` processes)."""
    distributed = import_distributed()
    cluster = None
    if scheduler in (None, "", "local"):
        import dask

        with dask.config.set(local_cluster_config()):
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                               dashboard_address=None, silence_logs=40)
        client = distributed.Client(cluster)
    else:
        try:
            client = distributed.Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise UserInputError(f"--scheduler {scheduler!r}: cannot connect ({exc})") from None
    try:
        n_workers = workers if cluster is not None else max(1, sum(client.nthreads().values()))
        batches = dask_batches(indices, n_workers)
        spec_f = client.scatter(spec, broadcast=True)  # sent once per worker, not with every task
        futures = client.map(_dask_fly, [spec_f] * len(batches), batches, pure=False)
        by_key = {f.key: b for f, b in zip(futures, batches)}
        for fut in distributed.as_completed(futures):
            try:
                rows = fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker and friends: the flights are lost, not failed
                reason = f"dask: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
                rows = [{"index": i, "status": "lost", "reason": reason} for i in by_key[fut.key]]
            yield from rows
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
