"""The simulation threads live as long as the process, so a child forked after a threaded batch runs."""

import os
import signal
import time

import pytest
import torch

from tests.conftest import SMALL_SIM
from tests.simulator.test_golden import SCENES
from wakeml import SarSimulator
from wakeml.simulator.threads import simulation_pool

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="forking is POSIX's")


def _hung_children(simulator: SarSimulator, forks: int, timeout_s: float) -> int:
    """How many of ``forks`` children, each forked right after a threaded batch, do not finish
    a new FFT plan within ``timeout_s`` (they are killed)."""
    hung = 0
    for i in range(forks):
        simulator.simulate([*SCENES, SCENES[1]])
        pid = os.fork()
        if pid == 0:  # the child: a plan of a shape not seen, as a DataLoader worker's first scene makes
            torch.set_num_threads(1)
            torch.fft.ifft2(torch.ones(1, 50 + i, 48, dtype=torch.complex64))
            os._exit(0)
        deadline = time.monotonic() + timeout_s
        while os.waitpid(pid, os.WNOHANG) == (0, 0):
            if time.monotonic() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                hung += 1
                break
            time.sleep(0.005)
    return hung


def test_a_child_forked_right_after_a_threaded_batch_makes_its_ffts():
    # With threads made and ended per call, 6 of 30 such children hung in MKL's memory
    # accounting here (a lock taken by an exiting thread's buffer release): all 20 forks
    # below would then finish by chance in about one run of 50 to 90.
    previous = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        simulator = SarSimulator(SMALL_SIM)
        assert simulator.batch_threads(3) == 2
        assert _hung_children(simulator, forks=20, timeout_s=5.0) == 0
    finally:
        torch.set_num_threads(previous)


def test_the_pool_is_kept_and_a_forked_child_makes_its_own():
    pool = simulation_pool(2)
    assert simulation_pool(2) is pool
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        own = simulation_pool(2)
        works = own is not pool and own.submit(lambda: 7).result(timeout=10) == 7
        os.write(write, b"1" if works else b"0")
        os._exit(0)
    os.close(write)
    os.waitpid(pid, 0)
    assert os.read(read, 1) == b"1"
    os.close(read)
