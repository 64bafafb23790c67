"""The spectral derivative on the circle, for the phase conditions and co-moving frames of
the continuation (the models' Jacobians are their own: ``problem.jacobian``)."""

from __future__ import annotations

import numpy as np
import scipy.fft as sfft

__all__ = ["spectral_derivative_matrix", "spectral_derivative"]


def spectral_derivative_matrix(npts: int) -> np.ndarray:
    """Dense matrix of ``d/dx`` on ``npts`` equispaced points of the unit circle (spectral).

    ``D v = ifft(2 pi i k fft(v))`` with ``k = fftfreq(npts) * npts`` and the Nyquist mode
    dropped, so ``D`` is real and skew-symmetric and exact on trigonometric polynomials of
    degree ``< npts / 2``.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.arange(16) / 16
    >>> bool(np.allclose(spectral_derivative_matrix(16) @ np.sin(2 * np.pi * x),
    ...                  2 * np.pi * np.cos(2 * np.pi * x)))
    True
    """
    k = sfft.fftfreq(npts, d=1.0 / npts)
    if npts % 2 == 0:
        k[npts // 2] = 0.0
    col = np.real(sfft.ifft(2j * np.pi * k))
    idx = (np.arange(npts)[:, None] - np.arange(npts)[None, :]) % npts
    return col[idx]


def spectral_derivative(v: np.ndarray) -> np.ndarray:
    """``D v`` for the matrix ``D`` of :func:`spectral_derivative_matrix`, by real FFTs
    (O(N log N) instead of a dense product; the same operator, equal to rounding).

    Examples
    --------
    >>> import numpy as np
    >>> v = np.random.default_rng(0).normal(size=12)
    >>> bool(np.allclose(spectral_derivative(v), spectral_derivative_matrix(12) @ v))
    True
    """
    v = np.asarray(v, dtype=float)
    npts = v.shape[-1]
    vh = sfft.rfft(v)
    k = np.arange(vh.shape[-1], dtype=float)
    if npts % 2 == 0:
        k[-1] = 0.0  # the Nyquist mode, dropped as in the matrix
    vh *= 2j * np.pi * k
    return sfft.irfft(vh, npts)
