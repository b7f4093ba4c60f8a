"""One BLAS thread while the blocked distance products run.

The density-peaks passes issue many products of 256 rows against a few thousand columns.
OpenBLAS splits each one over its worker threads and waits for the slowest; when the cores
are busy (Blender's own threads, other processes) a worker that is not scheduled holds up
every product, and the products are too small for the split to gain much when the cores
are free. So while they run, the process's OpenBLAS (found among the loaded libraries, as
numpy's wheels and Blender's numpy link it) is set to one thread, and set back afterwards.
Any other BLAS (reference BLAS, Accelerate, MKL) is left as it is.
"""

from __future__ import annotations

import ctypes
import functools
from contextlib import contextmanager

__all__ = ["single_blas_thread", "openblas_threads"]

_NAMES = [(f"{p}_get_num_threads{s}", f"{p}_set_num_threads{s}")
          for p in ("scipy_openblas", "openblas") for s in ("64_", "")]


@functools.lru_cache(maxsize=1)
def _openblas():
    """``(get, set)`` of the loaded OpenBLAS's thread count, or None."""
    try:
        with open("/proc/self/maps") as fh:
            paths = sorted({line.split()[-1] for line in fh
                            if "openblas" in line.lower() and line.split()[-1].startswith("/")})
    except OSError:
        return None
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for get_name, set_name in _NAMES:
            get, put = getattr(lib, get_name, None), getattr(lib, set_name, None)
            if get is not None and put is not None:
                get.restype, get.argtypes = ctypes.c_int, []
                put.restype, put.argtypes = None, [ctypes.c_int]
                return get, put
    return None


def openblas_threads():
    """The loaded OpenBLAS's thread count, or None when there is no OpenBLAS."""
    fns = _openblas()
    return None if fns is None else int(fns[0]())


@contextmanager
def single_blas_thread():
    """Run the body with OpenBLAS on one thread (no-op without OpenBLAS or with one thread)."""
    fns = _openblas()
    before = int(fns[0]()) if fns is not None else 1
    if before <= 1:
        yield
        return
    fns[1](1)
    try:
        yield
    finally:
        fns[1](before)
