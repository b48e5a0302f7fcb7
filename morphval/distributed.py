"""Independent jobs of a sweep on a Dask distributed cluster (``pip install -e '.[dask]'``).

``map_jobs(function, jobs, scheduler, on_done)`` runs ``function(job)`` for every job on
the cluster whose scheduler listens at ``scheduler`` (``"tcp://host:8786"``, a running
``dask scheduler`` whose ``dask worker``s have this package installed), or on
``"local"``: a ``distributed.LocalCluster`` of this machine's cores (one single-threaded
worker process per core), started for the sweep and closed after it. ``function`` must
be a module-level function (it is pickled to the workers); ``on_done(job, result)`` is
called in the caller's thread, once per job, as the jobs finish.

What it relies on and guarantees:

* A worker lost mid-sweep (killed, out of memory, its machine gone) costs only the
  tasks it was running or holding: the scheduler gives them to another worker by
  itself, up to ``distributed.scheduler.allowed-failures`` times per task (default 3;
  the scheduler's own setting counts, on its machine). A task that more workers than
  that died running fails with ``distributed.KilledWorker``, raised here.
* Each job is a task of its own (``pure=False``: a unique key). With Dask's default
  (``pure=True``) equal jobs would share one key, run once for all, and could be
  answered by a result of another client's task of that key on the same scheduler.
* A result is released on the cluster as soon as ``on_done`` has it, so a worker lost
  later costs no finished job; ``as_completed`` yields each job's future once.
* An exception from ``function`` or ``on_done`` stops the sweep: the tasks left are
  cancelled (the client closes) and it propagates; jobs done before have had their
  ``on_done``.
* A scheduler that does not answer within ``CONNECT_TIMEOUT`` (a wrong address, a port
  nothing listens on, a service that is not Dask's) and a missing Dask are an
  ``errors.InputError`` naming ``scheduler``.
"""
from __future__ import annotations

import asyncio
import contextlib
from concurrent.futures import ThreadPoolExecutor

from . import systems
from .errors import InputError

#: a scheduler's address meaning "a LocalCluster on this machine's cores"
LOCAL = "local"
#: seconds to reach a scheduler and finish Dask's handshake: 1-7 ms measured to one on
#: this machine, so 3 s leaves room for a slow network while a wrong address fails in
#: 3 s (Dask's own default: 30 s)
CONNECT_TIMEOUT = 3.0


def check(scheduler, cls) -> None:
    """An InputError unless ``scheduler`` is an address (or ``"local"``) and the system
    class ``cls`` and its target are the package's (workers know only those)."""
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise InputError("scheduler", f"must be a Dask scheduler's address "
                                      f"(tcp://host:8786) or 'local', got {scheduler!r}")
    foreign = [c.name for c in (cls, cls.target) if not c.__module__.startswith("morphval.")]
    if foreign:
        raise InputError("scheduler", f"Dask workers know only the package's systems, not "
                                      f"{foreign[0]!r} (loaded from a file): run it "
                                      f"without a scheduler")


def _dask():
    """``dask.distributed``, or the InputError that says how to install it."""
    try:
        from dask import distributed
    except ImportError:
        raise InputError("scheduler", "running on a Dask cluster needs Dask's distributed "
                                      "scheduler: pip install -e '.[dask]'") from None
    return distributed


async def _handshake(address: str, connection_args: dict) -> None:
    from distributed.comm import connect

    comm = await connect(address, timeout=CONNECT_TIMEOUT, **connection_args)
    await comm.close()


def _check_reachable(address: str) -> None:
    """InputError unless a Dask scheduler answers at ``address``. Probed before the
    Client, since a Client that fails to connect then waits twice the timeout more in its
    finalizer and prints a traceback; on a thread of its own, so that it works under a
    running event loop (a notebook's)."""
    from distributed.security import Security

    args = Security().get_connection_args("client")
    with ThreadPoolExecutor(1) as pool:
        try:
            pool.submit(asyncio.run, _handshake(address, args)).result()
        except Exception as exc:  # OSError, ValueError, or garbage from a non-Dask service
            raise InputError("scheduler", f"no Dask scheduler answers at {address!r} "
                                          f"({type(exc).__name__}: {exc}); "
                                          f"give a running scheduler's address "
                                          f"(tcp://host:8786) or {LOCAL!r}") from None


@contextlib.contextmanager
def _client(scheduler: str):
    """A Client of the cluster at ``scheduler`` (or of a LocalCluster), closed after."""
    dd = _dask()
    if scheduler == LOCAL:  # its HTTP server on a free port, not on 8787 (warns if taken)
        with dd.LocalCluster(processes=True, threads_per_worker=1, dashboard_address=":0") \
                as cluster, dd.Client(cluster, set_as_default=False) as client:
            yield client
    else:
        _check_reachable(scheduler)
        with dd.Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False) as client:
            yield client


def _run_providing(provided: list[str], function, job):
    """``function(job)`` on a worker that knows the systems provided here
    (``systems.provide``): unpickling a job imports only the modules it names."""
    for package in provided:
        systems.provide(package)
    return function(job)


def map_jobs(function, jobs, scheduler: str, on_done) -> None:
    """Run ``function(job)`` for each of ``jobs`` on the Dask cluster at ``scheduler``
    (an address or ``"local"``) and call ``on_done(job, result)`` here as each finishes
    (see the module docstring); no jobs: nothing is started."""
    jobs = list(jobs)
    if not jobs:
        return
    with _client(scheduler) as client:
        provided = list(systems.PROVIDED)
        futures = {client.submit(_run_providing, provided, function, job, pure=False): job
                   for job in jobs}
        for future in _dask().as_completed(futures, loop=client.loop):
            job = futures.pop(future)
            result = future.result()
            future.release()
            on_done(job, result)
