"""Basins of attraction of twisted states: sample initial states, integrate, classify, count.

A basin experiment draws ``samples`` initial states of the KM on a ring (eq. (1), in
the frame of the q-twisted target, :class:`twistkit.KuramotoProblem`), integrates each one in
segments until its class stops changing (at most up to ``t_max``), classifies the final state
and reports the fraction of samples in every class with Wilson 95 % intervals.  With
``b1 = b3 = 0`` the model is the uncontrolled Kuramoto model and the target only fixes the
frame (the classical basin experiment of Wiley, Strogatz & Girvan, Chaos 16, 015103 (2006)).

Sampling (:func:`initial_deviation`)
    Sample ``i`` is drawn by ``numpy.random.default_rng([seed, i])``, so every sample is
    reproducible from ``(seed, i)`` alone, whatever the number of samples, threads or tasks.
    ``uniform``: independent uniform phases on the torus, represented by the deviation from
    the target nearest to zero, ``v in [-pi, pi)``; ``paper``: the paper's box ``v`` uniform on
    ``[-s pi, s pi]`` (section 5, ``s = spread``); ``gaussian``: ``v ~ N(0, s^2)``.  As
    distributions, ``uniform`` and ``paper`` with ``s = 1`` coincide (both are uniform on the
    torus); they use different random streams.

Classification (:func:`classify_state`)
    The winding number of the phases ``u`` on the ring (:func:`winding_number`), the
    deviation from the nearest twisted state of that winding, the leading-term amplitude
    ``r`` (eq. (28), projected on that winding) and its rates of change computed from the
    vector field.  Kinds: ``twisted`` (deviation below ``tol_twisted``), ``modulated``
    (stationary in a rotating frame: spread of the phase velocities below ``tol_steady``),
    ``oscillating`` (``r`` steady, ``psi`` rotating), ``other`` (none of these).  A sample is
    *settled* when two consecutive segment ends give the same class (and the kind is not
    ``other``); its time to classification is the first of these times.  A sample that never
    settles before ``t_max`` keeps the class of its last state and is counted as
    *unclassified* (``settled = False``); no sample is ever dropped.

    Certificate for the classical ring: on the uncontrolled nearest-neighbour ring with
    ``sigma = 0`` (``p = 1``, ``b1 = b3 = 0``) the neighbour differences ``d_k`` obey the
    discrete heat equation ``d'_k = (sin d_{k+1} - 2 sin d_k + sin d_{k-1}) / n``; by the
    maximum principle ``max_k |d_k|`` cannot grow while it is below ``pi/2``, so once
    ``max_k |d_k| < pi/2`` the winding number is fixed forever and the state converges to
    the twisted state of that winding (the only equilibria there).  Such samples are settled
    as ``twisted`` at that time (``certified = True``), which avoids integrating the slow
    diffusive tail (relaxation time ``~ n^3 / (4 pi^2)``).

Execution
    Samples run through the solver door's batched stepper (:class:`twistkit.solve.BatchStepper`,
    the compiled DOP853, which releases the GIL), ``workers`` threads sharing the samples
    (:mod:`~twistkit.experiments.basin.run`).  Grids (:func:`run_basin_grid`) are Dask tasks,
    one per grid point, in a durable store (one JSON file per finished point, a
    configuration hash refusing a mismatched store), resumable after a kill like
    :mod:`twistkit.experiments.sweep` (:mod:`~twistkit.experiments.basin.grid`).

Options (:mod:`~twistkit.experiments.basin.options`)
    :class:`BasinOptions` groups :class:`Sampling`, :class:`Schedule`,
    :class:`Classification` and the integrator's step control; ``BasinOptions(samples=100,
    t_max=5000)`` sets fields by their own names.

This package only re-exports.
"""

from __future__ import annotations

from twistkit.experiments.basin.classify import (
    Z95,
    StateClass,
    classify_state,
    initial_deviation,
    wilson_interval,
    winding_number,
)
from twistkit.experiments.basin.grid import (
    GRID_NAMES,
    STORE_FORMAT,
    BasinGridResult,
    open_basin_store,
    run_basin_grid,
)
from twistkit.experiments.basin.options import (
    INIT_KINDS,
    KINDS,
    BasinOptions,
    Classification,
    Sampling,
    Schedule,
)
from twistkit.experiments.basin.result import BasinResult
from twistkit.experiments.basin.run import SAMPLE_BYTES, THREAD_ROWS, check_basin, run_basin

__all__ = [
    "check_basin",
    "INIT_KINDS",
    "KINDS",
    "GRID_NAMES",
    "STORE_FORMAT",
    "SAMPLE_BYTES",
    "THREAD_ROWS",
    "Z95",
    "BasinOptions",
    "Sampling",
    "Schedule",
    "Classification",
    "StateClass",
    "BasinResult",
    "BasinGridResult",
    "initial_deviation",
    "winding_number",
    "classify_state",
    "wilson_interval",
    "run_basin",
    "run_basin_grid",
    "open_basin_store",
]
