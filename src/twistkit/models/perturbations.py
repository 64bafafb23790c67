"""Perturbations of the paper's model: heterogeneous frequencies, noise, delay, partial control.

The paper's oscillators are identical and noiseless, every node is controlled and the
feedback acts instantly.  :class:`Perturbations` says which of these assumptions a run
drops (``docs/robustness.md``):

``omega_spread``, ``omega_dist``, ``omega_seed`` or ``omegas``
    natural frequencies ``omega_k = omega + delta_omega_k`` (:func:`frequency_offsets` or
    the given offsets); the target orbit keeps ``Omega_D^n`` of the base ``omega``, so in
    its frame the vector field gains the constant ``delta_omega``.
``noise``, ``dt``
    additive white noise ``sqrt(2 D) dW_k`` on every oscillator, integrated with the fixed
    step ``dt`` (:func:`twistkit.solve.sde.solve_sde`).
``delay``
    the controller sees the phases with the delay ``tau``: the feedback is
    ``b1 e(t - tau) + b3 e(t - tau)^3`` (:func:`twistkit.solve.dde.solve_dde`; history: the
    initial deviation held constant).
``controlled``, ``control_seed``
    the feedback acts only on the nodes of :func:`control_mask`.

Heterogeneity and partial control change the model itself (a forcing and a feedback
mask: :class:`PerturbedProblem`, built by :meth:`twistkit.models.spec.ModelSpec.build`);
noise and delay choose the integrator
(:func:`twistkit.experiments.perturbed.integrate_perturbed`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.inputs import pinned, read_input_file, split_pinned
from twistkit.models.base import FeedbackSplit, KernelSpec, Symmetry, jacobian_operator
from twistkit.params import Params

if TYPE_CHECKING:  # SciPy's sparse linear algebra loads only when an operator is built
    from scipy.sparse.linalg import LinearOperator

__all__ = ["OMEGA_DISTRIBUTIONS", "PERTURBATION_NAMES", "frequency_offsets", "control_mask",
           "load_offsets", "Perturbations", "PerturbedProblem"]

#: Distributions of the frequency offsets (see :func:`frequency_offsets`).
OMEGA_DISTRIBUTIONS = ("gaussian", "lorentzian", "uniform")
#: Fields of :class:`Perturbations` that a sweep may vary (grid axes).
PERTURBATION_NAMES = ("delay", "noise", "omega_spread")


def _nonneg(value: Any, name: str, *, positive: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a finite number", "not a number") from None
    ok = math.isfinite(x) and (x > 0 if positive else x >= 0)
    if isinstance(value, bool) or not ok:
        raise ParameterError(name, value, f"a finite number {name} {'>' if positive else '>='} 0")
    return x


def _seed(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        try:
            if isinstance(value, str) and int(value) >= 0:
                return int(value)
        except ValueError:
            pass
        raise ParameterError(name, value, f"an integer {name} >= 0")
    return int(value)


def frequency_offsets(n: int, spread: float, dist: str = "gaussian", seed: int = 0) -> np.ndarray:
    r"""Draw the frequency offsets $\delta\omega_k$, $k = 1..n$, of heterogeneous oscillators.

    The natural frequencies become $\omega_k = \omega + \delta\omega_k$ (``--omega-spread``).
    ``gaussian``: normal with standard deviation ``spread``; ``lorentzian``: Cauchy with
    half-width ``spread``; ``uniform``: uniform on $[-\mathrm{spread}, \mathrm{spread}]$.

    Parameters
    ----------
    n : int
        Number of oscillators.
    spread : float
        Width of the distribution, ``>= 0`` (``0`` gives zeros).
    dist : str
        ``"gaussian"``, ``"lorentzian"`` or ``"uniform"``.
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (n,)

    Examples
    --------
    >>> frequency_offsets(4, 0.0).tolist()
    [0.0, 0.0, 0.0, 0.0]
    >>> w = frequency_offsets(1000, 0.1, "uniform", seed=1)
    >>> bool(abs(w).max() <= 0.1)
    True
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError("n", n, "an integer n >= 1")
    gamma = _nonneg(spread, "omega_spread")
    if dist not in OMEGA_DISTRIBUTIONS:
        raise ParameterError("omega_dist", dist, " or ".join(OMEGA_DISTRIBUTIONS), "unknown")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ParameterError("omega_seed", seed, "an integer seed >= 0")
    rng = np.random.default_rng(int(seed))
    if dist == "gaussian":
        x = rng.standard_normal(n)
    elif dist == "lorentzian":
        x = rng.standard_cauchy(n)
    else:
        x = rng.uniform(-1.0, 1.0, n)
    return gamma * x + 0.0  # + 0.0: no negative zeros when spread = 0


def control_mask(spec: str | np.ndarray | None, n: int, seed: int = 0) -> np.ndarray:
    """The controlled nodes as a boolean mask, from a spec string (``--controlled``).

    ``"all"`` (or ``None``): every node. ``"every:m"``: nodes ``k = 1, 1 + m, 1 + 2m, ...``
    (array positions ``i = 0, m, 2m, ...``), ``1 <= m <= n``. ``"fraction:p"``:
    ``max(1, round(p n))`` nodes drawn without replacement with
    ``numpy.random.default_rng(seed)``, ``0 < p <= 1``. ``"file:PATH"``: a text file
    (whitespace or comma separated) or ``.npy`` file (1-D, integer or float) of node labels
    ``k`` in ``1..n``, no duplicates; ``"file:PATH#sha256=HEX"``: the same, and the file's
    contents must still have that SHA-256. A boolean array of length ``n`` is returned as it is.

    Parameters
    ----------
    spec : str, bool array or None
        The set of controlled nodes.
    n : int
        Number of nodes.
    seed : int
        Seed of ``fraction:p``.

    Returns
    -------
    bool ndarray, shape (n,)

    Raises
    ------
    ParameterError
        Naming ``controlled``, with the allowed forms.

    Examples
    --------
    >>> control_mask("every:3", 7).astype(int).tolist()
    [1, 0, 0, 1, 0, 0, 1]
    >>> int(control_mask("fraction:0.25", 40, seed=2).sum())
    10
    """
    allowed = "all, every:m (1 <= m <= n), fraction:p (0 < p <= 1) or file:PATH"
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError("n", n, "an integer n >= 1")
    n = int(n)
    if spec is None:
        return np.ones(n, dtype=bool)
    if not isinstance(spec, str):
        mask = np.asarray(spec)
        if mask.dtype != bool or mask.shape != (n,):
            raise ParameterError("controlled", mask.shape, f"a boolean mask of {n} nodes")
        return mask.copy()
    text = spec.strip()
    if text == "all":
        return np.ones(n, dtype=bool)
    kind, sep, arg = text.partition(":")
    if not sep or kind not in ("every", "fraction", "file") or not arg.strip():
        raise ParameterError("controlled", spec, allowed, "not a control set")
    arg = arg.strip()
    if kind == "every":
        try:
            m = int(arg)
        except ValueError:
            raise ParameterError("controlled", spec, allowed, "not an integer m") from None
        if not 1 <= m <= n:
            raise ParameterError("controlled", spec, f"every:m with 1 <= m <= n = {n}")
        mask = np.zeros(n, dtype=bool)
        mask[::m] = True
        return mask
    if kind == "fraction":
        try:
            p = float(arg)
        except ValueError:
            raise ParameterError("controlled", spec, allowed, "not a number p") from None
        if not (math.isfinite(p) and 0 < p <= 1):
            raise ParameterError("controlled", spec, "fraction:p with 0 < p <= 1")
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ParameterError("control_seed", seed, "an integer seed >= 0")
        k = max(1, int(round(p * n)))
        idx = np.random.default_rng(int(seed)).choice(n, size=k, replace=False)
        mask = np.zeros(n, dtype=bool)
        mask[idx] = True
        return mask
    labels = _control_labels(arg)
    if labels.max() > n:
        raise ParameterError("controlled", "file:" + split_pinned(arg)[0],
                             f"node labels 1 <= k <= n = {n}", "a node out of range")
    mask = np.zeros(n, dtype=bool)
    mask[labels - 1] = True
    return mask


#: What ``omegas`` accepts (the ``allowed`` part of its errors).
_OMEGAS_ALLOWED = "a .npy (1-D, real) or text file of one finite offset per node"
#: What ``controlled`` accepts as a file.
_LABELS_ALLOWED = "a .npy (1-D, integer) or text file of distinct node labels 1..n"


def _read_node_values(name: str, path: str, allowed: str, sha256: str | None = None,
                      shown: Any = None) -> tuple[np.ndarray, str]:
    """The one reader of per-node value files (``omegas``, ``controlled``): the values as a
    1-D float array and the SHA-256 of the bytes they were parsed from.

    The file is read once by :func:`twistkit.inputs.read_input_file` (``sha256``: the
    digest it must have); a ``.npy`` file must hold a 1-D array of real numbers (not
    boolean, complex, text or objects), a text file numbers separated by whitespace or
    commas; the values must be finite and there must be at least one.  Every fault is one
    ``ParameterError`` naming ``name`` (showing ``shown``, default the path).
    """
    shown = path if shown is None else shown
    f = read_input_file(path, name, allowed=allowed, sha256=sha256)
    if Path(path).suffix == ".npy":
        try:
            arr = np.load(f.buffer(), allow_pickle=False)
        except (OSError, ValueError, EOFError) as err:
            raise ParameterError(name, shown, allowed,
                                 f"unreadable ({type(err).__name__})") from None
        kind = arr.dtype.kind
        if kind == "b":
            raise ParameterError(name, shown, allowed, "boolean, not numbers")
        if kind == "c":
            raise ParameterError(name, shown, allowed, "complex (values must be real)")
        if kind not in "iuf":
            raise ParameterError(name, shown, allowed, f"not numbers (dtype {arr.dtype})")
        if arr.ndim != 1:
            raise ParameterError(name, shown, allowed,
                                 f"an array of shape {arr.shape}, not one value per node "
                                 "(1-D)")
        vals = arr.astype(float)
    else:
        tokens = f.text(allowed).replace(",", " ").split()
        try:
            vals = np.array([float(t) for t in tokens], dtype=float)
        except ValueError:
            bad = next(t for t in tokens if not _is_number(t))
            raise ParameterError(name, shown, allowed,
                                 f"not numbers ({bad[:20]!r})") from None
    if vals.size == 0:
        raise ParameterError(name, shown, allowed, "empty")
    if not np.all(np.isfinite(vals)):
        raise ParameterError(name, shown, allowed, "not finite")
    return vals, f.sha256


#: The reader of per-node value files, for the other model modules (``--init file:PATH``).
read_node_values = _read_node_values


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _control_labels(arg: str) -> np.ndarray:
    """The node labels of ``file:PATH`` (``arg`` is ``PATH`` or ``PATH#sha256=HEX``):
    distinct integers ``>= 1``; the range ``<= n`` is checked by :func:`control_mask`."""
    path, sha256 = split_pinned(arg)
    shown = f"file:{path}"
    vals, _ = _read_node_values("controlled", path, _LABELS_ALLOWED, sha256, shown=shown)
    return _control_labels_check(shown, vals)


def _control_labels_check(spec: Any, vals: np.ndarray) -> np.ndarray:
    if np.any(vals != np.round(vals)):
        raise ParameterError("controlled", spec, "integer node labels 1..n", "not integers")
    if vals.min() < 1 or vals.max() > 2.0**53:
        raise ParameterError("controlled", spec, "node labels 1 <= k <= n",
                             "a node out of range")
    labels = vals.astype(np.int64)
    if np.unique(labels).size != labels.size:
        raise ParameterError("controlled", spec, "distinct node labels", "duplicate nodes")
    return labels


def load_offsets(path: str | Path) -> np.ndarray:
    """Frequency offsets from a ``.npy`` (1-D, real) or text file (one ``delta_omega_k`` per
    node, whitespace or comma separated); finite values only (:func:`_read_node_values`)."""
    return _read_node_values("omegas", str(path), _OMEGAS_ALLOWED)[0]


def _check_controlled(spec: Any) -> Any:
    """Syntax of a control set (the node range is checked by :func:`control_mask` at ``n``)."""
    if spec is None:
        return "all"
    if not isinstance(spec, str):
        mask = np.asarray(spec)
        if mask.dtype != bool or mask.ndim != 1:
            raise ParameterError("controlled", mask.shape, "a boolean mask of the nodes")
        return tuple(bool(x) for x in mask)
    text = spec.strip()
    if text.startswith("file:"):
        # read (once) and checked here; stored with the SHA-256 of its contents, so that
        # configurations and provenance name the contents, and every later read (each
        # mask, on any worker) must find the same bytes
        path, sha256 = split_pinned(text[5:].strip())
        shown = f"file:{path}"
        vals, digest = _read_node_values("controlled", path, _LABELS_ALLOWED, sha256,
                                         shown=shown)
        _control_labels_check(shown, vals)
        return "file:" + pinned(path, digest)
    if text.startswith("every:"):
        try:
            m = int(text[6:].strip())
        except ValueError:
            raise ParameterError("controlled", spec, "every:m with an integer m >= 1",
                                 "not an integer m") from None
        if m < 1:
            raise ParameterError("controlled", spec, "every:m with an integer m >= 1")
        return text
    control_mask(text, 1, 0)  # all, fraction:p (0 < p <= 1) or a malformed spec
    return text


@dataclass(frozen=True)
class Perturbations:
    """Which of the paper's assumptions a run drops (module docstring), validated once.

    Parameters
    ----------
    omega_spread : float
        Spread ``gamma >= 0`` of the frequency offsets (:func:`frequency_offsets`).
    omega_dist : {"gaussian", "lorentzian", "uniform"}
    omega_seed : int
        Seed of the offsets.
    omegas : sequence of float or path, optional
        The offsets ``delta_omega_k`` themselves (one per node; a ``.npy`` or text file),
        instead of ``omega_spread``.
    noise : float
        Noise intensity ``D >= 0``: ``sqrt(2 D) dW_k`` on every oscillator.
    dt : float
        Fixed step of the SDE integrator, ``> 0``.
    delay : float
        Feedback delay ``tau >= 0``.
    controlled : str or bool array
        ``all``, ``every:m``, ``fraction:p`` or ``file:PATH`` (:func:`control_mask`).
    control_seed : int
        Seed of ``fraction:p``.
    swept : tuple of str
        The fields a sweep sets point by point (its grid axes among
        :data:`PERTURBATION_NAMES`): a template for those points.  Not part of the
        configuration (:meth:`to_dict`).

    An option that differs from its default but acts on nothing is refused, not ignored:
    ``dt`` without ``noise``, ``omega_dist`` or ``omega_seed`` without ``omega_spread``,
    ``control_seed`` without ``controlled = "fraction:p"`` (unless the field they depend on
    is ``swept``); :meth:`check_settings` does the same for a run's settings.

    Examples
    --------
    >>> Perturbations().trivial, Perturbations(delay=0.5).describe()
    (True, {'delay': 0.5})
    >>> Perturbations(controlled="every:2").mask(6).astype(int).tolist()
    [1, 0, 1, 0, 1, 0]
    >>> Perturbations(dt=0.005)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: dt = 0.005 is not applicable; allowed: dt only with noise ...
    """

    omega_spread: float = 0.0
    omega_dist: str = "gaussian"
    omega_seed: int = 0
    omegas: Any = None
    noise: float = 0.0
    dt: float = 0.01
    delay: float = 0.0
    controlled: Any = "all"
    control_seed: int = 0
    swept: tuple[str, ...] = field(default=(), compare=False, repr=False)

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "omega_spread", _nonneg(self.omega_spread, "omega_spread"))
        if self.omega_dist not in OMEGA_DISTRIBUTIONS:
            raise ParameterError("omega_dist", self.omega_dist, " or ".join(OMEGA_DISTRIBUTIONS),
                                 "unknown")
        s(self, "omega_seed", _seed(self.omega_seed, "omega_seed"))
        if self.omegas is not None:
            if isinstance(self.omegas, str | Path):
                vals = load_offsets(self.omegas)
            else:
                try:
                    vals = np.asarray(self.omegas, dtype=float).ravel()
                except (TypeError, ValueError):
                    raise ParameterError("omegas", type(self.omegas).__name__,
                                         "finite offsets", "not numbers") from None
                if vals.size == 0 or not np.all(np.isfinite(vals)):
                    raise ParameterError("omegas", f"{vals.size} values",
                                         "one finite offset per node", "not finite")
            if self.omega_spread > 0:
                raise ParameterError("omegas", "given", "omegas or omega_spread, not both",
                                     "ambiguous")
            s(self, "omegas", tuple(float(x) for x in vals))
        s(self, "noise", _nonneg(self.noise, "noise"))
        s(self, "dt", _nonneg(self.dt, "dt", positive=True))
        s(self, "delay", _nonneg(self.delay, "delay"))
        s(self, "control_seed", _seed(self.control_seed, "control_seed"))
        s(self, "controlled", _check_controlled(self.controlled))
        swept = tuple(str(k) for k in (self.swept or ()))
        unknown = [k for k in swept if k not in PERTURBATION_NAMES]
        if unknown:
            raise ParameterError("swept", unknown[0], "fields among "
                                 + ", ".join(PERTURBATION_NAMES), "unknown")
        s(self, "swept", swept)
        self._refuse_unused()

    def _refuse_unused(self) -> None:
        """Refuse an option that differs from its default but acts on nothing."""
        default = Perturbations.__dataclass_fields__
        spread = self.omega_spread > 0 or "omega_spread" in self.swept
        unused = [
            ("dt", self.dt != default["dt"].default and self.noise == 0
             and "noise" not in self.swept,
             "dt only with noise > 0 (the fixed step of the SDE integrator)"),
            ("omega_dist", self.omega_dist != default["omega_dist"].default and not spread,
             "omega_dist only with omega_spread > 0 (the distribution of the drawn offsets)"),
            ("omega_seed", self.omega_seed != default["omega_seed"].default and not spread,
             "omega_seed only with omega_spread > 0 (the seed of the drawn offsets)"),
            ("control_seed", self.control_seed != default["control_seed"].default
             and not (isinstance(self.controlled, str)
                      and self.controlled.startswith("fraction:")),
             "control_seed only with controlled = fraction:p (the seed of the drawn nodes)"),
        ]
        for name, bad, allowed in unused:
            if bad:
                raise ParameterError(name, getattr(self, name), allowed, "not applicable")

    def check_settings(self, settings: Any) -> None:
        """Refuse run settings that these perturbations leave without effect (or cannot
        honour): a ``method`` other than the default with noise or delay, whose own
        integrators (SRA1 with the fixed step ``dt``; the method of steps) do not use it, and
        ``save_from > 0`` with noise or delay (their outputs are equispaced).  A ``swept``
        noise or delay is not held against the method (the points without it use it).

        Examples
        --------
        >>> import twistkit as tk
        >>> Perturbations(noise=0.1).check_settings(tk.RunSettings(t_end=10))
        >>> Perturbations(noise=0.1).check_settings(tk.RunSettings(t_end=10, method="Radau"))
        ... # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        twistkit.errors.ParameterError: method = 'Radau' is not applicable; ...
        """
        from twistkit.registry import default_method

        noise = self.noise > 0 and "noise" not in self.swept
        delay = self.delay > 0 and "delay" not in self.swept
        if (noise or delay) and settings.method != default_method():
            how = ("noise: it runs with SRA1 at the fixed step dt" if noise else
                   "delay: it runs with the method of steps, with rtol, atol and max_step")
            raise ParameterError("method", settings.method, f"the default method "
                                 f"({default_method()}) with {how}", "not applicable")
        if (self.noise > 0 or self.delay > 0) and settings.save_from > 0:
            raise ParameterError("save_from", settings.save_from,
                                 "save_from = 0 with noise or delay (equispaced outputs)")

    # ------------------------------------------------------------------ what is on
    @property
    def heterogeneous(self) -> bool:
        return self.omega_spread > 0 or self.omegas is not None

    @property
    def partial(self) -> bool:
        """The control set is not every node (as given; ``every:1`` counts as partial
        until the mask is drawn)."""
        return self.controlled != "all"

    @property
    def changes_model(self) -> bool:
        """Heterogeneity or partial control: the problem itself changes."""
        return self.heterogeneous or self.partial

    @property
    def trivial(self) -> bool:
        """Every option at its default: the paper's model and integrators."""
        return self == Perturbations()

    def offsets(self, n: int) -> np.ndarray | None:
        """``delta_omega`` of ``n`` nodes, or ``None`` when the frequencies are identical."""
        if self.omegas is not None:
            vals = np.array(self.omegas, dtype=float)
            if vals.size != n:
                raise ParameterError("omegas", f"{vals.size} values", f"one offset per node "
                                     f"({n})", "wrong length")
            return vals
        if self.omega_spread > 0:
            return frequency_offsets(n, self.omega_spread, self.omega_dist, self.omega_seed)
        return None

    def mask(self, n: int) -> np.ndarray:
        """The controlled nodes of ``n`` (:func:`control_mask`)."""
        spec = self.controlled
        if isinstance(spec, tuple):
            spec = np.array(spec, dtype=bool)
        return control_mask(spec, n, self.control_seed)

    def replace(self, **changes: Any) -> Perturbations:
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """All fields but ``swept`` (``omegas`` as a list; a boolean mask as a list)."""
        d = asdict(self)
        del d["swept"]
        for k in ("omegas", "controlled"):
            if isinstance(d[k], tuple):
                d[k] = list(d[k])
        return d

    def describe(self) -> dict[str, Any]:
        """The fields that differ from the defaults (JSON; stored in provenance)."""
        base = Perturbations().to_dict()
        return {k: v for k, v in self.to_dict().items() if v != base[k]}

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> Perturbations:
        """The perturbations of a stored configuration (:meth:`to_dict`), which may be a
        sweep's template: every field of :data:`PERTURBATION_NAMES` counts as ``swept``."""
        return cls(**(d or {}), swept=PERTURBATION_NAMES)


class PerturbedProblem:
    """A problem with frequency offsets and feedback on a node subset.

    ``dv/dt = f_0(v) + delta_omega - P (b1 v + b3 v^3)`` with ``f_0`` the base problem's
    right-hand side without feedback (``b1 = b3 = 0``: same graph, backend and target
    orbit ``Omega_D``) and ``P = diag(mask)``.  With every node controlled and no offsets it
    is the base problem (tested).  It has no compiled kernel (``kernel_spec()`` is ``None``);
    :func:`twistkit.experiments.perturbed.integrate_perturbed` evaluates ``f_0`` with the
    base problem's compiled kernel.

    Parameters
    ----------
    base : Problem
        The unperturbed model (KM or CL).
    delta_omega : array, optional
        Frequency offsets, one per unknown.
    mask : bool array, optional
        Controlled unknowns (default: all).

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> base = tk.KuramotoProblem(tk.Params(n=8, kappa=0.25, b1=0.5))
    >>> prob = PerturbedProblem(base, mask=np.arange(8) % 2 == 0)
    >>> (prob.rhs(0.0, np.ones(8)).round(12) + 0.0).tolist()[:2]
    [-0.5, 0.0]
    """

    def __init__(self, base: Any, delta_omega: np.ndarray | None = None,
                 mask: np.ndarray | None = None):
        self.base = base
        self.params: Params = base.params
        self.n = int(base.n)
        self.backend = base.backend
        self.node_offset = base.node_offset
        self.space = base.space
        self.continuous_parameters = base.continuous_parameters
        self.Omega_D = base.Omega_D
        self.target_residual = base.target_residual
        self.theta = base.theta
        p = self.params
        self.coupling = base.with_params(p.replace(b1=0.0, b3=0.0))
        self.delta_omega = (np.zeros(self.n) if delta_omega is None
                            else np.asarray(delta_omega, dtype=float).copy())
        self.mask = np.ones(self.n, bool) if mask is None else np.asarray(mask, bool).copy()
        if self.delta_omega.shape != (self.n,) or self.mask.shape != (self.n,):
            raise ParameterError("omegas" if self.delta_omega.shape != (self.n,) else "controlled",
                                 "wrong length", f"one value per node ({self.n})")
        #: Per-node gains ``b1 P``, ``b3 P``.
        self.gain1 = p.b1 * self.mask.astype(float)
        self.gain3 = p.b3 * self.mask.astype(float)
        self.symmetry = Symmetry("none", reflection=False, period=self.n,
                                 offset=self.node_offset)

    @property
    def x(self) -> np.ndarray:
        """Positions of the unknowns on the circle (mod 1; the base problem's)."""
        return self.base.x

    def rhs(self, t: float, v: np.ndarray) -> np.ndarray:
        """``f_0(v) + delta_omega - b1 P v - b3 P v^3`` (NumPy; ``(..., n)`` stacks)."""
        v = np.asarray(v, dtype=float)
        return (self.coupling.rhs(t, v) + self.delta_omega - self.gain1 * v
                - self.gain3 * v * v * v)

    def jvp(self, v: np.ndarray, dv: np.ndarray) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        return self.coupling.jvp(v, dv) - (self.gain1 + 3 * self.gain3 * v * v) * dv

    def jacobian(self, v: np.ndarray | None = None, rows: int | None = None) -> np.ndarray:
        """Dense Jacobian at ``v``; ``rows`` (default all): only the first ``rows`` rows."""
        v = np.zeros(self.n) if v is None else np.asarray(v, dtype=float)
        jac = self.coupling.jacobian(v, rows=rows)
        k = jac.shape[0]
        jac[np.arange(k), np.arange(k)] -= (self.gain1 + 3 * self.gain3 * v * v)[:k]
        return jac

    def jacobian_operator(self, v: np.ndarray | None = None) -> LinearOperator:
        return jacobian_operator(self, v)

    def kernel_spec(self) -> KernelSpec | None:
        return None

    def describe(self) -> dict[str, Any]:
        d = dict(self.base.describe())
        d["heterogeneous"] = bool(np.any(self.delta_omega != 0))
        d["n_controlled"] = int(self.mask.sum())
        d["symmetry"] = self.symmetry.kind
        return d

    def target(self, t: float | np.ndarray) -> np.ndarray:
        return self.base.target(t)

    def to_phase(self, t: np.ndarray | float, v: np.ndarray) -> np.ndarray:
        return self.base.to_phase(t, v)

    def from_phase(self, t: np.ndarray | float, u: np.ndarray) -> np.ndarray:
        return self.base.from_phase(t, u)

    def initial_deviation(self, seed: int) -> np.ndarray:
        return self.base.initial_deviation(seed)

    def coords(self) -> dict[str, Any]:
        return self.base.coords()

    def circulant_row(self) -> np.ndarray | None:
        return None

    def with_params(self, params: Params) -> PerturbedProblem:
        return PerturbedProblem(self.base.with_params(params), self.delta_omega, self.mask)

    # ---- solver door (twistkit.solve) -------------------------------------------------
    def feedback_split(self) -> FeedbackSplit:
        """The coupling ``f_0``, the gains ``b1 P``, ``b3 P`` and the offsets; ``whole`` is the
        base problem when every node is controlled."""
        return FeedbackSplit(self.coupling, self.gain1, self.gain3, self.delta_omega,
                             self.base if bool(self.mask.all()) else None)
    # ---- end of the solver door
