"""The theory's predictions for a run's perturbations (:func:`robustness_predictions`)
and their simulated counterpart (:func:`rms_deviation`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.theory.robustness.delay import critical_delay, delay_abscissa
from twistkit.theory.robustness.heterogeneity import response_rms
from twistkit.theory.robustness.noise import noise_msd, noise_msd_cl
from twistkit.theory.robustness.partial import partial_control
from twistkit.theory.robustness.spectra import (
    cl_twisted_spectrum,
    jacobian_row,
    nonneg,
    twisted_spectrum,
)

__all__ = [
    "robustness_predictions",
    "rms_deviation",
]


def robustness_predictions(
    params,
    graph="ring",
    *,
    noise: float | None = None,
    delay: float | None = None,
    delta_omega: np.ndarray | None = None,
    controlled: np.ndarray | None = None,
    model: str = "km",
) -> dict[str, Any]:
    r"""The theory keys of ``twistkit theory`` for delay, noise, heterogeneity and partial control.

    One group of keys per option given (``None``: option absent, keys omitted). ``delay``:
    ``critical_delay`` and ``delay_crossing_frequency`` (``None`` if stable for all delays;
    ``critical_delay = 0`` if unstable already without delay) and ``delay_stable`` (the
    spectral abscissa at the given delay is negative); ``noise``: ``msd_predicted``
    (:func:`noise_msd`) and ``msd_predicted_cl``; ``delta_omega``: ``rms_deviation_predicted``
    (:func:`response_rms`); ``controlled`` (a mask): ``critical_b1``, ``stabilisable``,
    ``pinned_abscissa``, ``partial_method`` under partial control. Circulant graphs only; the
    options are not combined (each is predicted about the plain state). ``model="cl"``: the
    delay and the noise from the continuum-limit spectrum; heterogeneity and partial control
    are network-only.

    Parameters
    ----------
    params : Params
        The parameters.
    graph : str or Coupling
        A circulant graph.
    noise : float, optional
        Noise intensity $D$.
    delay : float, optional
        Feedback delay $\tau$.
    delta_omega : ndarray, optional
        Frequency offsets (:func:`frequency_offsets`).
    controlled : bool ndarray, optional
        Mask of the controlled nodes (:func:`control_mask`).
    model : str
        ``"km"`` (the network) or ``"cl"`` (the continuum limit).

    Returns
    -------
    dict
        The keys named above.

    Examples
    --------
    >>> import twistkit as tk
    >>> d = robustness_predictions(tk.Params(n=50, kappa=0.3, b1=0.5), noise=0.01)
    >>> sorted(d)
    ['msd_predicted', 'msd_predicted_cl']
    """
    from twistkit.models.spec import ModelSpec

    continuum = not ModelSpec(model).is_network  # validates the name
    out: dict[str, Any] = {}
    if delay is not None:
        tau = nonneg(delay, "delay")
        if continuum:
            a = cl_twisted_spectrum(params.q, params.kappa, params.sigma)
        else:
            a = twisted_spectrum(params, graph, b1=0.0)
        th = critical_delay(a, params.b1)
        out["critical_delay"] = th.tau_c
        out["delay_crossing_frequency"] = th.omega_c
        out["delay_stable"] = bool(delay_abscissa(a, params.b1, tau) < 0)
    if noise is not None:
        cl = noise_msd_cl(params.q, params.kappa, params.sigma, params.b1, noise)
        if continuum:
            out["msd_predicted"] = cl
        else:
            out["msd_predicted"] = noise_msd(twisted_spectrum(params, graph), noise)
            out["msd_predicted_cl"] = cl
    if continuum and (delta_omega is not None or controlled is not None):
        raise ParameterError("model", model, "km for heterogeneity and partial control")
    if delta_omega is not None:
        out["rms_deviation_predicted"] = response_rms(twisted_spectrum(params, graph),
                                                      delta_omega)
    if controlled is not None:
        res = partial_control(jacobian_row(params, graph), controlled)
        out["critical_b1"] = res.critical_b1
        out["stabilisable"] = res.stabilisable
        out["pinned_abscissa"] = res.pinned_abscissa
        out["partial_method"] = res.method
    return out


def rms_deviation(t: np.ndarray, v: np.ndarray, t_end: float | None = None) -> float:
    r"""Simulated counterpart of the predictions: the root-mean-square deviation from the target.

    The square root of the time average, over the saved times in $[t_\mathrm{end}/2,
    t_\mathrm{end}]$, of $\frac1n \sum_k v_k(t)^2$ ($v$ the deviation from the target orbit,
    no mean removed). Its square estimates :func:`noise_msd` (noise) and :func:`response_rms`
    squared (heterogeneity).

    Parameters
    ----------
    t : ndarray, shape (T,)
        Saved times.
    v : ndarray, shape (T, n)
        Deviation from the target at those times.
    t_end : float, optional
        End of the window; defaults to ``t[-1]``.

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> v = np.array([[9.0, 9.0], [1.0, 1.0], [1.0, -1.0]])
    >>> rms_deviation(np.array([0.0, 1.0, 2.0]), v)      # the window [1, 2]
    1.0
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    if v.ndim != 2 or v.shape[0] != t.size or t.size == 0:
        raise ParameterError("v", v.shape, "states of shape (len(t), n)")
    te = float(t[-1]) if t_end is None else float(t_end)
    sel = (t >= te / 2) & (t <= te)
    if not np.any(sel):
        raise ParameterError("t", te, "saved times in [t_end/2, t_end]", "none saved")
    return float(np.sqrt(np.mean(np.mean(v[sel] ** 2, axis=1))))
