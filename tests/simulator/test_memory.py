import platform
import resource

import pytest
import torch

from wakeml.simulator.memory import reuse_freed_memory


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="mallopt is glibc's")
def test_freed_tensors_are_reused_without_faulting_their_pages_in_again():
    assert reuse_freed_memory()
    torch.zeros(768 * 1024)  # a 3 MiB block, once, so the heap holds one
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(100):
        torch.zeros(768 * 1024)  # zeroing touches every page: 768 faults each if they were new
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    # At most one block's first touch; without the setting, glibc faulted in 5,000-6,000 pages
    # here over the hundred.
    assert faults <= 2 * 768, faults
