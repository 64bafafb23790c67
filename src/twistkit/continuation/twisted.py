"""The twisted-state branch ``v = 0``: stability from the exact spectrum, no Newton needed.

``v = 0`` solves the KM (circulant graphs, network target) and the CL for every parameter
value, so the branch is known; only its stability changes.  The spectrum is the exact one of
:mod:`twistkit.theory.spectrum`: the FFT of the circulant KM Jacobian
(:func:`~twistkit.theory.spectrum.circulant_eigenvalues`) and, for the CL, the eigenvalues
``lambda_l`` of section 3 (:func:`~twistkit.theory.spectrum.cl_eigenvalues`) for the modes
the discretisation resolves.  The crossings in ``b1`` are
:func:`~twistkit.theory.spectrum.critical_b1` / ``finite_n_critical_b1`` per mode
(``b1_l = Re lambda_l(b1 = 0)``); in other parameters they are located by Brent's method
on ``Re lambda_l``.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize as sopt

from twistkit.continuation.branches import Branch, Event
from twistkit.continuation.options import ContinuationOptions
from twistkit.errors import ParameterError
from twistkit.models.base import Problem
from twistkit.params import Params
from twistkit.theory import spectrum as sp

__all__ = ["twisted_spectrum", "twisted_branch", "critical_points", "first_instability"]


def _params_at(problem: Problem, param: str, value: float) -> Params:
    return problem.params.replace(**{param: float(value)})


def twisted_spectrum(problem: Problem, param: str, value: float) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues ``lambda_l`` and modes ``l`` of the twisted state at ``param = value``.

    All ``n`` modes ``l = 0..n-1`` of the circulant linearisation (``l`` and ``n - l``
    conjugate; for the CL, ``n - l`` is the mode ``-l`` of the grid), by FFT of the problem's
    :meth:`circulant_row` (:func:`twistkit.theory.spectrum.circulant_eigenvalues`): exact for
    the network, and for the CL on every mode the grid resolves.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=16)
    >>> lam, l = twisted_spectrum(prob, "b1", 0.2)
    >>> float(lam[l == 0][0].real)
    -0.2
    """
    p = _params_at(problem, param, value)
    # kappa changes the coupling itself (the CL's kernel); the gains and sigma do not
    row = (problem.with_params(p) if param == "kappa" else problem).circulant_row()
    if row is None:
        raise ParameterError("graph", problem.describe().get("graph", {}).get("kind", "?"),
                             "a circulant coupling (ring, complete, a kernel's ring, the CL)",
                             "not circulant")
    lam = sp.circulant_eigenvalues(row, p.q, p.sigma, p.b1)
    return np.asarray(lam), np.arange(problem.n)


def _max_re(problem: Problem, param: str, value: float) -> tuple[float, int, complex]:
    lam, l = twisted_spectrum(problem, param, value)
    i = int(np.argmax(lam.real))
    return float(lam[i].real), int(abs(l[i])), complex(lam[i])


def _fold_mode(problem: Problem, mode: int) -> int:
    """``l`` and ``n - l`` are the same mode pair in the KM: report ``min(l, n - l)``."""
    mode = mode % problem.n
    return min(mode, problem.n - mode)


def critical_points(problem: Problem, opts: ContinuationOptions) -> list[Event]:
    """Parameter values in range where a twisted-state eigenvalue crosses the imaginary axis.

    Sorted by distance from ``opts.start``; ``kind`` is ``pitchfork`` (real crossing, a circle
    of modulated states) or ``hopf`` (complex pair: rotating waves).  In ``b1`` every
    mode's crossing ``b1_l = Re lambda_l(b1 = 0) > 0`` is listed, and the one where the state
    first loses stability is the value of :func:`~twistkit.theory.spectrum.critical_b1`
    (CL) / ``finite_n_critical_b1`` (KM) -- the tests check that they coincide.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4), modes=32)
    >>> ev = critical_points(prob, ContinuationOptions(start=0.6, stop=0.4))
    >>> [(e.kind, e.mode, round(e.value, 4)) for e in ev]
    [('pitchfork', 2, 0.528)]
    """
    lo, hi = opts.bounds
    events: list[Event] = []
    if opts.param == "b1":
        lam0, modes = twisted_spectrum(problem, "b1", 0.0)
        seen: set[int] = set()
        for lam, l in zip(lam0, modes, strict=True):
            l = _fold_mode(problem, int(l))
            if l == 0 or l in seen:
                continue
            seen.add(l)
            b = float(lam.real)
            if lo <= b <= hi and b > 0:
                kind = "hopf" if abs(lam.imag) > 1e-12 else "pitchfork"
                events.append(Event(kind, b, 0, l, 0.0))
    else:
        grid = np.linspace(opts.start, opts.stop, 201)
        vals = [_max_re(problem, opts.param, g)[0] for g in grid]
        for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
            if fa == 0.0 or fa * fb < 0:
                f = lambda s: _max_re(problem, opts.param, s)[0]  # noqa: E731
                root = float(sopt.brentq(f, a, b, xtol=opts.events.locate_tol)) if fa else float(a)
                # the mode that crosses: largest real part just on the unstable side
                side = b if fb > 0 else a
                _, l, lam = _max_re(problem, opts.param, side)
                kind = "hopf" if abs(lam.imag) > 1e-12 else "pitchfork"
                events.append(Event(kind, root, 0, _fold_mode(problem, l), 0.0))
    events.sort(key=lambda e: abs(e.value - opts.start))
    return events


def first_instability(problem: Problem, opts: ContinuationOptions) -> Event | None:
    """The crossing through which the twisted state first loses stability.

    For ``b1`` the largest crossing (the state is stable above it; this is
    :func:`~twistkit.theory.spectrum.critical_b1` / ``finite_n_critical_b1`` when that mode
    is resolved); otherwise the crossing nearest ``start``; ``None`` if there is none.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=50, q=1, kappa=0.4))
    >>> first_instability(prob, ContinuationOptions(start=0.3, stop=0.0)).mode
    1
    """
    ev = critical_points(problem, opts)
    if not ev:
        return None
    return max(ev, key=lambda e: e.value) if opts.param == "b1" else ev[0]


def twisted_branch(problem: Problem, opts: ContinuationOptions, points: int = 101) -> Branch:
    """The branch ``v = 0`` from ``start`` to ``stop`` with exact stability.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=32)
    >>> br = twisted_branch(prob, ContinuationOptions(start=0.5, stop=0.0), points=11)
    >>> br.kind, bool(br.stable[0]), bool(br.stable[-1])
    ('twisted', True, False)
    """
    values = np.linspace(opts.start, opts.stop, points)
    extra = [e.value for e in critical_points(problem, opts)] + list(opts.events.user_values)
    values = np.unique(np.concatenate([values, extra]))
    if opts.stop < opts.start:
        values = values[::-1]
    if opts.param in ("b1", "b3"):
        # at v = 0 the gains enter the Jacobian only as -b1 on the diagonal (eq. (eqn:dsys)):
        # lambda_l(b1) = lambda_l(b1') - (b1 - b1'), one spectrum for the whole branch
        ref = float(opts.start)
        base = _max_re(problem, opts.param, ref)[0]
        max_re = base - (values - ref) if opts.param == "b1" else np.full(values.size, base)
    else:
        max_re = np.array([_max_re(problem, opts.param, v)[0] for v in values])
    return Branch(
        kind="twisted", mode=None, values=values, states=np.zeros((values.size, problem.n)),
        r=np.zeros(values.size), stable=max_re < 0, max_re=max_re,
    )
