import platform
import resource
import subprocess
import sys

import pytest

BLOCK_PAGES = 768
"""4 kB pages of one 3 MiB float32 block, the size of a ``standard`` scene's larger temporaries."""

CHURN = f"""
import resource, sys, torch
from wakeml.simulator.memory import reuse_freed_memory
if sys.argv[1] == "1":
    assert reuse_freed_memory()
torch.set_num_threads(1)  # zeroing in this thread, whose faults alone are counted


def churn(rounds):
    for _ in range(rounds):  # a scene's pattern: several large temporaries live, then freed
        blocks = [torch.zeros({BLOCK_PAGES} * 1024) for _ in range(8)]
        del blocks


churn(1)
before = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
churn(20)
print(resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - before)
"""


def _faults_of_churn(reuse: bool) -> int:
    # A fresh process each way: the setting is the whole process's and cannot be undone, and
    # what a worker's earlier tests left in its heap made an in-process count flaky.
    done = subprocess.run(
        [sys.executable, "-c", CHURN, "1" if reuse else "0"], capture_output=True, text=True, check=True
    )
    return int(done.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(
    platform.libc_ver()[0] != "glibc" or not hasattr(resource, "RUSAGE_THREAD"),
    reason="mallopt is glibc's; the count is Linux's per-thread one",
)
def test_freed_tensors_are_reused_without_faulting_their_pages_in_again():
    kept = _faults_of_churn(reuse=True)
    trimmed = _faults_of_churn(reuse=False)
    # Eight 3 MiB blocks made and freed twenty times: with the setting at most about one
    # block's first touch (768 here); without it glibc gave 6,900-122,000 faults, its heap
    # trimmed and refaulted as the rounds go.
    assert kept <= 2 * BLOCK_PAGES, kept
    assert trimmed >= 8 * BLOCK_PAGES, f"the count cannot tell the setting apart: {trimmed} faults without it"
