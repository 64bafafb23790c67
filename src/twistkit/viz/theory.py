"""Figures of sections 3-4: fig:3a (chi_1 vs kappa), fig:4b (bar beta_1 vs kappa) and
fig:4c (bar beta_{1 sigma} vs sigma).  Each function returns ``(Figure, xarray.Dataset)``;
the dataset holds exactly the plotted data, with provenance attributes.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from twistkit.io import provenance  # noqa: E402
from twistkit.theory.normal_form import beta1sigma_half_published, coefficients  # noqa: E402
from twistkit.theory.spectrum import chi1, kappa_q  # noqa: E402
from twistkit.viz.common import styled  # noqa: E402

__all__ = ["fig_3a", "fig_4b", "fig_4c", "L_COLORS", "Q_COLORS"]

#: Line colours of fig:3a for l = 1..7 (caption of fig:3a).
L_COLORS = ("black", "red", "blue", "orange", "green", "purple", "brown")
#: Line colours of fig:4b/fig:4c for q = 1..4.
Q_COLORS = ("black", "red", "blue", "orange")


@styled
def fig_3a(num: int = 500, l_max: int = 7, q_max: int = 4):
    """fig:3a: ``chi_1(l, q)`` against ``kappa in (0, 1/2]`` for ``l = 1..7``, ``q = 1..4``."""
    kappa = np.linspace(0.5 / num, 0.5, num)
    ls = np.arange(1, l_max + 1)
    qs = np.arange(1, q_max + 1)
    data = np.array([[[chi1(int(l), int(q), k) for k in kappa] for l in ls] for q in qs])
    ds = xr.Dataset(
        {"chi1": (("q", "l", "kappa"), data, {"long_name": "chi_1(l, q)", "eq": "section 3"})},
        coords={"q": qs, "l": ls, "kappa": kappa},
        attrs=provenance(figure="fig:3a"),
    )
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), constrained_layout=True)
    for ax, q, tag in zip(axes.flat, qs, "abcd", strict=False):
        for li, l in enumerate(ls):
            ax.plot(kappa, data[q - 1, li], color=L_COLORS[li % len(L_COLORS)], lw=1.2,
                    label=f"l={l}")
        ax.axhline(0, color="0.6", lw=0.6)
        ax.axvline(kappa_q(int(q)), color="0.4", lw=0.8, ls="--", gid="critical:kappa_q",
                   label=r"$\kappa_q$" if q == qs[0] else None)
        ax.set_xlim(0, 0.5)
        ax.set_xlabel(r"$\kappa$")
        ax.set_ylabel(r"$\chi_1(l,q)$")
        ax.set_title(f"({tag}) q = {q}")
    axes.flat[0].legend(ncol=2)
    fig.suptitle(r"$\chi_1(l, q)$ against $\kappa$ for l = 1..7 (dashed: $\kappa_q$)")
    return fig, ds


@styled
def fig_4b(num: int = 500, q_max: int = 4):
    """fig:4b: ``bar beta_1`` (eq. (19)) against ``kappa``; dashed: ``kappa = kappa_q``."""
    kappa = np.linspace(0.5 / num, 0.5, num)
    qs = np.arange(1, q_max + 1)
    data = np.array([[coefficients(int(q), k, 0.0, 0.0).beta1bar for k in kappa] for q in qs])
    kq = np.array([kappa_q(int(q)) for q in qs])
    ds = xr.Dataset(
        {
            "beta1bar": (("q", "kappa"), data, {"long_name": "bar beta_1", "eq": "eq. (19)"}),
            "kappa_q": ("q", kq, {"long_name": "kappa_q = zeta_0/(2 pi q)"}),
        },
        coords={"q": qs, "kappa": kappa},
        attrs=provenance(figure="fig:4b"),
    )
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    for i, q in enumerate(qs):
        ax.plot(kappa, data[i], color=Q_COLORS[i % 4], label=f"q={q}")
        ax.axvline(kq[i], color=Q_COLORS[i % 4], ls="--", lw=0.9, gid="critical:kappa_q")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlim(0, 0.5)
    lo, hi = np.nanpercentile(data, [1, 99])
    ax.set_ylim(min(lo, -0.1) * 1.1, max(hi, 0.1) * 1.1)
    ax.set_xlabel(r"$\kappa$")
    ax.set_ylabel(r"$\bar\beta_1$")
    ax.set_title(r"$\bar\beta_1$ against $\kappa$: sigma = 0, b3 = 0 (dashed: $\kappa_q$)")
    ax.legend()
    return fig, ds


@styled
def fig_4c(num: int = 401, q_max: int = 4):
    """fig:4c: ``bar beta_{1 sigma}`` (eq. (23)) against ``sigma`` at kappa 0.4, 0.5.

    Solid: kappa = 0.4, q = 1..4; green dashed: kappa = 0.5 (independent of q).  The grey
    dotted line is the kappa = 1/2 closed form as printed in the paper (three times too
    large, ``docs/errata.md``), drawn for comparison.
    """
    sigma = np.linspace(-np.pi / 2, np.pi / 2, num)[1:-1]
    qs = np.arange(1, q_max + 1)
    d04 = np.array([[coefficients(int(q), 0.4, s, 0.0).beta1sigma for s in sigma] for q in qs])
    d05 = np.array([[coefficients(int(q), 0.5, s, 0.0).beta1sigma for s in sigma] for q in qs])
    pub = np.array([beta1sigma_half_published(s) for s in sigma])
    ds = xr.Dataset(
        {
            "beta1sigma": (
                ("kappa", "q", "sigma"),
                np.stack([d04, d05]),
                {"long_name": "bar beta_{1 sigma}", "eq": "eq. (23)"},
            ),
            "beta1sigma_half_published": (
                "sigma",
                pub,
                {"long_name": "printed kappa=1/2 closed form (erratum: 3x too large)"},
            ),
        },
        coords={"kappa": [0.4, 0.5], "q": qs, "sigma": sigma},
        attrs=provenance(figure="fig:4c"),
    )
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    for i, q in enumerate(qs):
        ax.plot(sigma, d04[i], color=Q_COLORS[i % 4], label=f"q={q}, kappa=0.4")
    ax.plot(sigma, d05[0], color="green", ls="--", label="kappa=0.5 (any q)")
    ax.plot(sigma, pub, color="0.5", ls=":", label="kappa=0.5, closed form as printed")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlim(-np.pi / 2, np.pi / 2)
    ax.set_xlabel(r"$\sigma$")
    ax.set_ylabel(r"$\bar\beta_{1\sigma}$")
    ax.set_title(r"$\bar\beta_{1\sigma}$ against $\sigma$: kappa = 0.4 and 0.5, b3 = 0")
    ax.legend()
    return fig, ds
