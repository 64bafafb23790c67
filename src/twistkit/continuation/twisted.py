"""The twisted-state branch: solved in the ring's fixed subspace, stability from the exact
spectrum, no Newton on the full state needed.

The ring shift maps the twisted state to itself, so its deviation from the target is
uniform, ``v = c (1, ..., 1)``; the coupling does not see a uniform shift, so the equations
reduce to one: ``F(c 1) = F(0) - (b1 c + b3 c^3) 1 = 0`` (:func:`twisted_offset`).  With
the network's own target (KM on a circulant graph, ``target="network"``) and in the CL,
``F(0) = 0`` and the state is ``v = 0``.  With ``target="continuum"`` the KM's target rotates
at the CL's ``Omega`` instead of the network's ``Omega_D^n``; ``F(0)`` is the constant
``Omega_D^n - Omega`` (the model's ``target_residual``) and the twisted state lags the
target by the constant ``c`` (what ``twistkit simulate --target continuum`` settles on).

Its spectrum is the exact one of :mod:`twistkit.theory.spectrum`: the FFT of the circulant
KM Jacobian (:func:`~twistkit.theory.spectrum.circulant_eigenvalues`) and, for the CL, the
eigenvalues ``lambda_l`` of section 3 (:func:`~twistkit.theory.spectrum.cl_eigenvalues`) for
the modes the discretisation resolves; at ``v = c 1`` the gains enter it only as the linear
gain ``b1 + 3 b3 c^2`` on the diagonal.  At ``v = 0`` the crossings in ``b1`` are
:func:`~twistkit.theory.spectrum.critical_b1` / ``finite_n_critical_b1`` per mode
(``b1_l = Re lambda_l(b1 = 0)``); otherwise they are located by Brent's method on
``max Re lambda``.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize as sopt

from twistkit.continuation.base import NewtonOptions
from twistkit.continuation.branches import Branch, Event
from twistkit.continuation.options import ContinuationOptions
from twistkit.continuation.problem import with_parameter
from twistkit.errors import ParameterError
from twistkit.models.base import Problem
from twistkit.params import Params
from twistkit.theory import spectrum as sp

__all__ = ["twisted_spectrum", "twisted_offset", "twisted_branch", "critical_points",
           "first_instability", "check_twisted_range"]

#: Residual below which ``v = 0`` counts as the twisted state (the Newton tolerance of every
#: other point of a continuation, :class:`~twistkit.continuation.base.NewtonOptions`).
TOL = NewtonOptions().tol
#: Relative rounding level of ``F(0)`` (about 1000 ulps; a tolerance below it cannot be met).
ROUNDING = 1e3 * np.finfo(float).eps


def _params_at(problem: Problem, param: str, value: float) -> Params:
    return problem.params.replace(**{param: float(value)})


def _field_at_zero(problem: Problem, param: str, value: float) -> np.ndarray:
    """``F(0)`` at ``param = value`` (the gains do not enter it)."""
    prob = problem if param in ("b1", "b3") else with_parameter(problem, param, value)
    return np.asarray(prob.rhs(0.0, np.zeros(problem.n)), dtype=float)


def _resolvable(problem: Problem, tol: float) -> float:
    """``tol``, or the rounding level of ``F`` if that is larger (``F(0)`` of an exact
    twisted state is rounding: sums of terms of size ``|omega|`` and at most 1)."""
    return max(tol, ROUNDING * (1.0 + abs(problem.params.omega)))


def _uniform_root(b1: float, b3: float, d: float) -> float | None:
    """The real root ``c`` of ``b1 c + b3 c^3 = d`` (one: the left side increases), or
    ``None`` if ``b1 = b3 = 0``."""
    bounds = [abs(d) / b1] if b1 > 0 else []
    if b3 > 0:
        bounds.append(np.cbrt(abs(d) / b3))
    if not bounds:
        return None
    hi = float(np.copysign(min(bounds), d))
    f = lambda c: b1 * c + b3 * c**3 - d  # noqa: E731
    if f(hi) == 0.0:
        return hi
    return float(sopt.brentq(f, 0.0, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps))


def twisted_offset(problem: Problem, param: str, value: float, tol: float = TOL) -> float:
    """The uniform deviation ``c`` of the twisted state ``v = c (1, ..., 1)`` at
    ``param = value`` (module docstring); ``0.0`` when ``|F(0)| <= tol`` (or its rounding
    level, if larger).

    The root of ``b1 c + b3 c^3 = F(0)`` is checked against the model's own ``rhs``: the
    residual ``max |F(c 1)|`` must be below ``tol`` as well.

    Raises
    ------
    ParameterError
        Naming ``param`` where the twisted state is no equilibrium in the target's frame:
        ``b1 = b3 = 0`` with ``F(0) != 0`` (it drifts from a target that is not the
        network's own); naming ``graph`` where ``F(0)`` is not uniform (no circulant
        coupling).

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=200, q=1, kappa=0.4, sigma=0.5, b1=0.3, b3=0.5)
    >>> twisted_offset(tk.KuramotoProblem(p, backend="numpy"), "b1", 0.3)
    0.0
    >>> c = twisted_offset(tk.KuramotoProblem(p.replace(target="continuum"), backend="numpy"),
    ...                    "b1", 0.3)
    >>> round(c, 6)
    -0.006489
    """
    f0 = _field_at_zero(problem, param, value)
    d = float(np.mean(f0))
    tol = _resolvable(problem, tol)
    if float(np.max(np.abs(f0 - d), initial=0.0)) > tol:
        raise ParameterError("graph", problem.describe().get("graph", {}).get("kind", "?"),
                             "a circulant coupling (ring, complete, a kernel's ring, the CL)",
                             "not circulant: the twisted state is not uniform")
    if abs(d) <= tol:
        return 0.0
    p = _params_at(problem, param, value)
    c = _uniform_root(p.b1, p.b3, d)
    if c is None:
        raise _drifts(param, float(value), problem.params.target, abs(d))
    prob = with_parameter(problem, param, value)
    residual = float(np.max(np.abs(prob.rhs(0.0, np.full(problem.n, c)))))
    if residual > tol:
        raise ParameterError("graph", problem.describe().get("graph", {}).get("kind", "?"),
                             "a circulant coupling (ring, complete, a kernel's ring, the CL)",
                             f"not circulant: the uniform state leaves a residual {residual:.3g}")
    return c


def twisted_spectrum(problem: Problem, param: str, value: float, tol: float = TOL
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues ``lambda_l`` and modes ``l`` of the twisted state at ``param = value``.

    All ``n`` modes ``l = 0..n-1`` of the circulant linearisation (``l`` and ``n - l``
    conjugate; for the CL, ``n - l`` is the mode ``-l`` of the grid), by FFT of the problem's
    :meth:`circulant_row` (:func:`twistkit.theory.spectrum.circulant_eigenvalues`) at the
    twisted state ``v = c 1`` of :func:`twisted_offset` (``tol``): exact for the network,
    and for the CL on every mode the grid resolves.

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
    c = twisted_offset(problem, param, value, tol)
    gain = p.b1 + 3.0 * p.b3 * c * c if c else p.b1
    lam = sp.circulant_eigenvalues(row, p.q, p.sigma, gain)
    return np.asarray(lam), np.arange(problem.n)


def _max_re(problem: Problem, param: str, value: float, tol: float = TOL
            ) -> tuple[float, int, complex]:
    lam, l = twisted_spectrum(problem, param, value, tol)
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
    tol = opts.newton.tol
    events: list[Event] = []
    if opts.param == "b1" and _at_zero(problem, opts):
        lam0, modes = twisted_spectrum(problem, "b1", 0.0, tol)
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
        vals = [_max_re(problem, opts.param, g, tol)[0] for g in grid]
        for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
            if fa == 0.0 or fa * fb < 0:
                f = lambda s: _max_re(problem, opts.param, s, tol)[0]  # noqa: E731
                root = float(sopt.brentq(f, a, b, xtol=opts.events.locate_tol)) if fa else float(a)
                # the mode that crosses: largest real part just on the unstable side
                side = b if fb > 0 else a
                _, l, lam = _max_re(problem, opts.param, side, tol)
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


def _at_zero(problem: Problem, opts: ContinuationOptions) -> bool:
    """Whether the twisted state is ``v = 0`` along the whole range: in ``b1`` or ``b3``
    (which do not enter ``F(0)``) when it is at ``start``."""
    return opts.param in ("b1", "b3") and twisted_offset(
        problem, opts.param, opts.start, opts.newton.tol) == 0.0


def check_twisted_range(problem: Problem, opts: ContinuationOptions) -> None:
    """Refuse a range where the twisted state is no equilibrium in the target's frame: a
    point with ``b1 = b3 = 0`` while ``F(0) != 0`` (:func:`twisted_offset`).

    Raises :class:`~twistkit.errors.ParameterError` naming ``start`` or ``stop`` (the end
    where the gain continued vanishes) or ``target`` (both gains fixed at zero).

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=50, q=1, kappa=0.4, sigma=0.5, target="continuum")
    >>> check_twisted_range(tk.KuramotoProblem(p, backend="numpy"),
    ...                     ContinuationOptions(start=0.3, stop=0.0))
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: stop = 0.0 is where b1 = b3 = 0: ...
    """
    p = problem.params
    other = {"b1": p.b3, "b3": p.b1}.get(opts.param)
    value: object
    if other is None:
        if p.b1 or p.b3:
            return
        # the gains fixed at zero: the range must hold no point where F(0) != 0
        name, value = "target", p.target
        where: tuple[float, ...] = (opts.start, 0.5 * (opts.start + opts.stop), opts.stop)
    else:
        if other or min(opts.start, opts.stop) > 0:
            return
        name, value = ("start" if opts.start == 0 else "stop"), 0.0
        where = (opts.start,)
    drift = max(float(np.max(np.abs(_field_at_zero(problem, opts.param, w)))) for w in where)
    if drift > _resolvable(problem, opts.newton.tol):
        raise _drifts(name, value, p.target, drift)


def _drifts(name: str, value: object, target: str, drift: float) -> ParameterError:
    return ParameterError(
        name, value, "b1 > 0 or b3 > 0 along the whole range, or the network's own target",
        f"where b1 = b3 = 0: the twisted state drifts from the target {target!r} at the "
        f"rate {drift:.3g} and is no equilibrium")


def twisted_branch(problem: Problem, opts: ContinuationOptions, points: int = 101) -> Branch:
    """The twisted branch ``v = c 1`` from ``start`` to ``stop`` with exact stability
    (``c = 0`` with the network's own target; :func:`twisted_offset`).

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=32)
    >>> br = twisted_branch(prob, ContinuationOptions(start=0.5, stop=0.0), points=11)
    >>> br.kind, bool(br.stable[0]), bool(br.stable[-1])
    ('twisted', True, False)
    """
    tol = opts.newton.tol
    values = np.linspace(opts.start, opts.stop, points)
    extra = [e.value for e in critical_points(problem, opts)] + list(opts.events.user_values)
    values = np.unique(np.concatenate([values, extra]))
    if opts.stop < opts.start:
        values = values[::-1]
    states = np.zeros((values.size, problem.n))
    if _at_zero(problem, opts):
        # at v = 0 the gains enter the Jacobian only as -b1 on the diagonal (eq. (1)):
        # lambda_l(b1) = lambda_l(b1') - (b1 - b1'), one spectrum for the whole branch
        ref = float(opts.start)
        base = _max_re(problem, opts.param, ref, tol)[0]
        max_re = base - (values - ref) if opts.param == "b1" else np.full(values.size, base)
    else:
        max_re = np.array([_max_re(problem, opts.param, v, tol)[0] for v in values])
        states += np.array([twisted_offset(problem, opts.param, v, tol) for v in values]
                           )[:, None]
    return Branch(
        kind="twisted", mode=None, values=values, states=states,
        r=np.zeros(values.size), stable=max_re < 0, max_re=max_re,
    )
