"""Keep BLAS single-threaded: our matrices are small and per-frame.

Multi-threaded OpenBLAS spends far more time waking threads than computing on
matrices of a few hundred rows: a (1000 x 6) @ (6 x 88) product took 5.8 ms with
threads and 0.15 ms without on the 2-core development machine. skier-pin therefore
limits BLAS to one thread at import (``SKIER_PIN_BLAS_THREADS`` overrides; ``0``
leaves the library's setting alone). Parallelism belongs at the level of trials.
"""

from __future__ import annotations

import os


def limit_blas_threads() -> None:
    n = int(os.environ.get("SKIER_PIN_BLAS_THREADS", "1"))
    if n <= 0:
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - a declared dependency
        return
    threadpool_limits(limits=n, user_api="blas")
