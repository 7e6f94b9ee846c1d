"""The process's simulation threads, kept for its life, so that a fork never meets one exiting.

A batch's parts run in Python threads (``SarSimulator.batch_threads``). Threads made for one
call and ended after it race a later ``fork``: a thread that has run MKL's FFTs frees its
buffers in its exit handlers, under a lock of MKL's memory accounting, after Python has
already counted it joined. A child forked in that moment (a DataLoader worker, started
right after a batch simulated in the training process) inherits the lock held, and its first
new FFT plan spins on it for ever: 7 of 40 forks right after such a batch hung here, none
with the threads kept, or with 50 ms between the batch and the fork (tested). Threads that
live as long as the process are idle, not inside MKL, whenever the caller forks.
"""

import os
import threading
from concurrent.futures import ThreadPoolExecutor

_LOCK = threading.Lock()
_pool: ThreadPoolExecutor | None = None
_owner: int | None = None
"""The process whose pool ``_pool`` is: a forked child's copy is its parent's."""


def simulation_pool(width: int) -> ThreadPoolExecutor:
    """This process's pool of simulation threads, ``width`` threads at most; its threads start
    as calls need them and are kept until the process exits.

    A forked child gets a pool of its own at its first call: the copy it inherited holds no
    threads there.

    Args:
        width: the most threads one call runs in (``MAX_BATCH_THREADS``).
    """
    global _pool, _owner
    with _LOCK:
        if _pool is None or _owner != os.getpid():
            _pool = ThreadPoolExecutor(max_workers=width, thread_name_prefix="wakeml-simulate")
            _owner = os.getpid()
        return _pool
