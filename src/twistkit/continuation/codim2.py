"""Codimension-two points on the curves of :mod:`.curves`.

* ``degenerate-pitchfork``: on a pitchfork curve of the twisted state (sigma = 0), where
  the cubic coefficient of the branch's amplitude equation changes sign (the boundary
  between super- and subcritical bifurcation).  The coefficient is computed by the
  centre-manifold reduction of the discretised field in the reflection-odd subspace (the
  symmetry's fixed subspace, where the kernel is the single mode ``s = sin(2 pi l x)``):
  with ``J = dF(0)``, ``B``, ``C`` the second and third derivatives of ``F`` at the twisted
  state,

  .. math::

      J h_2 = -\\tfrac12 B(s, s), \\qquad
      g_3 = \\frac{\\langle s, B(s, h_2) + \\tfrac16 C(s, s, s)\\rangle}{\\langle s, s\\rangle},

  so that ``a' = (b1_l - b1) a + g_3 a^3`` (``g_3 < 0``: supercritical).  ``B`` and ``C``
  are central differences of the analytic Jacobian along ``s``; ``J`` is regularised on
  its kernel ``{sin, cos}`` of the mode pair.  The zero of ``g_3`` along the curve is found
  by Brent's method (:func:`cubic_coefficient`, :func:`degenerate_points`).
* ``mode-interaction`` (two modes critical at once) and ``hopf-hopf`` points are found while
  the curves are followed (:mod:`.curves`); ``cusp`` points of fold curves too.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize as sopt

from twistkit.continuation.crossing import TwistedCrossing, problem_at
from twistkit.continuation.curve_results import Codim2Point, Curves
from twistkit.continuation.problem import RelativeEquilibriumProblem
from twistkit.models.base import Problem

__all__ = ["cubic_coefficient", "degenerate_points"]


def cubic_coefficient(problem: Problem, mode: int, b1: float) -> float:
    """The cubic coefficient ``g_3`` of the mode-``mode`` pitchfork of the twisted state
    ``v = 0`` of ``problem`` at the gain ``b1`` (module docstring; meaningful where ``b1``
    is that mode's critical gain and sigma = 0).

    Examples
    --------
    Supercritical with a cubic gain b3 = 1, subcritical without it (CL, q = 1,
    kappa = 0.4):

    >>> import twistkit as tk
    >>> cl = lambda b3: tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b3=b3), modes=32)
    >>> b1c = tk.theory.spectrum.critical_b1(1, 0.4, 0.0)[0]
    >>> cubic_coefficient(cl(1.0), 1, b1c) < 0 < cubic_coefficient(cl(0.0), 1, b1c)
    True
    """
    rep = RelativeEquilibriumProblem(problem, "b1", mode)
    n = rep.n
    x = rep.x_nodes - rep.center
    s = np.sin(2 * np.pi * mode * x)
    c = np.cos(2 * np.pi * mode * x)
    zero = np.zeros(n)

    def jac(v: np.ndarray) -> np.ndarray:
        return np.array(rep.field_jacobian(v, b1))

    j0 = jac(zero)
    e2 = 1e-4
    jp, jm = jac(e2 * s), jac(-e2 * s)
    bss = (jp @ s - jm @ s) / (2 * e2)
    css = (jp @ s + jm @ s - 2 * j0 @ s) / e2**2
    proj = np.outer(s, s) / (s @ s) + np.outer(c, c) / (c @ c)
    h2 = np.linalg.solve(j0 + proj, -0.5 * bss)
    h2 -= (s @ h2) / (s @ s) * s + (c @ h2) / (c @ c) * c
    bsh = (jp @ h2 - jm @ h2) / (2 * e2)
    return float(s @ (bsh + css / 6.0) / (s @ s))


def degenerate_points(problem: Problem, res: Curves) -> list[Codim2Point]:
    """The degenerate pitchforks on the pitchfork curves of ``res`` (module docstring):
    where ``g_3`` changes sign between two points of a curve, located by Brent's method on
    ``g_3`` along the curve (its first parameter the exact critical gain there)."""
    out: list[Codim2Point] = []
    for idx, cv in enumerate(res.curves):
        if cv.kind != "pitchfork" or cv.mode is None or cv.param2 == "delay":
            continue
        eq = TwistedCrossing(problem, cv.param2, cv.mode)

        def g3(p2: float, cv=cv, eq=eq) -> float:
            prob = problem_at(problem, cv.param2, p2)
            return cubic_coefficient(prob, int(cv.mode or 1), eq.critical(p2))

        vals2 = np.asarray(cv.values2, float)
        # a handful of samples along the curve, then Brent on a sign change
        grid = np.linspace(vals2[0], vals2[-1], min(len(vals2), 9)) if vals2.size > 1 \
            else vals2
        g = [g3(float(p)) for p in grid]
        for a, b, ga, gb in zip(grid[:-1], grid[1:], g[:-1], g[1:], strict=True):
            if ga * gb < 0:
                root = float(sopt.brentq(g3, float(a), float(b), xtol=1e-12))
                out.append(Codim2Point("degenerate-pitchfork", idx, eq.critical(root), root,
                                       [int(cv.mode)]))
    return out
