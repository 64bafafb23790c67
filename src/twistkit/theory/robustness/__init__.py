"""Linear theory of the controlled twisted state when the paper's assumptions fail.

Four perturbations of eq. (1) are treated, all about the q-twisted state ``v = 0``
in the frame of the target (the variables of eq. (4)), whose Jacobian ``J`` on a
circulant graph (ring, complete) is circulant with the exact finite-n spectrum
``lam_m = a_m - b1`` of :func:`twistkit.theory.spectrum.finite_n_eigenvalues`
(``a_m`` the spectrum without feedback, ``a_0 = 0`` the rotation mode):

Heterogeneous frequencies
    ``omega_k = omega + delta_omega_k`` while the target keeps ``Omega_D^n`` of the base
    ``omega``: ``dv/dt = f(v) + delta_omega``.  The equilibrium of the linearisation is
    ``v* = -J^{-1} delta_omega`` (:func:`linear_response`), diagonal in Fourier space;
    the mean of ``delta_omega`` drives the ``m = 0`` mode, ``mean(v*) = mean(delta_omega)/b1``.
Additive noise
    ``dv = J v dt + sqrt(2 D) dW`` is an Ornstein-Uhlenbeck process.  ``J`` is circulant,
    hence normal (``J = U Lambda U^*`` with the unitary DFT ``U``) although not symmetric
    when ``sigma != 0``; the Lyapunov equation ``J C + C J^T + 2 D I = 0`` is then solved by
    ``C = U diag(D / (-Re lam_m)) U^*``, so the stationary mean-square deviation is
    ``msd = tr(C)/n = (D/n) sum_m 1/(-Re lam_m)`` (:func:`noise_msd`; Gardiner, *Stochastic
    Methods*, sec. 4.5.6, for the OU covariance).
Delayed feedback
    ``b1 e(t - tau) + b3 e(t - tau)^3``: per mode ``lam = a_m - b1 exp(-lam tau)``, solved by
    ``lam = a_m + W_k(-b1 tau exp(-a_m tau)) / tau`` over the branches ``W_k`` of the
    Lambert W function (Asl & Ulsoy, J. Dyn. Sys. Meas. Control 125 (2003) 215); the critical
    delay is the first crossing of the imaginary axis (:func:`critical_delay`).
Partial (pinning) control
    feedback on a subset ``P`` of the nodes: ``J_P = A - b1 diag(mask)``; block-circulant
    when the mask is periodic (``every:m``), which is solved by one ``m x m`` eigenproblem
    per wavenumber (Davis, *Circulant Matrices*, sec. 5.8), dense otherwise.

Every formula is checked by an independent route in ``tests/test_theory_robustness.py``
(dense matrices, Lyapunov solver, Chebyshev pseudospectral DDE generator, simulations).

The formulas are in :mod:`~twistkit.theory.robustness.spectra` (the spectra they use),
:mod:`~twistkit.theory.robustness.heterogeneity`, :mod:`~twistkit.theory.robustness.noise`,
:mod:`~twistkit.theory.robustness.delay` and :mod:`~twistkit.theory.robustness.partial`;
:mod:`~twistkit.theory.robustness.summary` gathers the predictions for a run.
"""

from __future__ import annotations

from twistkit.models.perturbations import (
    OMEGA_DISTRIBUTIONS,
    control_mask,
    frequency_offsets,
)
from twistkit.theory.robustness.delay import (
    DelayChart,
    DelayThreshold,
    critical_delay,
    dde_generator_eigenvalues,
    delay_abscissa,
    delay_roots,
    delay_stability_chart,
)
from twistkit.theory.robustness.heterogeneity import (
    HeterogeneityMargin,
    expected_response_msd,
    heterogeneity_margin,
    linear_response,
    offset_variance,
    response_rms,
)
from twistkit.theory.robustness.noise import (
    lyapunov_msd,
    noise_msd,
    noise_msd_cl,
)
from twistkit.theory.robustness.partial import (
    PartialControl,
    block_period,
    check_control_request,
    check_partial_size,
    mask_period,
    partial_control,
    partial_control_eigenvalues,
    partial_control_jacobian,
    pinned_eigenvalues,
)
from twistkit.theory.robustness.spectra import (
    cl_twisted_spectrum,
    jacobian_row,
    twisted_spectrum,
)
from twistkit.theory.robustness.summary import (
    rms_deviation,
    robustness_predictions,
)

__all__ = [
    "OMEGA_DISTRIBUTIONS",
    "frequency_offsets",
    "offset_variance",
    "twisted_spectrum",
    "cl_twisted_spectrum",
    "jacobian_row",
    "linear_response",
    "response_rms",
    "expected_response_msd",
    "HeterogeneityMargin",
    "heterogeneity_margin",
    "noise_msd",
    "noise_msd_cl",
    "lyapunov_msd",
    "delay_roots",
    "delay_abscissa",
    "DelayThreshold",
    "critical_delay",
    "DelayChart",
    "delay_stability_chart",
    "dde_generator_eigenvalues",
    "control_mask",
    "mask_period",
    "block_period",
    "check_control_request",
    "check_partial_size",
    "partial_control_jacobian",
    "partial_control_eigenvalues",
    "pinned_eigenvalues",
    "PartialControl",
    "partial_control",
    "robustness_predictions",
    "rms_deviation",
]
