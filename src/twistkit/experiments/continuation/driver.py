"""``continuation(problem, options)``: twisted branch, branch switching, events, user points.

The run (issue 11): the twisted branch ``v = 0`` from ``start`` to ``stop`` with its exact
stability (:mod:`.twisted`); at its first instability (mode ``l``, possibly ``!= q``) a
switch onto the bifurcating branch of :class:`.problem.RelativeEquilibriumProblem`, followed
by pseudo-arclength continuation (:mod:`.palc`) until ``r > r_max``, the parameter leaves the
range, or ``max_steps``; then events (fold, branch point, Hopf / torus) are located along it
and every branch is solved exactly at the user points.

Branch switching.  At the crossing the kernel is spanned by ``cos(2 pi l x)`` and
``sin(2 pi l x)`` (two-dimensional: the modes ``+-l``).  The translation symmetry maps one
onto the other, so the representative ``a sin(2 pi l x)`` is taken, with the phase condition
``<cos(2 pi l x), v> = 0`` that keeps it.  The first two points are solved with the
amplitude ``a`` prescribed instead of the parameter (``a = amplitude0`` and ``2 amplitude0``;
the parameter is an unknown, so sub- and supercritical branches are found alike), starting
from ``v = a sin(2 pi l x)``, ``c = -Im(lambda_l) / (2 pi l)`` (the phase speed of the
critical eigenmode ``exp(2 pi i l x + lambda_l t)``) and ``p = p*``.  Their secant is the
first tangent.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.integrate as sint

from twistkit.errors import ParameterError
from twistkit.experiments.continuation.branches import Branch, Branches, Event, UserPoint
from twistkit.experiments.continuation.floquet import crossing_kind, period_doubling_test
from twistkit.experiments.continuation.options import ContinuationOptions
from twistkit.experiments.continuation.palc import (
    bordered_newton,
    periodic_fold,
    pseudo_arclength,
)
from twistkit.experiments.continuation.problem import RelativeEquilibriumProblem, with_parameter
from twistkit.experiments.continuation.twisted import (
    first_instability,
    twisted_branch,
    twisted_spectrum,
)

__all__ = ["continuation", "switch_branch", "km_orbit_defect", "solve_at"]

#: |c| above which a branch is reported as oscillating (rotating wave / periodic orbit).
SPEED_TOL = 1e-9


#: Largest number of unknowns (KM nodes or CL collocation points) a bifurcating branch is
#: followed with: its Newton and spectra use dense ``N x N`` matrices (about five of them at
#: once, 8 B per entry: 0.7 GB at the limit) and LU / eigenvalue problems of order ``N``.
MAX_DENSE_N = 4096


def _check_problem(problem, opts: ContinuationOptions):
    """The problem at ``start``; refuses sizes whose dense linear algebra would run away."""
    n = int(problem.n)
    if opts.switch and n > MAX_DENSE_N:
        # the size parameter the problem was built with: collocation points or nodes
        name = "modes" if "modes" in problem.describe() else "n"
        gib = 5 * 8 * float(n) ** 2 / 2**30
        raise ParameterError(
            name, n, f"{name} <= {MAX_DENSE_N} for the continuation of a bifurcating branch",
            f"too large: its dense Jacobians would need about {gib:.1f} GiB and each LU / "
            f"eigenvalue problem O({name}^3) work")
    return with_parameter(problem, opts.param, opts.start)


def _point_data(rep: RelativeEquilibriumProblem, x: np.ndarray, p: float) -> dict:
    """r, speed and the spectrum's summary at ``(x, p)`` (memoised per point on ``rep``:
    a traced point that is also a user point is analysed once)."""
    key = (float(p), np.asarray(x, dtype=float).tobytes())
    cache = rep.point_data
    if key in cache:
        return cache[key]
    lam = rep.spectrum(x, p)
    c = float(x[-1])
    out = {"r": rep.r(x), "max_re": float(lam[0].real), "lam": lam[:6], "c": c,
           "pd": _pd_value(rep, x, p) if abs(c) > SPEED_TOL else None,
           "neutral": rep.neutral_found,
           "neutral_re": abs(rep.neutral.real) if rep.neutral is not None and rep.neutral_found
           else 0.0,
           "aligned": None if rep.aligned is None else float(rep.aligned.real),
           "g": rep.unaligned_max}
    cache[key] = out
    return out


def _pd_value(rep, x: np.ndarray, p: float) -> float | None:
    """Period-doubling test function at a rotating wave (:func:`.floquet.period_doubling_test`
    on the multipliers of the antiperiodic Bloch block ``l/2``, the only one with real
    negative multipliers); ``None`` for odd ``l`` or without Floquet data."""
    floquet = getattr(rep, "floquet", None)
    if floquet is None or rep.mode % 2:
        return None
    mult = floquet(x, p, blocks=[rep.mode // 2])
    return None if mult is None else period_doubling_test(mult.mu)


def _crossing_multiplier(rep, x: np.ndarray, p: float, crit: complex) -> complex | None:
    """The Floquet multiplier of the co-moving eigenvalue ``crit`` at ``(x, p)``: that of the
    nearest eigenvalue of the Bloch blocks (``None`` without Floquet data)."""
    floquet = getattr(rep, "floquet", None)
    mult = None if floquet is None else floquet(x, p)
    if mult is None or mult.lam.size == 0:
        return None
    return complex(mult.mu[int(np.argmin(np.abs(mult.lam - crit)))])


def solve_at(rep: RelativeEquilibriumProblem, x0: np.ndarray, p: float, opts) -> np.ndarray | None:
    """Newton at fixed parameter ``p`` from ``x0``; ``None`` if it does not converge.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=32)
    >>> rep = RelativeEquilibriumProblem(prob, "b1", 2)
    >>> x = solve_at(rep, np.append(0.3 * np.sin(4 * np.pi * prob.x), 0.0), 0.5,
    ...              ContinuationOptions())
    >>> round(rep.r(x), 3)
    0.272"""
    y0 = np.append(x0, p)
    y, _, ok = bordered_newton(rep.residual, rep.jacobian, y0, None, 0.0,
                               tol=opts.newton_tol, maxiter=opts.newton_maxiter, fixed_p=True,
                               fold=periodic_fold(y0, rep.n, rep.fold_period(y0)))
    return y[:-1] if ok else None


def switch_branch(problem, opts: ContinuationOptions, event: Event):
    """Start points on the branch bifurcating at ``event`` (module docstring).

    Returns ``(rep, points)`` with two ``(x, p)`` pairs, or ``(rep, [])`` if Newton failed.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.experiments.continuation.twisted import first_instability
    >>> prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=32)
    >>> opts = ContinuationOptions(start=0.6, stop=0.4)
    >>> rep, pts = switch_branch(prob, opts, first_instability(prob, opts))
    >>> [round(rep.r(x), 3) for x, _ in pts]
    [0.02, 0.04]
    """
    if event.mode is None:
        raise ValueError("branch switching needs the critical mode of the event")
    rep = RelativeEquilibriumProblem(problem, opts.param, event.mode, lattice=opts.lattice)
    amp0 = float(opts.amplitude0)
    lam, modes = twisted_spectrum(problem, opts.param, event.value)
    i = int(np.flatnonzero(modes == event.mode)[0])
    c0 = -float(lam[i].imag) / (2 * np.pi * event.mode)
    ang = 2 * np.pi * event.mode * (rep.x_nodes - rep.center)
    pts = []
    guess = np.append(np.append(amp0 * np.sin(ang), c0), event.value)
    row = np.append(np.append(rep.amp_row, 0.0), 0.0)
    for a in (amp0, 2 * amp0):
        guess[:-2] *= a / max(rep.amplitude(guess[:-1]), 1e-300)
        y, _, ok = bordered_newton(rep.residual, rep.jacobian, guess, row, a,
                                   tol=opts.newton_tol, maxiter=3 * opts.newton_maxiter,
                                   fold=periodic_fold(guess, rep.n, rep.fold_period(guess)))
        if not ok:
            return rep, []
        pts.append((y[:-1].copy(), float(y[-1])))
        guess = y.copy()
    return rep, pts


def _threshold_jump(da: dict, db: dict) -> bool:
    """Whether ``max_re`` changes sign between two points only because the eigenvalue
    aligned with the translation mode crossed ``NEUTRAL_TOL``: removed as neutral at one
    end (where ``max_re`` is another eigenvalue), kept and rightmost at the other."""
    if da["neutral"] == db["neutral"] or da["aligned"] is None or db["aligned"] is None:
        return False
    kept = db if da["neutral"] else da
    return kept["max_re"] == kept["aligned"]


def _locate_crossing(rep, opts, pa, xa, fa, pb, xb, fb, fun) -> tuple[float, np.ndarray]:
    """Illinois (regula falsi) on a test function at fixed parameter between two points.

    ``fun(x, p)`` (a float or ``None``) is the test function, ``fa``, ``fb`` its values at
    the ends (e.g. :func:`_unaligned`)."""
    f = fun
    side = 0
    for _ in range(40):
        if abs(pb - pa) <= opts.locate_tol:
            break
        pm = (pa * fb - pb * fa) / (fb - fa)
        t = (pm - pa) / (pb - pa)
        xm = solve_at(rep, (1 - t) * xa + t * xb, pm, opts)
        if xm is None:
            break
        fm = f(xm, pm)
        if fm is None:
            break
        if fm * fb > 0:
            pb, xb, fb = pm, xm, fm
            if side == -1:
                fa /= 2
            side = -1
        else:
            pa, xa, fa = pm, xm, fm
            if side == 1:
                fb /= 2
            side = 1
        if fm == 0:
            break
    return (pa, xa) if abs(fa) < abs(fb) else (pb, xb)


def _unaligned(rep):
    """Test function ``(x, p) -> unaligned_max`` (:meth:`~.problem.RelativeEquilibriumProblem.
    spectrum`): the rightmost eigenvalue of the modes other than the translation."""
    def fun(x, p):
        rep.spectrum(x, p)
        return rep.unaligned_max
    return fun


def _pin_value(da: dict, db: dict, pa: float, pb: float) -> float:
    """Parameter where ``|lambda_aligned|`` passes ``NEUTRAL_TOL`` between two points
    (linear interpolation: it only labels the branch's message)."""
    from twistkit.experiments.continuation.problem import NEUTRAL_TOL

    fa = abs(da["aligned"]) - NEUTRAL_TOL
    fb = abs(db["aligned"]) - NEUTRAL_TOL
    return float(pa + (pb - pa) * fa / (fa - fb)) if fa != fb else float(pb)


def _branch_events(rep, opts, pts, data, taus, index: int, oscillating: bool,
                   pins: list | None = None):
    """Events along a branch and, for each branch point, ``(event, x, tangent)``.

    ``pins`` (a list) receives the parameter values where the pinned translation
    eigenvalue passes ``NEUTRAL_TOL`` (:func:`_threshold_jump`): the stability changes
    there, but no eigenvalue of the other modes crosses, so no event is reported."""
    pins = [] if pins is None else pins
    events: list[Event] = []
    located: list[tuple[Event, np.ndarray, np.ndarray]] = []
    for i in range(len(pts) - 1):
        (xa, pa), (xb, pb) = pts[i], pts[i + 1]
        if i >= 1 and taus[i][-1] * taus[i + 1][-1] < 0:
            # fold: vertex of the parabola p(s) through points i-1, i, i+1
            p3 = np.array([pts[i - 1][1], pa, pb])
            cf = np.polyfit([-1.0, 0.0, 1.0], p3, 2)
            s = -cf[1] / (2 * cf[0]) if cf[0] else 0.0
            events.append(Event("fold", float(np.polyval(cf, s)), index, None,
                                float(data[i]["r"])))
            continue
        ga, gb = data[i].get("pd"), data[i + 1].get("pd")
        doubled = False
        if i >= 1 and ga is not None and gb is not None and ga * gb < 0:
            # a real negative multiplier passes -1 (it need not be the rightmost one)
            p, x = _locate_crossing(rep, opts, pa, xa, ga, pb, xb, gb,
                                    fun=lambda x, p: _pd_value(rep, x, p))
            events.append(Event("period-doubling", float(p), index, None, rep.r(x)))
            doubled = True
        fa, fb = data[i]["max_re"], data[i + 1]["max_re"]
        if i == 0:
            continue
        # the test function is the rightmost eigenvalue of the modes other than the
        # (pinned) translation; where only the translation's eigenvalue passes NEUTRAL_TOL
        # the stability changes without a bifurcation (noted on the branch, no event)
        ga, gb = data[i]["g"], data[i + 1]["g"]
        if fa * fb < 0 and _threshold_jump(data[i], data[i + 1]):
            pins.append(_pin_value(data[i], data[i + 1], pa, pb))
        if ga * gb >= 0:
            continue
        dc = data[i] if abs(ga) < abs(gb) else data[i + 1]
        lam = dc["lam"]
        crit = lam[int(np.argmin(np.abs(lam.real - dc["g"])))]
        p, x = _locate_crossing(rep, opts, pa, xa, ga, pb, xb, gb, fun=_unaligned(rep))
        mu = None
        if oscillating:
            at = rep.spectrum(x, p)
            crit = at[int(np.argmin(np.abs(at[:6].real)))]
            mu = _crossing_multiplier(rep, x, p, crit)
        kind = crossing_kind(mu, crit, oscillating)
        if kind == "period-doubling" and doubled:
            continue  # the same crossing, already located on its own test function
        events.append(Event(kind, float(p), index, None, rep.r(x)))
        if kind == "branch-point":
            located.append((events[-1], x, taus[i + 1]))
    return events, located


def km_orbit_defect(problem, v: np.ndarray, c: float, *, rtol: float = 1e-11) -> float:
    """Defect of the KM periodic orbit ``v_k(t) = V(x_k - c t)`` over the reduced time.

    Integrates the KM (``problem.rhs``, DOP853) from ``V`` for ``tau = 1/(n |c|)``
    and returns ``max_k |v_k(tau) - V_{k - sign(c)}|``: the spatio-temporal symmetry of the
    ring's periodic orbit (a shift by one node is a time shift ``T / n``) says it is zero.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=20, q=1, kappa=0.4, b1=0.5))
    >>> km_orbit_defect(prob, np.zeros(20), 0.1) < 1e-12
    True
    """
    tau = 1.0 / (problem.n * abs(c))
    sol = sint.solve_ivp(problem.rhs, (0.0, tau), np.asarray(v, float), method="DOP853",
                         rtol=rtol, atol=1e-13)
    shifted = np.roll(v, 1 if c > 0 else -1)
    return float(np.max(np.abs(sol.y[:, -1] - shifted)))


def _follow(problem, opts: ContinuationOptions, event: Event, index: int):
    """Switch at a twisted-state crossing and trace the new branch."""
    rep, start = switch_branch(problem, opts, event)
    if not start:
        msg = f"branch switching at {opts.param} = {event.value:.6g} did not converge"
        return None, [], msg
    (x1, p1), (x2, p2) = start
    tau0 = np.append(x2 - x1, p2 - p1)
    return _trace(rep, opts, [(x1, p1)], x2, p2, tau0, index)


def switch_secondary(rep: RelativeEquilibriumProblem, opts: ContinuationOptions,
                     x: np.ndarray, p: float, tangent: np.ndarray):
    """First point of the branch crossing the traced one at a simple branch point.

    At a branch point ``[G_x, G_p]`` has a two-dimensional kernel; the right singular
    vector of its second smallest singular value, made ``W``-orthogonal to the traced
    branch's ``tangent``, is the direction of the other branch (Keller's perpendicular
    switch).  The point ``y + ds phi`` is corrected on the hyperplane ``<phi, .>_W = ds``.
    Returns ``(x1, p1, phi)`` or ``None`` if Newton fails or falls back onto the traced
    branch.  Used by :func:`continuation` with ``secondary=True`` (see the tests).
    """
    y = np.append(x, p)
    gx, gp = rep.jacobian(x, p)
    full = np.column_stack([gx, gp])
    w = rep.weights
    sq = np.sqrt(w)
    # SVD in the W-weighted coordinates, so "orthogonal" means W-orthogonal
    _, _, vt = np.linalg.svd(full / sq[None, :])
    basis = vt[-2:].T / sq[:, None]
    t = tangent / np.sqrt(np.sum(w * tangent * tangent))
    cand = [b - np.sum(w * b * t) * t for b in basis.T]
    phi = max(cand, key=lambda b: np.sum(w * b * b))
    phi = phi / np.sqrt(np.sum(w * phi * phi))
    for h in (opts.ds, opts.ds / 4):
        pred = y + h * phi
        row = w * phi
        ynew, _, ok = bordered_newton(rep.residual, rep.jacobian, pred, row, float(row @ pred),
                                      tol=opts.newton_tol, maxiter=opts.newton_maxiter)
        if not ok:
            continue
        off = ynew - y
        along = np.sum(w * off * t)
        across = np.sqrt(max(np.sum(w * off * off) - along**2, 0.0))
        if across > 0.5 * h:  # really left the traced branch
            return ynew[:-1], float(ynew[-1]), phi
    return None


def _trace(rep, opts, head, x0, p0, tau0, index: int, *, secondary: bool = False):
    """Pseudo-arclength from ``(x0, p0)``; ``head`` are points before it.  Returns
    ``((rep, pts), [branch, events, located branch points], "")``."""
    lo, hi = opts.bounds
    span = hi - lo

    def stop(x, p):
        _point_data(rep, x, p)  # while the Jacobian at this point is at hand
        if rep.r(x) > opts.r_max:
            return f"r > r_max = {opts.r_max:g}"
        if not lo - 1e-12 * span <= p <= hi + 1e-12 * span:
            return f"{opts.param} left [{lo:g}, {hi:g}]"
        if rep.amplitude(x) < 0.5 * opts.amplitude0:
            return "returned to the twisted state"
        return None

    res = pseudo_arclength(rep, x0, p0, tau0, ds=opts.ds, ds_min=opts.ds_min,
                           ds_max=opts.ds_max, max_steps=opts.max_steps, tol=opts.newton_tol,
                           maxiter=opts.newton_maxiter, stop=stop, targets=opts.at)
    pts = list(head) + [(pt.x, pt.p) for pt in res.points]
    taus = [tau0] * len(head) + [pt.tangent for pt in res.points]
    # drop a last point outside the range: solve it exactly at the boundary instead
    if not lo <= pts[-1][1] <= hi and len(pts) >= 2:
        (xa, pa), (xb, pb) = pts[-2], pts[-1]
        edge = hi if pb > hi else lo
        t = (edge - pa) / (pb - pa)
        xe = solve_at(rep, (1 - t) * xa + t * xb, edge, opts)
        pts[-1] = (xe, edge) if xe is not None else pts[-1]
        if xe is None:
            pts.pop(), taus.pop()
    data = [_point_data(rep, x, p) for x, p in pts]
    c = np.array([d["c"] for d in data])
    oscillating = bool(np.max(np.abs(c)) > SPEED_TOL)
    speed = c if oscillating else None
    period = 1.0 / (rep.mode * np.abs(c)) if oscillating else None
    max_re = np.array([d["max_re"] for d in data])
    kind = "oscillating" if oscillating else "modulated"
    if secondary:
        kind = "secondary-" + kind
    br = Branch(
        kind=kind, mode=rep.mode,
        values=np.array([p for _, p in pts]), states=np.array([x[:-1] for x, _ in pts]),
        r=np.array([d["r"] for d in data]), stable=max_re < 0, max_re=max_re, speed=speed,
        period=period, status="failed" if res.status != "done" else "done",
        message=res.message,
    )
    missing = sum(not d["neutral"] and d["aligned"] is None for d in data)
    if missing:
        br.message += (f"; at {missing} of {len(data)} points no eigenvalue is the translation "
                       "mode (no eigenvector's cosine with D V exceeds NEUTRAL_ALIGN: an "
                       "under-resolved profile, or the translation mixed with other modes by "
                       "strong pinning): the full spectrum of the discretisation is used there")
    pin = max(d["neutral_re"] for d in data)
    if pin > 1e-8:
        br.message += (f"; translation eigenvalue removed, up to |Re| = {pin:.2g} (broken by "
                       "the discreteness of the ring or the grid)")
    pins: list[float] = []
    events, located = _branch_events(rep, opts, pts, data, taus, index, oscillating, pins)
    kept = [d["aligned"] for d in data if not d["neutral"] and d["aligned"] is not None]
    up = sum(a > 0 for a in kept)
    if up:
        where = (" from " + ", ".join(f"{rep.param} = {pv:.4g}" for pv in pins)) if pins else ""
        br.message += (f"; at {up} of {len(data)} points the translation eigenvalue (pinned by "
                       "the discreteness of the ring or grid) is above NEUTRAL_TOL" + where +
                       ": those points are unstable by it (the state slides along the lattice "
                       "to the other lattice family), which is not a bifurcation of the branch")
    if len(kept) > up:
        br.message += (f"; at {len(kept) - up} of {len(data)} points the translation eigenvalue "
                       "is below -NEUTRAL_TOL: the lattice pins the state")
    return (rep, pts), [br, events, located], ""


def _user_points(problem, opts, branches, followed) -> list[UserPoint]:
    out: list[UserPoint] = []
    for a in opts.at:
        # twisted branch: exact
        lam, _ = twisted_spectrum(problem, opts.param, a)
        mr = float(np.max(lam.real))
        out.append(UserPoint(0, float(a), 0.0, mr < 0, None, None, mr))
    for bi, (rep, pts) in followed.items():
        osc = branches[bi].kind.endswith("oscillating")
        for a in opts.at:
            for i in range(len(pts) - 1):
                (xa, pa), (xb, pb) = pts[i], pts[i + 1]
                if (pa - a) * (pb - a) > 0 or pa == pb:
                    continue
                t = (a - pa) / (pb - pa)
                if pa == a or pb == a:  # a traced point landed on it (``targets``)
                    x = xa if pa == a else xb
                else:
                    x = solve_at(rep, (1 - t) * xa + t * xb, a, opts)
                if x is None:
                    continue
                d = _point_data(rep, x, a)
                c = d["c"]
                out.append(UserPoint(
                    bi, float(a), d["r"], bool(d["max_re"] < 0), c if osc else None,
                    1.0 / (rep.mode * abs(c)) if osc else None, d["max_re"]))
    out.sort(key=lambda u: (u.branch, u.value))
    # one point per (branch, value, r): crossings at a shared end point appear twice
    uniq: list[UserPoint] = []
    for u in out:
        if not uniq or (u.branch, u.value) != (uniq[-1].branch, uniq[-1].value) \
                or abs(u.r - uniq[-1].r) > 1e-8:
            uniq.append(u)
    return uniq


def continuation(problem, options: ContinuationOptions | None = None) -> Branches:
    """Continue the twisted state and the branch bifurcating at its first instability.

    Parameters
    ----------
    problem : twistkit.KuramotoProblem or twistkit.ContinuumProblem
        The model (on a circulant graph for the KM); its value of ``options.param`` is
        replaced by ``options.start``.
    options : ContinuationOptions, optional
        Parameter, range, step control, user points (default ``ContinuationOptions()``).

    Returns
    -------
    Branches
        Branch 0 is the twisted state; branch 1 (if any) the one switched onto.  Newton
        failures end a branch with ``status = "failed"`` and a message; nothing raises for
        them.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=32)
    >>> res = continuation(prob, ContinuationOptions(start=0.6, stop=0.45, at=(0.5,)))
    >>> [b.kind for b in res.branches], res.events[0].kind
    (['twisted', 'modulated'], 'pitchfork')
    """
    opts = options or ContinuationOptions()
    problem = _check_problem(problem, opts)
    with _blas_limit(opts.blas_threads):
        return _continuation(problem, opts)


def _blas_limit(threads: int | None):
    """``threadpoolctl.threadpool_limits`` for BLAS, or a no-op without it / for ``None``."""
    import contextlib

    if threads is None:
        return contextlib.nullcontext()
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # optional at run time: only speed depends on it
        return contextlib.nullcontext()
    return threadpool_limits(limits=threads, user_api="blas")


def _secondary(result: Branches, followed: dict, opts, rep, located) -> None:
    """Switch at the first branch point of branch 1 and trace the secondary branch."""
    event, x, tangent = located
    got = switch_secondary(rep, opts, x, event.value, tangent)
    if got is None:
        result.messages.append(f"no secondary branch found at the branch point "
                               f"{opts.param} = {event.value:.6g}")
        return
    x1, p1, phi = got
    index = len(result.branches)
    state, (br, events, _), _ = _trace(rep, opts, [(x, event.value)], x1, p1, phi, index,
                                       secondary=True)
    result.branches.append(br)
    result.events.extend(e for e in events if e.kind != "branch-point" or abs(
        e.value - event.value) > 10 * opts.locate_tol)
    followed[index] = state
    if br.message:
        result.messages.append(f"branch {index}: {br.message}")


def _continuation(problem, opts: ContinuationOptions) -> Branches:
    result = Branches(parameter=opts.param, model=problem.describe().get("model", ""),
                      params={**problem.params.to_dict(), "modes_or_n": problem.n,
                              "lattice": opts.lattice})
    result.branches.append(twisted_branch(problem, opts))
    ev = first_instability(problem, opts)
    followed = {}
    if ev is not None:
        result.events.append(ev)
        if opts.switch:
            families = ("node", "midpoint") if opts.lattice == "both" else (opts.lattice,)
            first_located = None
            for lattice in families:
                index = len(result.branches)
                fopts = dataclasses.replace(opts, lattice=lattice)
                state, got, msg = _follow(problem, fopts, ev, index)
                if state is None:
                    result.messages.append(msg)
                    continue
                br, events, located = got
                if len(families) > 1:
                    br.message = f"lattice family: {lattice}; " + br.message
                    if lattice == "midpoint" and br.kind == "modulated":
                        br.kind = "modulated-midpoint"

                result.branches.append(br)
                result.events.extend(events)
                followed[index] = state
                if br.message:
                    result.messages.append(f"branch {index}: {br.message}")
                if first_located is None:
                    first_located = (state[0], located)
                if br.kind == "oscillating":
                    break  # a rotating wave: the other centre is the same orbit, phase-shifted
            if opts.secondary and first_located is not None and first_located[1]:
                _secondary(result, followed, opts, first_located[0], first_located[1][0])
    result.points = _user_points(problem, opts, result.branches, followed)
    return result
