"""The jobs ``test_distributed`` gives its cluster's workers, in a module of their own: a
worker imports the module of a job's function to unpickle it, and this one imports the
standard library only, where the test module imports the package's study stack (2 s of
a worker's start-up, paid again by the worker that replaces a killed one)."""
import os
import signal
import time


def square_or_die(job):
    """``x * x`` of ``job = (folder, name, x)``, each run logged to ``folder/name``; the
    job named "killer" kills its own worker process the first time it runs (a marker
    file in ``folder`` tells)."""
    folder, name, x = job
    with open(os.path.join(folder, name), "a") as f:
        f.write(f"{os.getpid()}\n")
    marker = os.path.join(folder, "killed")
    if name == "killer" and not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.2)  # a sweep, not a burst: the others run while the worker is lost
    return x * x


def runs(folder, name):
    """How many times the job ``name`` ran (its log's lines)."""
    with open(os.path.join(folder, name)) as f:
        return len(f.read().split())
