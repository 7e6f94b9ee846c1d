"""The process's simulation threads, kept for its life, so that a fork never meets one exiting.

A batch's parts run in Python threads (``SarSimulator.batch_threads``). Threads made for one
call and ended after it race a later ``fork``: a thread that has run MKL's FFTs frees its
buffers in its exit handlers, under a lock of MKL's memory accounting, after Python has
already counted it joined. A child forked in that moment (a DataLoader worker, started
right after a batch simulated in the training process) inherits the lock held, and its first
new FFT plan spins on it for ever. Here 6 of 30 forks right after such a batch hung in one
run and 7 of 40 in another; none did with 50 ms between the batch and the fork, nor with the
threads kept (``tests/simulator/test_threads.py`` forks 20 times). Threads that live as long
as the process are idle, not inside MKL, whenever the caller forks.
"""

import os
import threading
from concurrent.futures import ThreadPoolExecutor

_LOCK = threading.Lock()
_pool: ThreadPoolExecutor | None = None
_owner: int | None = None
"""The process whose pool ``_pool`` is: a forked child's copy is its parent's."""


def simulation_pool(width: int) -> ThreadPoolExecutor:
    """This process's pool of simulation threads; its threads start as calls need them and are
    kept until the process exits.

    A forked child gets a pool of its own at its first call: the copy it inherited holds no
    threads there.

    Args:
        width: the most threads the pool holds (``MAX_BATCH_THREADS``, the only caller's); it
            sizes the pool when one is made, and a later call's is not looked at.
    """
    global _pool, _owner
    with _LOCK:
        if _pool is None or _owner != os.getpid():
            _pool = ThreadPoolExecutor(max_workers=width, thread_name_prefix="wakeml-simulate")
            _owner = os.getpid()
        return _pool
