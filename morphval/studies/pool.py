"""A pool of worker processes that die with their parent.

``map_jobs(function, jobs, workers, on_done, lock_fd)`` runs ``function(job)`` for every
job, on ``workers`` processes (in this process where one worker or one job), and calls
``on_done(job, result)`` here as each finishes; the local twin of
``morphval.distributed.map_jobs``. Each worker dies with the process that started it:
the kernel's parent-death signal (``PR_SET_PDEATHSIG`` on Linux) and a thread watching
its parent's pid (elsewhere, or if the signal cannot be armed), so a sweep killed with
SIGKILL leaves no orphans. A worker drops its inherited descriptor of the folder's lock
(``store.locked``), so that only the sweep's own process holds it. An exception from a
job or from ``on_done`` cancels the jobs not started and propagates.
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

#: how often [s] a worker checks that its parent still lives (where the
#: kernel's parent-death signal is not to be had)
PARENT_POLL = 0.5
#: prctl's option that arms the parent-death signal (linux/prctl.h)
PR_SET_PDEATHSIG = 1


def watch_parent(parent: int) -> None:
    """Exit this process (at once, no cleanup) when its parent is no longer ``parent``."""
    while True:
        time.sleep(PARENT_POLL)
        if os.getppid() != parent:
            os._exit(1)


def worker_init(parent: int, lock_fd: int | None, lock_id: tuple | None) -> None:
    """A worker's start: die with the sweep's process (the kernel's parent-death signal
    on Linux, and a thread watching the parent's pid), leave a Ctrl-C to it (the
    terminal sends SIGINT to every worker too: the sweep cancels the points not begun,
    the running ones finish and are saved, and no worker prints a traceback), and drop
    the inherited descriptor of the folder's lock (``lock_id``: its device and inode), so
    that only the sweep itself holds it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)
    threading.Thread(target=watch_parent, args=(parent,), daemon=True,
                     name="morphval-watch-parent").start()
    if lock_fd is not None:
        with contextlib.suppress(OSError):
            st = os.fstat(lock_fd)
            if (st.st_dev, st.st_ino) == lock_id:
                os.close(lock_fd)


def map_jobs(function, jobs, workers: int, on_done, lock_fd: int | None = None) -> None:
    """``on_done(job, function(job))`` for each of ``jobs``, on ``workers`` processes
    (module docstring); ``function`` must be a module-level function (it is pickled)."""
    jobs = list(jobs)
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            on_done(job, function(job))
        return
    lock_id = None
    if lock_fd is not None:
        st = os.fstat(lock_fd)
        lock_id = (st.st_dev, st.st_ino)
    pool = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), initializer=worker_init,
                               initargs=(os.getpid(), lock_fd, lock_id))
    try:
        futures = {pool.submit(function, job): job for job in jobs}
        for future in as_completed(futures):
            on_done(futures[future], future.result())
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
