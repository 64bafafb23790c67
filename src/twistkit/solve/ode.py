"""The ODE solvers: SciPy's ``solve_ivp`` methods and the compiled DOP853.

Both follow the :class:`~twistkit.solve.solver.Solver` contract.  Before they integrate, a
problem that comes in pieces (frequency offsets, partial control:
:meth:`~twistkit.models.base.Problem.feedback_split`) is put in the form
:func:`~twistkit.solve.forms.ode_form` gives, whose coupling is the model's compiled kernel.

:class:`ScipySolver`
    ``solve_ivp`` with the method of its name (``DOP853``, the paper's solver and the
    reference, ``RK45``, ``LSODA``, ...) over the problem's right-hand side evaluated by its
    kernel backend (:func:`twistkit.solve.kernels.make_rhs`).
:class:`Dop853Solver`
    ``dop853-numba``, the compiled transcription of SciPy's DOP853
    (:func:`twistkit.solve.kernels.integrator.integrate_spec`) over the problem's
    :class:`~twistkit.models.base.KernelSpec`.  A problem without one, or an O(n^2)
    coupling above :data:`~twistkit.solve.kernels.policy.O_N2_LIMIT` unknowns, is handed
    to SciPy's DOP853 (the same method and step-size control, with Python overhead) over
    the backend's ``rhs``; ``Solution.extra["fallback"]`` then says why.
:class:`CallableSolver`
    a function ``fn(problem, y0, t_eval, settings, progress) -> Solution`` registered as a
    solver (:func:`twistkit.solve.integrate.register_method`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from twistkit.params import RunSettings
from twistkit.registry import numba_available
from twistkit.solve.forms import ode_form
from twistkit.solve.kernels.backends import make_rhs
from twistkit.solve.kernels.integrator import METHOD, integrate_spec
from twistkit.solve.kernels.policy import O_N2_LIMIT
from twistkit.solve.options import BuildPolicy, StepControl
from twistkit.solve.scipy_methods import scipy_method
from twistkit.solve.solution import Solution
from twistkit.solve.solver import Integrable, Progress, Solver, SolverKind

if TYPE_CHECKING:
    from twistkit.models.perturbations import Perturbations

__all__ = ["ScipySolver", "Dop853Solver", "CallableSolver", "fallback_reason"]


@dataclass(frozen=True)
class ScipySolver(Solver):
    """SciPy's ``solve_ivp`` method ``name`` behind the solver contract.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=20, kappa=0.2, b1=0.5))
    >>> sol = ScipySolver("RK45")(prob, np.full(20, 0.1), np.array([0.0, 5.0]),
    ...                           tk.RunSettings(t_end=5, method="RK45"))
    >>> sol.method, sol.success
    ('RK45', True)
    """

    name: str = "DOP853"
    kind: ClassVar[SolverKind] = SolverKind.ODE

    def solve(self, problem: Integrable, y0: np.ndarray, t_eval: np.ndarray,
              settings: RunSettings, progress: Progress | None = None) -> Solution:
        """Integrate ``make_rhs(problem)`` with ``solve_ivp`` (see the class)."""
        form = ode_form(problem)
        return scipy_method(self.name)(make_rhs(form), y0, t_eval, settings, progress)


def fallback_reason(problem: Integrable) -> str | None:
    """Why the compiled DOP853 hands ``problem`` to SciPy's DOP853, or ``None``.

    Examples
    --------
    >>> import twistkit as tk
    >>> fallback_reason(tk.KuramotoProblem(tk.Params(n=20, kappa=0.2))) is None
    True
    """
    spec = problem.kernel_spec()
    if spec is None:
        return "scipy DOP853: the problem has no compiled kernel"
    if spec.quadratic and spec.n > O_N2_LIMIT:
        # the compiled loop applies circulant/dense couplings (the CL's box kernel, a
        # DenseCoupling) in O(n^2) per evaluation; the backend's rhs does it in O(n log n)
        # by FFT (CL) or with BLAS, which wins beyond a few hundred unknowns
        return "scipy DOP853: O(n^2) coupling in the compiled loop; the rhs's FFT/BLAS path"
    return None


@dataclass(frozen=True)
class _Fallback(Solver):
    """SciPy's DOP853 in place of the compiled one, saying why in ``extra["fallback"]``."""

    reason: str
    name: str = "DOP853"
    kind: ClassVar[SolverKind] = SolverKind.ODE

    def solve(self, problem: Integrable, y0: np.ndarray, t_eval: np.ndarray,
              settings: RunSettings, progress: Progress | None = None) -> Solution:
        sol = ScipySolver("DOP853").solve(problem, y0, t_eval, settings, progress)
        sol.extra["fallback"] = self.reason
        return sol


@dataclass(frozen=True)
class Dop853Solver(Solver):
    """``dop853-numba``: the compiled DOP853 behind the solver contract.

    Attributes
    ----------
    build : BuildPolicy
        Whether the ahead-of-time library is used, and built after a serial numba run.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=100, q=1, kappa=0.3, b1=0.5))
    >>> sol = Dop853Solver()(prob, 0.1 * np.ones(100), np.array([0.0, 50.0]),
    ...                      tk.RunSettings(t_end=50))
    >>> sol.method, sol.status
    ('dop853-numba', <Status.SUCCESS: 'success'>)
    """

    build: BuildPolicy = field(default_factory=BuildPolicy)
    name: str = METHOD
    kind: ClassVar[SolverKind] = SolverKind.ODE

    def available(self) -> bool:
        """Whether numba imports."""
        return numba_available()

    def configure(self, perturbations: Perturbations | None = None,
                  build: BuildPolicy | None = None) -> Solver:
        """This solver with the build policy ``build`` (when given)."""
        return self if build is None else dataclasses.replace(self, build=build)

    def resolve(self, problem: Integrable) -> Solver:
        """SciPy's DOP853 for a problem without a usable kernel (:func:`fallback_reason`)."""
        reason = fallback_reason(problem)
        return self if reason is None else _Fallback(reason)

    def solve(self, problem: Integrable, y0: np.ndarray, t_eval: np.ndarray,
              settings: RunSettings, progress: Progress | None = None) -> Solution:
        """Integrate the problem's kernel with the compiled DOP853 (see the class)."""
        solver = self.resolve(problem)
        if solver is not self:
            return solver.solve(problem, y0, t_eval, settings, progress)
        spec = problem.kernel_spec()
        assert spec is not None  # resolve() hands kernel-less problems to SciPy
        return integrate_spec(spec, y0, t_eval, StepControl.of(settings), build=self.build,
                              progress=progress)


@dataclass(frozen=True)
class CallableSolver(Solver):
    """A function ``fn(problem, y0, t_eval, settings, progress) -> Solution`` as a solver.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> from twistkit.solve.forms import FunctionProblem
    >>> alias = CallableSolver("alias", ScipySolver("DOP853").solve)
    >>> alias(FunctionProblem(lambda t, y: -y, 1), np.ones(1), np.array([0.0, 1.0]),
    ...       tk.RunSettings(t_end=1, method="DOP853")).success
    True
    """

    name: str
    fn: Callable[..., Solution]
    kind: ClassVar[SolverKind] = SolverKind.ODE

    def solve(self, problem: Integrable, y0: np.ndarray, t_eval: np.ndarray,
              settings: RunSettings, progress: Progress | None = None) -> Solution:
        """``fn`` on the problem's ODE form."""
        return self.fn(ode_form(problem), y0, t_eval, settings, progress)
