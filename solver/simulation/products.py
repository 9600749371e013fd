"""Two helpers of the simulator's linear algebra: a matrix product kept on one BLAS thread, a small cache."""
from __future__ import annotations

import numpy as np


def mm(A, B, out=None):
    """``A @ B`` (A 2-D) in blocks of rows small enough for OpenBLAS to run each on one thread.

    OpenBLAS threads a gemm above m n k = 4 x 65536 and a gemv above m n = 4 x 2304
    (GEMM_MULTITHREAD_THRESHOLD 4); for these shapes the threads cost more than they
    give, and on a loaded machine a threaded product of 0.2 ms took up to 8 ms.
    """
    m, k = A.shape
    r = (9216 // k) if B.ndim == 1 else (262144 // (k * B.shape[1]))
    if A.dtype.kind == "c" or B.dtype.kind == "c":
        r //= 4
    r = max(1, r)
    if m <= r:
        return np.matmul(A, B, out=out)
    if out is None:
        out = np.empty((m,) + B.shape[1:], dtype=np.result_type(A, B))
    for i in range(0, m, r):
        np.matmul(A[i:i + r], B, out=out[i:i + r])
    return out


def remember(cache: dict, key, value, size: int = 16):
    """Put ``value`` in a small dict cache, dropping the oldest entry when it is full."""
    if len(cache) >= size:
        try:                                            # the oldest (another thread may be at it too)
            cache.pop(next(iter(cache)))
        except (KeyError, RuntimeError, StopIteration):
            pass
    cache[key] = value
    return value
