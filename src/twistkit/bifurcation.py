"""Bifurcation diagrams: steady-state amplitude ``r`` against ``b1`` with the theory curve.

:func:`bifurcation_diagram` sweeps ``b1`` (on Dask, through :func:`twistkit.sweep.run_sweep`,
resumable) and returns the sweep dataset; :func:`plot_bifurcation` draws the simulated ``r``
(red dots, as in the paper's figs. fig:5a4, fig:5b4, fig:6a4, fig:6b4) with the prediction
eq. (eqn:rth), ``r = sqrt(-(b1 - b1c) / beta)`` for ``b1 < b1c`` and ``r = 0`` above, as black
lines, once with the CL bifurcation point ``b1c = b1q`` of eq. (eqn:b1q) (solid) and once
with the critical ``b1`` of the network of ``n`` nodes (dashed).

The coefficients come from :mod:`twistkit.theory` when it is installed.  Until then a
private fallback (:func:`_fallback_coefficients`, :func:`_fallback_finite_n_critical_b1`,
marked ``FALLBACK`` below) computes them from the paper's formulas; it is to be removed once
:mod:`twistkit.theory` is on main.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from dataclasses import dataclass
from typing import Any

import numpy as np

from .params import Params, RunSettings

__all__ = ["Theory", "theory", "bifurcation_diagram", "plot_bifurcation", "predicted_r"]


# ============================================================================ FALLBACK
# Private stand-in for twistkit.theory (normal_form.coefficients, normal_form.predicted_r,
# spectrum.finite_n_critical_b1), used only while that module is not importable.  Remove
# this block (down to "END FALLBACK") after twistkit.theory lands on main.
@dataclass(frozen=True)
class _FallbackCoefficients:
    b1q: float
    beta: float
    beta1_bar: float
    nu_q: float


def _chi1(ell: int, q: int, kappa: float) -> float:
    """``chi_1(l, q)`` of section 3 (eigenvalue ``chi_1 cos sigma - b1 -+ i chi_2 sin sigma``)."""
    pi = math.pi
    if ell == q:
        return kappa + math.sin(4 * pi * q * kappa) / (4 * pi * q) - math.sin(
            2 * pi * q * kappa
        ) / (pi * q)
    return (
        math.sin(2 * pi * (ell - q) * kappa) / (2 * pi * (ell - q))
        + math.sin(2 * pi * (ell + q) * kappa) / (2 * pi * (ell + q))
        - math.sin(2 * pi * q * kappa) / (pi * q)
    )


def _chi2(ell: int, q: int, kappa: float) -> float:
    pi = math.pi
    if ell == q:
        return kappa - math.sin(4 * pi * q * kappa) / (4 * pi * q)
    return math.sin(2 * pi * (ell - q) * kappa) / (2 * pi * (ell - q)) - math.sin(
        2 * pi * (ell + q) * kappa
    ) / (2 * pi * (ell + q))


def _a1(q: int, j: int, kappa: float) -> float:
    pi = math.pi
    if j == q:
        return math.sin(4 * pi * q * kappa) / (4 * pi * q) - kappa
    return (
        q * math.sin(2 * pi * j * kappa) * math.cos(2 * pi * q * kappa)
        - j * math.cos(2 * pi * j * kappa) * math.sin(2 * pi * q * kappa)
    ) / (pi * (q * q - j * j))


def _a2(q: int, j: int, kappa: float) -> float:
    pi = math.pi
    if j == q:
        return -math.sin(4 * pi * q * kappa) / (4 * pi * q) - kappa
    return (
        j * math.sin(2 * pi * j * kappa) * math.cos(2 * pi * q * kappa)
        - q * math.cos(2 * pi * j * kappa) * math.sin(2 * pi * q * kappa)
    ) / (pi * (q * q - j * j))


def _fallback_coefficients(q: int, kappa: float, sigma: float, b3: float):
    """``b1q`` (eq. (eqn:b1q)) and ``beta`` (eqs. (eqn:beta1), (eqn:beta1s), (eqn:beta1s'))."""
    b1q = _chi1(q, q, kappa) * math.cos(sigma)
    a1q, a12q = _a1(q, q, kappa), _a1(q, 2 * q, kappa)
    a20, a2q, a22q = _a2(q, 0, kappa), _a2(q, q, kappa), _a2(q, 2 * q, kappa)
    beta1 = 3 / 8 * a20 - a2q / 2 + a22q / 8
    delta1 = a1q - a12q / 2
    delta2 = (a20 - a22q) / 2
    rho1 = a1q / 2 - a12q / 4
    rho2 = a20 / 4 - a2q / 2 + a22q / 4
    mu2q = -b1q + _chi1(2 * q, q, kappa) * math.cos(sigma)
    nu_q = _chi2(q, q, kappa) * math.sin(sigma)
    dnu = 2 * nu_q - _chi2(2 * q, q, kappa) * math.sin(sigma)
    beta1_bar = beta1 * math.cos(sigma) + (
        mu2q * (delta1 * rho1 + delta2 * rho2)
        + mu2q * (delta1 * rho1 - delta2 * rho2) * math.cos(2 * sigma)
        + dnu * (delta1 * rho2 - delta2 * rho1) * math.sin(2 * sigma)
    ) / (2 * (mu2q**2 + dnu**2))
    return _FallbackCoefficients(b1q, 0.75 * b3 + beta1_bar, beta1_bar, nu_q)


def _fallback_finite_n_critical_b1(n: int, q: int, kappa: float, sigma: float):
    """Largest ``b1`` at which the KM twisted state of ``n`` nodes is not linearly stable.

    The Jacobian at the twisted state is circulant; on ``exp(2 pi i l k / n)`` its eigenvalue
    is ``(1/n) sum_d w(d) cos(2 pi q d / n + sigma) (exp(2 pi i l d / n) - 1) - b1``, so the
    critical ``b1`` is the largest real part over ``l = 1..n-1`` of the sum.
    """
    from .graphs import make_graph

    w = make_graph("ring", n, kappa).offset_weights()
    d = np.arange(n)
    c = w * np.cos(2 * np.pi * q * d / n + sigma) / n
    ell = np.arange(1, n // 2 + 1)
    re = (c[None, :] * (np.cos(2 * np.pi * np.outer(ell, d) / n) - 1)).sum(axis=1)
    k = int(np.argmax(re))
    return float(re[k]), int(ell[k])


def _fallback_predicted_r(b1, q, kappa, sigma, b3, b1c=None):
    co = _fallback_coefficients(q, kappa, sigma, b3)
    b1c = co.b1q if b1c is None else b1c
    x = -(np.asarray(b1, dtype=float) - b1c) / co.beta
    return np.sqrt(np.clip(x, 0.0, None)) if co.beta > 0 else np.full_like(x, np.nan)
# ============================================================================ END FALLBACK


def _theory_module():
    """``(normal_form, spectrum)`` of :mod:`twistkit.theory`, or ``None`` (lazy import)."""
    try:
        from .theory import normal_form, spectrum
    except ImportError:
        return None
    return normal_form, spectrum


@dataclass(frozen=True)
class Theory:
    """The theory of one diagram: CL ``b1q``, ``beta``, the ``n``-node critical ``b1``."""

    q: int
    kappa: float
    sigma: float
    b3: float
    n: int | None
    b1q: float
    beta: float
    b1c_n: float
    b1c_mode: int
    source: str

    def r(self, b1: np.ndarray, finite_n: bool = False) -> np.ndarray:
        """Eq. (eqn:rth) on the branch ``b1 < b1c``, ``0`` above (nan if ``beta <= 0``)."""
        b1c = self.b1c_n if finite_n else self.b1q
        mod = _theory_module()
        if mod is not None:
            return np.asarray(
                mod[0].predicted_r(b1, self.q, self.kappa, self.sigma, self.b3, b1c=b1c), float
            )
        return _fallback_predicted_r(b1, self.q, self.kappa, self.sigma, self.b3, b1c=b1c)

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def theory(q: int, kappa: float, sigma: float, b3: float, n: int | None = None) -> Theory:
    """The coefficients of eq. (eqn:rth) from :mod:`twistkit.theory` (or the fallback)."""
    mod = _theory_module()
    if mod is not None:
        normal_form, spectrum = mod
        co = normal_form.coefficients(q, kappa, sigma, b3)
        b1q, beta = float(co.b1q), float(co.beta)
        b1c, mode = spectrum.finite_n_critical_b1(n, q, kappa, sigma) if n else (b1q, q)
        source = "twistkit.theory"
    else:
        co = _fallback_coefficients(q, kappa, sigma, b3)
        b1q, beta = co.b1q, co.beta
        b1c, mode = _fallback_finite_n_critical_b1(n, q, kappa, sigma) if n else (b1q, q)
        source = "twistkit.bifurcation fallback"
    return Theory(int(q), float(kappa), float(sigma), float(b3), n, b1q, beta, float(b1c),
                  int(mode), source)


def predicted_r(b1, q: int, kappa: float, sigma: float, b3: float, b1c: float | None = None):
    """Eq. (eqn:rth): ``sqrt(-(b1 - b1c) / beta)`` for ``b1 < b1c``, else 0 (``b1c = b1q``)."""
    mod = _theory_module()
    if mod is not None:
        return mod[0].predicted_r(b1, q, kappa, sigma, b3, b1c=b1c)
    return _fallback_predicted_r(b1, q, kappa, sigma, b3, b1c=b1c)


def bifurcation_diagram(
    q: int,
    kappa: float,
    sigma: float,
    b3: float,
    b1_values,
    *,
    n: int = 1000,
    out: str | os.PathLike | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    settings: RunSettings | None = None,
    seed: int | None = None,
    omega: float | None = None,
    target: str = "network",
    model: str = "km",
    graph: str = "ring",
    modes: int = 256,
    t_max: float | None = None,
    chunk: float | None = None,
    rtol_r: float = 1e-3,
    atol_r: float = 1e-6,
    save_final: bool = False,
    retry_failed: bool = False,
    processes: bool = True,
    progress: Any = None,
    stats: dict | None = None,
):
    """Steady-state sweep over ``b1`` for one diagram of the paper (figs. fig:5a4-fig:6b4).

    Parameters
    ----------
    q, kappa, sigma, b3 : model parameters (``omega`` defaults to eq. (omega))
    b1_values : sequence of float or str
        The ``b1`` axis (a ``"START:STOP:COUNT"`` or ``"V1,V2"`` string is accepted).
    n : int
        Oscillators (the paper: 1000).
    out : path, optional
        Sweep store (resumable); default a temporary one, removed afterwards.
    scheduler, workers, processes, progress, stats
        Execution, see :func:`twistkit.sweep.run_sweep`.
    settings : RunSettings, optional
        ``t_end`` is the shortest run (default 1000 as in the paper), ``seed`` the initial
        condition (``seed`` overrides it).
    t_max, chunk, rtol_r, atol_r
        Stationarity options of :func:`twistkit.steady.run_to_steady_state`.

    Returns
    -------
    xarray.Dataset
        The sweep dataset (dimension ``b1``) with the theory in ``attrs`` (``theory_b1q``,
        ``theory_beta``, ``theory_b1c_n``, ``theory_b1c_mode``, ``theory_source``).
    """
    from .sweep import run_sweep

    settings = settings or RunSettings()
    if seed is not None:
        settings = settings.replace(seed=seed)
    base = Params(n=n, q=q, kappa=kappa, sigma=sigma, omega=omega, b1=0.0, b3=b3,
                  target=target)
    kw = dict(scheduler=scheduler, workers=workers, model=model, graph=graph, modes=modes,
              t_max=t_max, chunk=chunk, rtol_r=rtol_r, atol_r=atol_r, save_final=save_final,
              retry_failed=retry_failed, processes=processes, progress=progress, stats=stats)
    with contextlib.ExitStack() as stack:
        if out is None:
            out = stack.enter_context(tempfile.TemporaryDirectory(prefix="twistkit-bif-"))
            out = os.path.join(out, "sweep")
        ds = run_sweep(base, settings, {"b1": b1_values}, out=out, **kw)
    th = theory(base.q, base.kappa, base.sigma, base.b3, base.n if model == "km" else None)
    ds.attrs.update(
        theory_b1q=th.b1q,
        theory_beta=th.beta,
        theory_b1c_n=th.b1c_n,
        theory_b1c_mode=th.b1c_mode,
        theory_source=th.source,
    )
    return ds


def _base(ds, name: str):
    import json

    if f"base_{name}" in ds.attrs:
        return ds.attrs[f"base_{name}"]
    return json.loads(ds.attrs["config"])["base_params"][name]


def plot_bifurcation(ds, ax=None, *, finite_n: bool = True):
    """Draw ``r`` against ``b1`` (red dots) with eq. (eqn:rth) (black lines).

    Solid: the CL bifurcation point ``b1q``; dashed: the critical ``b1`` of ``n`` nodes.
    Open red circles mark points that did not become stationary before ``t_max``; crosses
    mark failed points (at ``r = 0``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    if ax is None:
        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5.0, 3.8), constrained_layout=True)
    else:
        fig = ax.figure
    q, kappa, sigma, b3 = (_base(ds, k) for k in ("q", "kappa", "sigma", "b3"))
    model = ds.attrs.get("model", "km")
    n = int(_base(ds, "n")) if model == "km" else None
    th = theory(int(q), float(kappa), float(sigma), float(b3), n)
    b1 = np.broadcast_to(ds["b1"], ds["r"].shape).ravel()
    r = ds["r"].values.ravel()
    ok = ds["status"].values.ravel() == "success"
    conv = ds["converged"].values.ravel() & ok
    lo, hi = float(np.min(b1)), float(np.max(b1))
    pad = 0.02 * (hi - lo or 1.0)
    grid = np.linspace(lo - pad, hi + pad, 400)
    ax.plot(grid, th.r(grid), "k-", lw=1.2, label=f"theory, CL $b_{{1q}}$ = {th.b1q:.5f}")
    if finite_n and n is not None:
        ax.plot(grid, th.r(grid, finite_n=True), "k--", lw=1.0,
                label=f"theory, n = {n}: $b_{{1c}}$ = {th.b1c_n:.5f}")
    ax.plot(b1[conv], r[conv], "o", color="red", ms=3.5, label="simulation")
    unconv = ok & ~conv
    if unconv.any():
        ax.plot(b1[unconv], r[unconv], "o", mfc="none", mec="red", ms=5,
                label="not stationary at $t_{max}$")
    if (~ok).any():
        ax.plot(b1[~ok], np.zeros((~ok).sum()), "x", color="gray", label="failed")
    sig = "0" if sigma == 0 else (r"\pi/3" if abs(sigma - math.pi / 3) < 1e-12 else f"{sigma:g}")
    ax.set_title(
        rf"{'KM, n = ' + str(n) if n else 'CL'}, $\kappa$ = {kappa:g}, "
        rf"$\sigma = {sig}$, q = {q}, $b_3$ = {b3:g}",
        fontsize=9,
    )
    ax.set_xlabel("$b_1$")
    ax.set_ylabel("$r$")
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7, frameon=False)
    return fig
