"""Constants shared by the compiled kernels and their callers (this module imports no numba).

The integrator (:mod:`twistkit.solve.kernels.integrator`) and the ahead-of-time copies of
the kernels (:mod:`twistkit.solve.kernels._native`) need the sizes of the work rows and the
status codes without importing numba, whose start-up costs a few tenths of a second.
"""

from __future__ import annotations

#: Block length of the block sums used to re-sum the sliding window.
BLOCK = 256
#: The sliding window sum is recomputed from the block prefix sums at every multiple of
#: RESUM (also where the parallel chunks of pass 2 start, so serial and parallel agree).
RESUM = 4096
#: Nodes per piece of the ring's pass 2 (running sums and coupling, L1-resident).
SEG = 1024
#: Nodes per run of the window differences of the ring's pass 2 on one core (a multiple of
#: RESUM; the work rows ``bc, bs`` carry this much scratch each).  The result does not
#: depend on it.
DIFF_RUN = 4 * RESUM

#: Status codes returned by the compiled ``advance`` functions.
RUNNING, FINISHED, TOO_SMALL, STIFF = 0, 1, 2, 3
#: Stage rows of DOP853 with its dense-output stages (Hairer's 16).
N_EXT = 16
#: Stage rows of the lean layout (no output inside a step; ``_dop853.LEAN_SLOT``).
LEAN_ROWS = 9
#: Row of ``K`` that holds the candidate ``y_new`` in the lean layout (stage 4's row, free
#: once stage 12 is formed, which on the stiffness test's steps keeps its argument there
#: until then); the integrator passes this row as ``ynew``.
LEAN_YNEW_ROW = 3


def work_len(n: int) -> int:
    """Length of the work rows ``bc, bs`` for ``n`` nodes (block sums and ring scratch).

    Examples
    --------
    >>> work_len(1000) == 1000 // BLOCK + 2 + DIFF_RUN
    True
    """
    return n // BLOCK + 2 + DIFF_RUN


def par_run(n: int) -> int:
    """Nodes per chunk of the threaded ring pass 2: :data:`RESUM` up to ``16 RESUM`` nodes,
    then up to :data:`DIFF_RUN` (long runs, at least 16 chunks for the threads).

    Examples
    --------
    >>> par_run(100_000) == RESUM, par_run(10**7) == DIFF_RUN
    (True, True)
    """
    return RESUM * max(1, min(DIFF_RUN // RESUM, n // (16 * RESUM)))
