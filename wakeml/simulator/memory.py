"""Freed memory kept for reuse: the C allocator tuned for the simulator's large temporaries.

A scene allocates and frees a few hundred tensors of 0.1-3 MB (a 294^2 float32 plane is
0.35 MB). glibc's ``malloc`` serves blocks above its mmap threshold (128 kB at first, raised
adaptively) from fresh pages and trims freed memory at the top of its heap back to the
system, so the next such tensor faults its pages in, zeroed, again: 4,000-8,000 page faults a
scene here, a fifth of a `fast` scene's time. With the mmap threshold at its 32 MiB ceiling
and trimming off, freed blocks stay in the heap and are reused. The cost is that the process
keeps the memory of its largest moment (tens of MB per simulator). The setting is the
process's, so the rest of it (training, in the same process) is served the same way.
"""

import ctypes
import functools

M_TRIM_THRESHOLD = -1
"""``mallopt`` parameter: free memory at the heap's top beyond this is returned to the system."""

M_MMAP_THRESHOLD = -3
"""``mallopt`` parameter: blocks at least this large get their own pages (and lose them when freed)."""

MMAP_THRESHOLD_BYTES = 32 * 1024 * 1024
"""The largest mmap threshold glibc accepts on 64-bit machines: every tensor of a ``standard``
scene, and of a batch of 8, is below it."""

TRIM_THRESHOLD_BYTES = 2**31 - 1
"""Trimming off, in effect (the largest value the C ``int`` holds)."""


@functools.cache
def reuse_freed_memory() -> bool:
    """Keep freed memory in the process's heap for reuse (``sim.reuse_memory``), once per process.

    Returns:
        Whether the allocator took the settings: False where the C library has no
        ``mallopt`` (macOS, Windows) or ignores it (musl), which changes nothing else.
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    # Both are set or neither matters: a high threshold alone still trims the heap's top.
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(
        mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)
    )
