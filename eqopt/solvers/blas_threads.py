"""scipy's bundled OpenBLAS on one thread for a block of O(N) banded work (:func:`single_blas_thread`).

The string's linear algebra is banded (LAPACK dgbtrf / dgbtrs, bandwidth ~5) or memory-bound (ARPACK's
reorthogonalisation, dgemv on an n x 20 block): a second BLAS thread gains nothing there, and on a loaded
machine OpenBLAS's threads wait for each other.  Measured on the shared 2-core machine (the disk of
``studies/bench_disk.py``): at N = 3 10^4 ARPACK's own time 0.43 s with two threads against 0.034 s with one.
The Newton states came out identical to the last bit either way, the sparse stability's eigenvalues equal to
1.6e-10 of themselves (ARPACK's dgemv sums in another order; its tolerance is 1e-8).
"""

from __future__ import annotations

from contextlib import contextmanager
from functools import lru_cache

__all__ = ["single_blas_thread"]


@contextmanager
def single_blas_thread():
    """scipy's bundled OpenBLAS on one thread inside the block, the previous count restored after (a no-op
    where scipy links another BLAS; see the module docstring)."""
    controls = _blas_thread_controls()
    saved = [get() for get, _set in controls]
    for _get, set_threads in controls:
        set_threads(1)
    try:
        yield
    finally:
        for (_get, set_threads), n in zip(controls, saved):
            set_threads(n)


@lru_cache(maxsize=1)
def _blas_thread_controls() -> tuple:
    """(get, set) of the thread count of every OpenBLAS in scipy's bundled libraries (``scipy.libs``, where
    ARPACK's and LAPACK's BLAS calls go); empty when there is none (a scipy built on another BLAS)."""
    import ctypes
    import glob
    import os
    import scipy
    out = []
    libs = os.path.join(os.path.dirname(os.path.dirname(scipy.__file__)), "scipy.libs")
    for path in sorted(glob.glob(os.path.join(libs, "*openblas*.so*"))):
        try:
            lib = ctypes.CDLL(path)   # already loaded by scipy: the same library, not a second copy
        except OSError:
            continue
        for prefix in ("scipy_openblas", "openblas"):
            get, set_threads = (getattr(lib, f"{prefix}_get_num_threads", None),
                                getattr(lib, f"{prefix}_set_num_threads", None))
            if get is not None and set_threads is not None:
                get.restype, get.argtypes = ctypes.c_int, []
                set_threads.restype, set_threads.argtypes = None, [ctypes.c_int]
                out.append((get, set_threads))
                break
    return tuple(out)
