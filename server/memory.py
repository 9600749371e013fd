"""Keep a long-running server's memory at its working size (glibc's allocator settings).

glibc serves a large block (above its mmap threshold) by mmap and returns it to
the system when freed, but it then raises that threshold to the freed block's
size, so later blocks of that size come from the heap, whose freed pages are
seldom returned. Every browser that opens the explorer makes a few ~10 MB
blocks (viser reads plotly.js and encodes it for that browser); with the
dynamic threshold the scene process grew from 225 to 434 MB over 100 visits
and kept it; with a fixed 1 MB threshold and two arenas it stayed at 141-144 MB
(10 rounds of 10 browsers, 10 s each). No effect (and no error) off glibc.
"""
from __future__ import annotations

import ctypes
import ctypes.util

M_ARENA_MAX = -8
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_BYTES = 1 << 20
ARENAS = 2


def return_memory_to_os() -> bool:
    """Fix glibc's mmap threshold at 1 MB and use two arenas; True if applied."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False                        # not glibc (musl, macOS, Windows): nothing to tune
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(mallopt(M_ARENA_MAX, ARENAS))
