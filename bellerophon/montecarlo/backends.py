"""Where the chunks fly: in this process, in local loky worker processes, or on a Dask cluster.

Each backend streams the results of a lazy sequence of ``joblib.delayed(run_chunk)(...)`` calls
in completion order (``return_as="generator_unordered"``, at most ``2 * n_jobs`` calls drawn and
dispatched ahead, so memory is bounded by the chunks in flight, not by the campaign):

* ``jobs = 1`` (loky): the calls run one after the other in this process, with no worker start-up;
* ``loky``: ``jobs`` local worker processes (at most the usable cores,
  ``len(os.sched_getaffinity(0))``). The command line starts them first of all (:func:`prestart`:
  each imports the flight code, about a second, while this process loads the campaign), and one
  warm-up per worker is dispatched as soon as the pool opens (the numba cache loads);
* ``dask``: joblib's dask backend on the scheduler at ``--scheduler`` (``tcp://HOST:PORT``; the
  address is checked and the connection given at most :data:`CONNECT_TIMEOUT_S`) or on a
  ``distributed.LocalCluster`` of ``jobs`` single-threaded worker processes started for the campaign.

A backend is opened before anything is written to the output directory, so an unreachable
scheduler is one :class:`~bellerophon.errors.InputError` and leaves earlier results as they were.
"""
from __future__ import annotations

import contextlib
import itertools
import math
import os
import sys

from bellerophon.errors import InputError

CONNECT_TIMEOUT_S = 5.0
"""Longest wait for a Dask scheduler to answer [s]."""
_MAX_CHUNK = 50
_MIN_CHUNK = 5


def usable_cores():
    """Cores this process may run on (its CPU affinity)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                      # not on Linux
        return max(1, os.cpu_count() or 1)


def workers_for(jobs, scheduler=None):
    """Worker count for ``--jobs``: -1 is every usable core; more than the usable cores is capped
    (one line on stderr), except on a remote scheduler, whose size is its own."""
    cores = usable_cores()
    if jobs == -1:
        return cores
    if jobs > cores and not scheduler:
        print(f"bellerophon: --jobs {jobs} is more than the {cores} usable cores of this machine; "
              f"using {cores}", file=sys.stderr)
        return cores
    return jobs


def plan_chunks(ids, size=None, workers=1):
    """Cut a RunSet into lists of run ids, lazily: of ``size`` each, or (None) guided
    self-scheduling: each chunk holds 1/(4 workers) of what is left, between 5 and 50 runs, so
    chunks shrink towards the end and the workers finish together (the floor keeps the per-chunk
    cost small: about a flight's worth of pickling, dispatch and an atomic chunk write; the
    ceiling halves the number of chunk files a 1000-run campaign writes and reads back compared
    with 25, for at most 50 runs lost per chunk in flight at an interruption)."""
    it, left = iter(ids), len(ids)
    while left > 0:
        n = size or max(_MIN_CHUNK, min(_MAX_CHUNK, math.ceil(left / (4 * workers))))
        chunk = list(itertools.islice(it, n))
        left -= len(chunk)
        yield chunk


_PRESTARTED = []
"""The pending results of :func:`prestart`'s calls (consumed when the loky pool opens)."""


_TRACKER_QUIET = "ignore:resource_tracker:UserWarning"
"""A ``PYTHONWARNINGS`` entry for loky's resource-tracker process (see :func:`quiet_resource_tracker`)."""


def quiet_resource_tracker():
    """Keep loky's resource tracker from writing to this command's stderr.

    When a command ends, its pool's workers are stopped (:func:`bellerophon.cli.entry`). Now and
    then (seen once in a full test run, on a loaded machine) the tracker, a separate process that
    outlives the command by a moment, then finds a semaphore still registered that is already
    gone, and prints two warnings about it ("leaked semlock objects", "FileNotFoundError") under
    the command's own last line. Nothing is left behind: the tracker unlinks whatever remains.
    The tracker and the workers inherit this process's environment, so the filter goes there,
    before the first pool starts."""
    filters = os.environ.get("PYTHONWARNINGS", "")
    if _TRACKER_QUIET not in filters.split(","):
        os.environ["PYTHONWARNINGS"] = ",".join(f for f in (filters, _TRACKER_QUIET) if f)


def prestart(kind, jobs, scheduler=None):
    """Start the local worker processes of a command about to run ``--backend kind --jobs jobs``,
    each importing the flight code (:func:`bellerophon.montecarlo.worker.preload`), before this
    process has even read the campaign; the pool that opens later is the same (joblib reuses
    it). Nothing for Dask, one job, or a value the options will refuse."""
    if kind != "loky" or scheduler or not isinstance(jobs, int) or not (jobs == -1 or jobs >= 2):
        return
    workers = usable_cores() if jobs == -1 else min(jobs, usable_cores())
    if workers < 2:
        return
    from joblib import Parallel, delayed

    from bellerophon.montecarlo.worker import preload

    quiet_resource_tracker()
    _PRESTARTED.append(Parallel(n_jobs=workers, backend="loky", return_as="generator_unordered", batch_size=1)(
        delayed(preload)() for _ in range(workers)))


def join_prestart():
    """Wait for the preloads of a prestarted pool that no backend took over (the command failed
    before, or flew in this process). The idle pool stays, as any loky pool does, for the next
    campaign of this process; the command line stops it on exit (:func:`bellerophon.cli.entry`).
    Ending the workers while their preloads are still being queued would race with loky's queue
    manager."""
    from joblib.externals.loky.process_executor import BrokenProcessPool

    while _PRESTARTED:
        with contextlib.suppress(BrokenProcessPool):
            for _ in _PRESTARTED.pop():
                pass


class InProcess:
    """Runs the calls here, one after the other."""

    kind = "in-process"
    local_processes = False

    def warm_up(self, vehicle, opts):
        from bellerophon.montecarlo.worker import warm_worker
        return [warm_worker(vehicle, opts)[1]] if opts.budget_s is not None else []

    def stream(self, calls):
        return (fn(*args, **kwargs) for fn, args, kwargs in calls)


class Loky:
    """``workers`` local processes (joblib's reusable loky executor)."""

    kind = "loky"
    local_processes = True

    def __init__(self, workers, vehicle, opts):
        from joblib import Parallel, delayed

        from bellerophon.montecarlo.worker import warm_worker

        self.workers = workers
        quiet_resource_tracker()
        join_prestart()                         # the workers are up and have imported the flight code
        self._warming = Parallel(n_jobs=workers, backend="loky", return_as="generator_unordered", batch_size=1)(
            delayed(warm_worker)(vehicle, opts) for _ in range(workers))

    def warm_up(self, vehicle, opts):
        """The warm-ups' outcomes ('ok', 'timeout', 'error'); a warm-up that kills its worker
        restarts the pool and is not waited for."""
        from joblib.externals.loky.process_executor import BrokenProcessPool

        out = []
        with contextlib.suppress(BrokenProcessPool):
            out.extend(status for _, status in self._warming)
        return out

    def stream(self, calls):
        from joblib import Parallel

        with Parallel(n_jobs=self.workers, backend="loky", return_as="generator_unordered", batch_size=1,
                      pre_dispatch="2*n_jobs") as par:
            yield from par(calls)


class Dask:
    """joblib's dask backend on a connected ``distributed.Client``."""

    kind = "dask"
    local_processes = False

    def __init__(self, client):
        self.client = client

    def warm_up(self, vehicle, opts):
        return []                      # each worker warms up in its first chunk

    def stream(self, calls):
        from joblib import Parallel, parallel_config

        with parallel_config(backend="dask", client=self.client, wait_for_workers_timeout=120):
            with Parallel(n_jobs=-1, return_as="generator_unordered", batch_size=1, pre_dispatch="2*n_jobs") as par:
                yield from par(calls)


def _identity(address):
    """The scheduler's ``identity`` reply, asked on a connection of its own within
    :data:`CONNECT_TIMEOUT_S` (in a thread with its own event loop, so that it also works where a
    loop is already running, e.g. in a notebook)."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    from distributed.core import rpc

    async def ask():
        async with rpc(address, timeout=CONNECT_TIMEOUT_S) as scheduler:
            return await scheduler.identity()

    with ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, asyncio.wait_for(ask(), CONNECT_TIMEOUT_S)).result()


def connect(scheduler):
    """A ``distributed.Client`` on ``scheduler``, or one InputError within about
    :data:`CONNECT_TIMEOUT_S` seconds (a malformed address or a closed port at once)."""
    import socket

    from distributed import Client
    from distributed.comm.addressing import parse_address, parse_host_port

    def refuse(why):
        return InputError(None, "--scheduler", f"the address of a running Dask scheduler, e.g. "
                          f"tcp://HOST:8786; {scheduler!r}: {why}")

    try:
        scheme, where = parse_address(str(scheduler))
        host, port = parse_host_port(where) if scheme in ("tcp", "tls") else (None, None)
    except (ValueError, TypeError) as err:
        raise refuse(f"not an address ({err})") from None
    if host is not None:
        try:
            socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S).close()
        except OSError as err:
            raise refuse(f"cannot connect ({err.strerror or type(err).__name__})") from None
    try:                              # a scheduler answers at once; a silent process is refused
        reply = _identity(scheduler)
    except Exception as err:  # noqa: BLE001 - TimeoutError, CommClosedError, protocol errors
        why = " ".join(str(err).split())[:200] or type(err).__name__
        raise refuse(f"no Dask scheduler answered within {CONNECT_TIMEOUT_S:g} s ({why})") from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise refuse(f"the process there is not a Dask scheduler (it says {str(reply)[:80]})")
    return Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)


@contextlib.contextmanager
def open_backend(kind, workers, scheduler, vehicle, warm_opts):
    """The backend for ``kind`` ('loky' or 'dask'), open for the campaign."""
    if kind == "loky":
        yield InProcess() if workers == 1 else Loky(workers, vehicle, warm_opts)
        return
    import logging

    if scheduler:
        client, cluster = connect(scheduler), None
    else:
        from distributed import Client, LocalCluster
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster, set_as_default=False)
    try:
        yield Dask(client)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
