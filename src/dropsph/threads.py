"""Thread use of the numerical libraries during a time step.

numba's kernels run on ``numba.get_num_threads()`` threads.  numpy's vector products (the dot
products and norms of the Krylov solvers) go to OpenBLAS, whose own threads, once woken, keep
spinning for a while after each call and take the cores from numba's: on the 2-D droplet of
64k particles the parallel product with the PPE matrix took 13 ms inside CG with OpenBLAS on
two threads and 6 ms with it on one, and the whole step 1.77 s against 1.46 s (2 cores,
benchmarks/README.md).  The vectors of a step are too short for threaded BLAS to pay, so a step
runs BLAS in the calling thread (:func:`serial_blas`), through threadpoolctl.
"""

from __future__ import annotations

from threadpoolctl import ThreadpoolController

_CONTROLLER: ThreadpoolController | None = None


def serial_blas():
    """Context manager: BLAS on one thread inside it, its former thread counts restored after."""
    global _CONTROLLER
    if _CONTROLLER is None:
        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api="blas")
