"""One call for a design and its verification: what ``twistkit design`` runs."""

from __future__ import annotations

from twistkit.design.requirements import DesignProblem, Objective, Requirements
from twistkit.design.result import DesignResult
from twistkit.design.solve import DesignOptions, design
from twistkit.design.verify import VerifyOptions, verify_design
from twistkit.progress import ProgressArg

__all__ = ["run_design"]


def run_design(problem: DesignProblem, requirements: Requirements,
               objective: Objective | None = None, options: DesignOptions | None = None,
               verify: VerifyOptions | None = None, *,
               progress: ProgressArg = None) -> DesignResult:
    """:func:`~twistkit.design.design`, then with ``verify`` the simulations of
    :func:`~twistkit.design.verify_design` at the optimum (in ``result.verify``; not run
    for an infeasible request).

    Parameters
    ----------
    problem : DesignProblem
        The twisted state and its network.
    requirements : Requirements
        What the controlled state must meet.
    objective : Objective, optional
        What is minimised; default ``b1 + b3``.
    options : DesignOptions, optional
        Settings of the solver; the defaults unless given.
    verify : VerifyOptions, optional
        Run the verifying simulations with these tolerances; without it none are run.
    progress : callable or ProgressLike, optional
        Receives ``(done, total)`` control sets tried.

    Returns
    -------
    DesignResult
        The design; ``verify`` holds the dict of :func:`~twistkit.design.verify_design`
        when it was run, else ``None``.

    Examples
    --------
    >>> import twistkit as tk
    >>> res = run_design(DesignProblem(tk.Params(n=20, q=1, kappa=0.3)),
    ...                  Requirements(margin=0.1))
    >>> res.feasible, res.verify is None
    (True, True)
    """
    res = design(problem, requirements, objective, options, progress=progress)
    if verify is not None and res.feasible:
        res.verify = verify_design(problem, requirements, res, verify)
    return res
