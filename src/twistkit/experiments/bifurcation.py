"""Bifurcation diagrams: steady-state amplitude ``r`` against ``b1`` with the theory curve.

:func:`bifurcation_diagram` sweeps ``b1`` (on Dask, through
:func:`twistkit.experiments.sweep.run_sweep`, resumable) and returns the sweep dataset;
:func:`twistkit.viz.bifurcation.plot_bifurcation` draws the simulated ``r``
(red dots, as in the paper's figs. fig:5a4, fig:5b4, fig:6a4, fig:6b4) with the prediction
eq. (29), ``r = sqrt(-(b1 - b1c) / beta)`` for ``b1 < b1c`` and ``r = 0`` above, as black
lines, once with the CL bifurcation point ``b1c = b1q`` of eq. (14) (solid) and once
with the critical ``b1`` of the network of ``n`` nodes (dashed).

The coefficients come from :mod:`twistkit.theory` (``normal_form.coefficients``,
``spectrum.finite_n_critical_b1``).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from dataclasses import dataclass
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.experiments.cluster import Execution
from twistkit.experiments.steady import SteadyOptions
from twistkit.experiments.sweep.grid import parse_values
from twistkit.experiments.sweep.run import SweepResult, run_sweep
from twistkit.expressions import as_float
from twistkit.models.spec import ModelSpec
from twistkit.params import Params, RunSettings
from twistkit.theory import normal_form, spectrum

__all__ = ["Theory", "theory", "bifurcation_diagram", "predicted_r"]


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
        """Eq. (29) on the branch ``b1 < b1c``, ``0`` above (nan if ``beta <= 0``)."""
        b1c = self.b1c_n if finite_n else self.b1q
        return np.asarray(
            normal_form.predicted_r(b1, self.q, self.kappa, self.sigma, self.b3, b1c=b1c),
            float,
        )

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def theory(q: int, kappa: float, sigma: float, b3: float, n: int | None = None) -> Theory:
    """The coefficients of eq. (29) from :mod:`twistkit.theory`."""
    co = normal_form.coefficients(q, kappa, sigma, b3)
    b1q, beta = float(co.b1q), float(co.beta)
    b1c, mode = spectrum.finite_n_critical_b1(n, q, kappa, sigma) if n else (b1q, q)
    return Theory(int(q), float(kappa), float(sigma), float(b3), n, b1q, beta, float(b1c),
                  int(mode), "twistkit.theory")


def predicted_r(b1, q: int, kappa: float, sigma: float, b3: float, b1c: float | None = None):
    """Eq. (29): ``sqrt(-(b1 - b1c) / beta)`` for ``b1 < b1c``, else 0 (``b1c = b1q``)."""
    return normal_form.predicted_r(b1, q, kappa, sigma, b3, b1c=b1c)


def _check_gains(b1_values: Any) -> None:
    """Refuse a ``b1`` axis with a negative gain (one line naming ``b1``)."""
    values = (parse_values("b1", b1_values) if isinstance(b1_values, str)
              else np.array([as_float(v, "b1") for v in np.ravel(np.asarray(b1_values,
                                                                             dtype=object))]))
    if (values < 0).any():
        raise ParameterError("b1", b1_values, "values b1 >= 0")


def bifurcation_diagram(
    base: Params,
    b1_values: Any,
    settings: RunSettings | None = None,
    out: str | os.PathLike | None = None,
    *,
    model: ModelSpec | None = None,
    steady: SteadyOptions | None = None,
    execution: Execution | None = None,
    save_final: bool = False,
) -> SweepResult:
    """Steady-state sweep over ``b1`` for one diagram of the paper (Figs. 5a4 to 6b4 of the paper).

    Parameters
    ----------
    base : Params
        ``n, q, kappa, sigma, omega, b3`` of the diagram (its ``b1`` is ignored).
    b1_values : sequence of float or str
        The ``b1`` axis, values ``>= 0`` (a ``"START:STOP:COUNT"`` or ``"V1,V2"`` string is
        accepted).
    settings : RunSettings, optional
        ``t_end`` is the shortest run (default 1000 as in the paper), ``seed`` the initial
        condition.
    out : path, optional
        Sweep store (resumable); default a temporary one, removed afterwards.
    model, steady, execution, save_final
        As for :func:`twistkit.experiments.sweep.run_sweep`.

    Returns
    -------
    SweepResult
        The sweep dataset (dimension ``b1``) with the theory in ``attrs`` (``theory_b1q``,
        ``theory_beta``, ``theory_b1c_n``, ``theory_b1c_mode``, ``theory_source``).

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.experiments.cluster import Execution
    >>> res = bifurcation_diagram(tk.Params(n=64, q=1, kappa=0.5, b3=0.5), [0.40, 0.46],
    ...                           tk.RunSettings(t_end=100),
    ...                           model=tk.ModelSpec("cl", modes=32),
    ...                           execution=Execution(processes=False, workers=1,
    ...                                               progress=False))
    >>> res.dataset.attrs["theory_b1q"] > 0.4
    True
    """
    _check_gains(b1_values)
    settings = settings or RunSettings()
    model = model or ModelSpec()
    base = base.replace(b1=0.0)
    with contextlib.ExitStack() as stack:
        if out is None:
            tmp = stack.enter_context(tempfile.TemporaryDirectory(prefix="twistkit-bif-"))
            out = os.path.join(tmp, "sweep")
        res = run_sweep(base, settings, {"b1": b1_values}, out, model=model, steady=steady,
                        execution=execution, save_final=save_final)
    th = theory(base.q, base.kappa, base.sigma, base.b3, base.n if model.is_network else None)
    res.dataset.attrs.update(
        theory_b1q=th.b1q,
        theory_beta=th.beta,
        theory_b1c_n=th.b1c_n,
        theory_b1c_mode=th.b1c_mode,
        theory_source=th.source,
    )
    return res
