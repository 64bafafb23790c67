"""How the solvers see a problem: a function as a problem, and a model split into pieces.

A model whose feedback acts on a node subset or whose frequencies differ returns a
:class:`~twistkit.models.base.FeedbackSplit` from ``feedback_split()``; :func:`split_rhs`
evaluates it with the coupling's compiled kernel (its backend) plus the forcing and the
per-node feedback, and :func:`ode_form` turns such a problem into the
:class:`FunctionProblem` the ODE solvers integrate.  Every other problem is integrated as
it is.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from twistkit.models.base import FeedbackSplit, KernelSpec
from twistkit.solve.kernels.backends import RHS, make_rhs
from twistkit.solve.solver import Integrable

__all__ = ["FunctionProblem", "split_rhs", "ode_form"]


@dataclass
class FunctionProblem:
    r"""An ODE $\dot y = f(t, y)$ given by a function, as a minimal problem.

    For systems that are not twistkit models (Galerkin truncations, linear test equations);
    it has no compiled kernel and is evaluated with NumPy.

    Parameters
    ----------
    func : callable
        ``func(t, y)`` returning $\dot y$ as an array of shape ``(n,)``.
    n : int
        Dimension of the state.
    backend : str
        ``"numpy"`` (the only one).

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.solve.integrate import integrate
    >>> sol = integrate(FunctionProblem(lambda t, y: -y, 1), np.ones(1), np.array([0.0, 1.0]))
    >>> round(float(sol.y[-1, 0]), 8)
    0.36787944
    """

    func: Callable[[float, np.ndarray], np.ndarray]
    n: int
    backend: str = "numpy"

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """``func(t, y)``."""
        return self.func(t, y)

    def kernel_spec(self) -> KernelSpec | None:
        """``None``: no compiled kernel."""
        return None

    def feedback_split(self) -> FeedbackSplit | None:
        """``None``: one piece."""
        return None


def split_rhs(split: FeedbackSplit) -> RHS:
    """``rhs(t, v) = coupling(v) + forcing - gain1 v - gain3 v^3`` with the coupling evaluated
    by its own backend (compiled where it has a kernel).

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> from twistkit.models.perturbations import PerturbedProblem
    >>> prob = PerturbedProblem(tk.KuramotoProblem(tk.Params(n=8, kappa=0.25, b1=0.5)),
    ...                         mask=np.arange(8) % 2 == 0)
    >>> f = split_rhs(prob.feedback_split())
    >>> bool(np.allclose(f(0.0, np.ones(8)), prob.rhs(0.0, np.ones(8)), atol=1e-12))
    True
    """
    fc = make_rhs(split.coupling)
    g1, g3, dom = split.gain1, split.gain3, split.forcing
    cubic = bool(np.any(g3))

    def rhs(t: float, v: np.ndarray) -> np.ndarray:
        out = fc(t, v) + dom - g1 * v
        if cubic:
            out -= g3 * v * v * v
        return out

    return rhs


def ode_form(problem: Integrable) -> Integrable:
    """The problem the ODE solvers integrate: ``problem`` itself, or for a split problem a
    :class:`FunctionProblem` over :func:`split_rhs`.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=8, kappa=0.25))
    >>> ode_form(prob) is prob
    True
    """
    split = problem.feedback_split()
    if split is None:
        return problem
    return FunctionProblem(split_rhs(split), problem.n)
