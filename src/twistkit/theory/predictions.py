"""Predictions of Theorems thm:4a and thm:4b for one parameter set (``twistkit theory``).

:func:`analyse` gathers the linear theory (section 3), the centre-manifold coefficients
(section 4), the independent Galerkin value of ``beta`` and, optionally, what happens at a
given gain ``b1`` (CL and/or an ``n``-node ring).  Its dict is exactly the ``--json`` output
of ``twistkit theory``.
"""

from __future__ import annotations

import math
from typing import Any

from twistkit.errors import ParameterError
from twistkit.theory.normal_form import coefficients, hopf_period, rth_amplitude
from twistkit.theory.numerical import check_galerkin_q, numerical_normal_form
from twistkit.theory.spectrum import (
    check_b1,
    check_b3,
    check_kappa,
    check_sigma,
    critical_b1,
    finite_n_critical_b1,
    is_stable,
    kappa_q,
    zeta0,
)

__all__ = ["analyse"]


def analyse(
    q: int,
    kappa: float,
    sigma: float,
    b3: float,
    b1: float | None = None,
    n: int | None = None,
    graph: str = "ring",
) -> dict[str, Any]:
    r"""Linear and weakly nonlinear theory of the q-twisted state (``twistkit theory``).

    The critical gain $b_{1c} = \sup_{\ell} \chi_1(\ell, q)\cos\sigma$, the bifurcation gain
    $b_{1q} = \chi_1(q, q)\cos\sigma$, the centre-manifold coefficients with
    $\beta = \tfrac34 b_3 + \bar\beta_{1\sigma}$, an independent Galerkin value of $\beta$ and,
    optionally, the stability and predicted amplitude $r = \sqrt{-(b_1 - b_{1c})/\beta}$ at a
    given gain, for the continuum limit and for an ``n``-node ring.

    Parameters
    ----------
    q, kappa, sigma, b3
        Model parameters (``q >= 1``, ``0 < kappa <= 1/2``, ``|sigma| < pi/2``, ``b3 >= 0``).
    b1 : float, optional
        A gain at which to evaluate stability and the predicted amplitude.
    n : int, optional
        Number of oscillators of a ring for the finite-n critical gain.
    graph : str
        ``"ring"`` or ``"complete"`` (with ``n``).

    Returns
    -------
    dict
        Keys ``zeta0, kappa_q, b1q, critical_b1, critical_mode, beta1, beta2, delta1,
        delta2, rho1, rho2, mu2q, nuq, nu2q, c1, c2, beta1bar, beta1sigma, beta,
        beta_numerical, beta_rel_diff, bifurcation, supercritical, hypotheses_hold, mu_max,
        mu_max_mode, hopf_period``; with ``b1`` also ``stable``, ``predicted_r`` and (Hopf)
        ``hopf_period_corrected`` (the period including the $O(r^2)$ frequency shift
        $-\operatorname{Im}(c_1) r^2/4$ of the Galerkin normal form); with ``n`` also
        ``finite_n_critical_b1``, ``finite_n_critical_mode``; with both also ``stable_finite_n``
        and ``predicted_r_finite_n`` (the amplitude about the finite-n critical gain).
        ``beta`` is $\beta_0$ for $\sigma = 0$ and $\beta_\sigma$ otherwise. The reference
        page *JSON output* describes every key.

    Examples
    --------
    >>> import math
    >>> d = analyse(1, 0.5, math.pi / 3, 0.5, b1=0.2)
    >>> d["bifurcation"], d["b1q"], d["stable"], round(d["predicted_r"], 6)
    ('hopf', 0.25, False, 0.339935)
    """
    q = check_galerkin_q(q)  # before any work of size q
    kappa = check_kappa(kappa)
    sigma = check_sigma(sigma)
    b3 = check_b3(b3)
    nf = coefficients(q, kappa, sigma, b3)
    num = numerical_normal_form(q, kappa, sigma, b3)
    b1c, mode = critical_b1(q, kappa, sigma)
    out: dict[str, Any] = {
        "q": q,
        "kappa": kappa,
        "sigma": sigma,
        "b3": b3,
        "zeta0": zeta0(),
        "kappa_q": kappa_q(q),
        "b1q": nf.b1q,
        "critical_b1": b1c,
        "critical_mode": mode,
    }
    for key in (
        "beta1", "beta2", "delta1", "delta2", "rho1", "rho2", "mu2q", "nuq", "nu2q",
        "c1", "c2", "beta1bar", "beta1sigma", "beta",
    ):
        out[key] = getattr(nf, key)
    out["beta_numerical"] = num.beta
    out["beta_rel_diff"] = (
        abs(num.beta - nf.beta) / abs(num.beta) if num.beta != 0 else abs(nf.beta)
    )
    out.update(
        bifurcation=nf.bifurcation,
        supercritical=nf.supercritical,
        hypotheses_hold=nf.hypotheses_hold,
        mu_max=nf.mu_max,
        mu_max_mode=nf.mu_max_mode,
        hopf_period=hopf_period(q, kappa, sigma),
    )
    if mode != q:
        out["note"] = (
            f"the first mode to lose stability is l = {mode}, not q: the twisted state is "
            f"already unstable at b1 = b1q"
        )
    if b1 is not None:
        b1 = check_b1(b1)
        out["b1"] = b1
        out["stable"] = is_stable(q, kappa, sigma, b1)
        r = rth_amplitude(b1, nf.b1q, nf.beta)
        out["predicted_r"] = r
        if nf.bifurcation == "hopf":
            rate = -nf.nuq + num.c1.imag * (r * r if math.isfinite(r) else 0.0) / 4
            out["hopf_period_corrected"] = 2 * math.pi / abs(rate) if rate else math.inf
    if n is not None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 3 or 2 * q >= n:
            raise ParameterError("n", n, f"an integer n >= 3 with n > 2 q (q = {q})")
        fb1, fmode = finite_n_critical_b1(n, q, kappa, sigma, graph)
        out["n"] = n
        out["finite_n_critical_b1"] = fb1
        out["finite_n_critical_mode"] = fmode
        if b1 is not None:
            out["stable_finite_n"] = is_stable(q, kappa, sigma, b1, n=n, graph=graph)
            out["predicted_r_finite_n"] = rth_amplitude(b1, fb1, nf.beta)
    return out
