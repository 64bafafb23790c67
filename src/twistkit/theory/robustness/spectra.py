"""The spectra of the twisted state the robustness formulas use, and the checks of
their arguments.

:func:`twisted_spectrum` (exact, finite n), :func:`cl_twisted_spectrum` (the CL's, with its
accumulation point) and :func:`jacobian_row` (the circulant Jacobian's first row).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.theory.spectrum import circulant_eigenvalues

__all__ = [
    "nonneg",
    "check_spectrum",
    "twisted_spectrum",
    "cl_twisted_spectrum",
    "jacobian_row",
]


def nonneg(value: Any, name: str, *, positive: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a finite number", "not a number") from None
    ok = math.isfinite(x) and (x > 0 if positive else x >= 0)
    if not ok:
        raise ParameterError(name, value, f"a finite number {name} {'>' if positive else '>='} 0")
    return x


def check_spectrum(lam) -> np.ndarray:
    """``lam`` as a 1-D complex array of at least one eigenvalue (:class:`ParameterError`
    naming ``eigenvalues`` otherwise).

    Examples
    --------
    >>> check_spectrum([-1.0, -2.0]).dtype
    dtype('complex128')
    """
    lam = np.asarray(lam, dtype=complex)
    if lam.ndim != 1 or lam.size < 1:
        raise ParameterError("eigenvalues", lam.shape, "a 1-D array of n eigenvalues")
    return lam


def _graph(params, graph):
    from twistkit.graphs import Coupling, make_graph

    if isinstance(graph, Coupling):
        if graph.n != params.n:
            raise ParameterError("graph", graph.n, f"a graph with n = {params.n} nodes")
        return graph
    return make_graph(graph, params.n, params.kappa)


def _circulant_weights(params, graph) -> np.ndarray:
    g = _graph(params, graph)
    if not g.circulant:
        raise ParameterError("graph", g.kind, "a circulant graph (ring, complete)",
                             "not circulant")
    return np.asarray(g.offset_weights(), dtype=float)


def twisted_spectrum(params, graph="ring", *, b1: float | None = None) -> np.ndarray:
    r"""Exact spectrum $\lambda_m$ of the network's Jacobian at the twisted state, $m = 0..n-1$.

    The Jacobian is circulant on a ring or complete graph, so its eigenvalues are the DFT of
    its first row (:func:`jacobian_row`) shifted by the feedback:
    $\lambda_m = a_m - b_1$, with $a_0 = 0$.

    Parameters
    ----------
    params : Params
        The parameters (``n``, ``q``, ``kappa``, ``sigma``, ``b1``).
    graph : str or Coupling
        A circulant graph: ``"ring"`` or ``"complete"``.
    b1 : float, optional
        The gain; defaults to ``params.b1`` (``b1=0`` gives the spectrum $a_m$ without
        feedback, the input of :func:`critical_delay` and :func:`heterogeneity_margin`).

    Returns
    -------
    ndarray of complex, shape (n,)

    Examples
    --------
    >>> import twistkit as tk
    >>> lam = twisted_spectrum(tk.Params(n=8, kappa=0.25, b1=0.1))
    >>> complex(lam[0])
    (-0.1+0j)
    """
    b = params.b1 if b1 is None else nonneg(b1, "b1")
    return circulant_eigenvalues(_circulant_weights(params, graph), params.q, params.sigma, b)


def cl_twisted_spectrum(q: int, kappa: float, sigma: float, b1: float = 0.0,
                        l_max: int = 4096) -> np.ndarray:
    """CL spectrum of section 3 as one array: modes ``l = 0, +-1, ..., +-l_max`` and the limit.

    :func:`twistkit.theory.spectrum.cl_eigenvalues` for ``exp(+2 pi i l x)``, their complex
    conjugates for ``exp(-2 pi i l x)``, and the accumulation point
    ``chi_1(inf) cos(sigma) - b1`` (real: ``chi_2 -> 0``) that the modes ``l -> inf``
    approach, so that infima over modes (:func:`critical_delay`, :func:`noise_msd_cl`) are
    attained on the array.
    """
    from twistkit.theory.spectrum import chi1_limit, cl_eigenvalues

    b = nonneg(b1, "b1")
    l = np.arange(0, int(l_max) + 1)
    lam = np.asarray(cl_eigenvalues(l, q, kappa, sigma, b), dtype=complex)
    lim = chi1_limit(q, kappa) * math.cos(sigma) - b
    return np.concatenate([lam, np.conj(lam[1:]), [lim + 0j]])


def jacobian_row(params, graph="ring") -> np.ndarray:
    r"""First row $c(d)$ of the circulant Jacobian at the twisted state, without feedback.

    $(Jx)_k = \sum_d c(d)\, x_{k+d}$ with $c(d) = w(d)\cos(2\pi q d/n + \sigma)/n$ for
    $d \ne 0$ and $c(0) = -\sum_{d \ne 0} c(d)$ (the network linearised about the target,
    the same row as :meth:`twistkit.KuramotoProblem.jacobian`). Its DFT
    $\sum_d c(d)\, e^{2\pi i m d/n}$ is :func:`twisted_spectrum` at ``b1=0``.

    Parameters
    ----------
    params : Params
        The parameters (``n``, ``q``, ``kappa``, ``sigma``).
    graph : str or Coupling
        A circulant graph: ``"ring"`` or ``"complete"``.

    Returns
    -------
    ndarray, shape (n,)
        $c(0), \dots, c(n-1)$; the row sums to zero.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> p = tk.Params(n=8, q=1, kappa=0.25, sigma=0.0)
    >>> row = jacobian_row(p)
    >>> bool(abs(row.sum()) < 1e-15)
    True
    >>> bool(np.allclose(np.fft.fft(row), twisted_spectrum(p, b1=0.0)))
    True
    """
    w = _circulant_weights(params, graph)
    n = w.size
    d = np.arange(n)
    c = w * np.cos(2 * np.pi * params.q * d / n + params.sigma) / n
    c[0] = 0.0
    c[0] = -c.sum()
    return c
