"""The theory of one parameter set, as ``twistkit theory`` reports it.

:class:`TheoryPoint` holds the parameter set (validated once); :func:`theory_report` gathers
the linear and weakly nonlinear theory (:func:`~twistkit.theory.predictions.analyse`, or
:func:`~twistkit.theory.kernel_theory.analyse_kernel` for a coupling kernel) and the
robustness predictions (:func:`~twistkit.theory.robustness.robustness_predictions`) for the
perturbation options given.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from twistkit.errors import ParameterError

__all__ = ["THEORY_GRAPHS", "FULL_CONTROL_KEYS", "TheoryPoint", "theory_report"]

#: Graphs of the finite-n theory.
THEORY_GRAPHS = ("ring", "complete")


@dataclass(frozen=True)
class TheoryPoint:
    """A parameter set of the theory: the q-twisted state at ``(kappa, sigma, b3)``, and
    optionally a gain ``b1`` and an ``n``-node graph.

    Parameters
    ----------
    q : int
        Twist of the target (validated by :func:`~twistkit.theory.predictions.analyse`).
    kappa, sigma, b3 : float
        Neighbourhood size, phase lag and cubic gain.
    b1 : float, optional
        A gain at which to evaluate stability, the predicted amplitude and the noise and
        delay predictions.
    n : int, optional
        Nodes of the finite graph (finite-n critical gain; frequency offsets and partial
        control need it); without it the robustness predictions are those of the CL.
    graph : {"ring", "complete"}
        The finite graph; the complete graph has ``kappa = 1/2``.

    Raises
    ------
    ParameterError
        For an unknown graph, or the complete graph with ``kappa != 1/2``.

    Examples
    --------
    >>> TheoryPoint(q=2, kappa=0.4, b1=0.3).graph
    'ring'
    >>> TheoryPoint(q=1, kappa=0.4, graph="complete")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: kappa = 0.4 is out of range; allowed: kappa = 1/2 on the complete graph
    """

    q: int
    kappa: float = 0.4
    sigma: float = 0.0
    b3: float = 0.0
    b1: float | None = None
    n: int | None = None
    graph: str = "ring"

    def __post_init__(self) -> None:
        if self.graph not in THEORY_GRAPHS:
            raise ParameterError("graph", self.graph, " or ".join(THEORY_GRAPHS), "unknown")
        if self.graph == "complete" and self.kappa != 0.5:
            raise ParameterError("kappa", self.kappa, "kappa = 1/2 on the complete graph")


def theory_report(point: TheoryPoint, *, kernel: Any = None,
                  perturbations: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The theory of ``point``: one flat dict (the ``--json`` output of ``twistkit theory``).

    Parameters
    ----------
    point : TheoryPoint
        The parameter set.
    kernel : CouplingKernel, optional
        A translation-invariant coupling kernel instead of the box of ``kappa``
        (:func:`~twistkit.theory.kernel_theory.analyse_kernel`) on its weighted ring
        (``point.graph`` must be ``"ring"``); not with ``perturbations``.
    perturbations : mapping, optional
        The perturbation options given (fields of
        :class:`~twistkit.models.perturbations.Perturbations` and their values); each one
        given adds its predictions: ``delay`` and ``noise`` need ``point.b1``, frequency
        offsets (``omega_spread``, ``omegas``) and partial control (``controlled``) need
        ``point.n``.  With ``controlled`` on some of the nodes, ``critical_b1``,
        ``stabilisable`` and (with ``b1``) ``stable`` describe that partial control, and
        agree: ``critical_b1`` is ``None`` exactly when no gain stabilises, and ``stable``
        implies ``stabilisable``; the full-control values of :data:`FULL_CONTROL_KEYS`
        are kept with the suffix ``_full_control``.  ``n_controlled`` counts the
        controlled nodes.

    Returns
    -------
    dict

    Examples
    --------
    >>> d = theory_report(TheoryPoint(q=1, kappa=0.35, b1=0.2), perturbations={"delay": 0.5})
    >>> d["critical_delay"] > 0, "msd_predicted" in d
    (True, False)
    """
    from twistkit.theory.predictions import analyse

    if kernel is not None and point.graph != "ring":
        raise ParameterError("graph", point.graph, "ring (the kernel's weighted ring) with a "
                             "kernel", "inconsistent")
    given = dict(perturbations or {})
    pert = _perturbations(point, kernel, given) if given else None
    if kernel is not None:
        from twistkit.theory.kernel_theory import analyse_kernel

        out = analyse_kernel(point.q, kernel, point.sigma, point.b3, b1=point.b1, n=point.n)
    else:
        out = analyse(point.q, point.kappa, point.sigma, point.b3, b1=point.b1, n=point.n,
                      graph=point.graph)
    if pert is not None:
        out.update(_robustness(point, pert, given, out))
    return out


def _perturbations(point: TheoryPoint, kernel: Any, given: dict[str, Any]) -> Any:
    """The given perturbation options, validated, and what their predictions need."""
    from twistkit.models.perturbations import Perturbations

    pert = Perturbations(**given)
    if kernel is not None:
        raise ParameterError("kernel", kernel.text, "the box kernel with the robustness "
                             "options", "not supported")
    if (_heterogeneous(given) or "controlled" in given) and point.n is None:
        raise ParameterError("n", None, "an integer n >= 3 (the ring's size) for frequency "
                             "offsets and partial control", "missing")
    if ("noise" in given or "delay" in given) and point.b1 is None:
        raise ParameterError("b1", None, "a gain b1 > 0 for the noise and delay predictions",
                             "missing")
    if "controlled" in given and point.n is not None:
        from twistkit.theory.robustness import check_control_request

        n = int(point.n)  # a spectrum out of proportion is refused before any mask is drawn
        check_control_request(pert.controlled, n, lambda: pert.mask(n))
    return pert


def _heterogeneous(given: dict[str, Any]) -> bool:
    return "omega_spread" in given or "omegas" in given


def _robustness(point: TheoryPoint, pert: Any, given: dict[str, Any],
                out: dict[str, Any]) -> dict[str, Any]:
    """The keys of :func:`~twistkit.theory.robustness.robustness_predictions` for the options
    given: the finite-n graph with ``point.n``, else the CL (noise and delay only)."""
    import numpy as np

    from twistkit.params import Params
    from twistkit.theory.robustness import robustness_predictions

    n = point.n
    params = Params(n=n if n is not None else max(3, 2 * point.q + 1), q=point.q,
                    kappa=point.kappa, sigma=point.sigma,
                    b1=0.0 if point.b1 is None else point.b1, b3=point.b3)
    hetero = _heterogeneous(given)
    mask = pert.mask(params.n) if "controlled" in given else None
    pred = robustness_predictions(
        params, point.graph,
        noise=pert.noise if "noise" in given else None,
        delay=pert.delay if "delay" in given else None,
        delta_omega=(None if not hetero else
                     (pert.offsets(params.n) if pert.heterogeneous else np.zeros(params.n))),
        controlled=mask,
        model="km" if n is not None else "cl",
    )
    if mask is not None:
        if bool(mask.all()):
            pred.pop("critical_b1")  # every node controlled: critical_b1 keeps its meaning
        else:
            pred.update(_partial_keys(point, params, mask, pred, out))
        pred["n_controlled"] = int(mask.sum())
    return pred


#: Keys of full control that partial control replaces (``--controlled`` on some nodes): kept
#: with the suffix ``_full_control``, while the plain names describe the control requested.
FULL_CONTROL_KEYS = ("critical_b1", "stable", "stable_finite_n", "predicted_r",
                     "predicted_r_finite_n", "finite_n_critical_b1", "finite_n_critical_mode",
                     "hopf_period_corrected")


def _partial_keys(point: TheoryPoint, params: Any, mask: Any, pred: dict[str, Any],
                  out: dict[str, Any]) -> dict[str, Any]:
    """The report under partial control, consistent in itself: ``critical_b1`` (``None``
    when no gain stabilises), ``stabilisable`` (some gain stabilises) and, with ``b1``,
    ``stable`` (every eigenvalue of ``A - b1 diag(mask)`` of the n-node graph has a negative
    real part) and ``partial_abscissa`` (their largest real part); the full-control values
    under :data:`FULL_CONTROL_KEYS` with the suffix ``_full_control``."""
    import numpy as np

    from twistkit.theory.robustness import jacobian_row, partial_control_eigenvalues

    keys: dict[str, Any] = {}
    for key in FULL_CONTROL_KEYS:
        if key in out:
            keys[f"{key}_full_control"] = out.pop(key)
    if point.b1 is not None:
        lam = partial_control_eigenvalues(jacobian_row(params, point.graph), mask, point.b1)
        abscissa = float(np.max(lam.real))
        keys["partial_abscissa"] = abscissa
        keys["stable"] = abscissa < 0
        if keys["stable"]:
            keys["stabilisable"] = True  # this gain does (the search stops at its first bracket)
    return keys
