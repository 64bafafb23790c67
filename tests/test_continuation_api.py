"""The objects of the continuation API: grouped options, the algorithm, the detectors, the
typed results with their Status, and the Problem protocol members continuation reads."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import json
import math
from pathlib import Path

import numpy as np
import pytest

import twistkit as tk
import twistkit.continuation as cont
from twistkit.continuation import (
    DEFAULT_DETECTORS,
    BifurcationDetector,
    Branch,
    Branches,
    ContinuationAlgorithm,
    ContinuationOptions,
    EventOptions,
    FoldDetector,
    NewtonOptions,
    PeriodDoublingDetector,
    PseudoArclength,
    RelativeEquilibriumProblem,
    Spectrum,
    StartPoint,
    StepControl,
    SwitchOptions,
    Trace,
    UserPointDetector,
    continuation,
    open_branches,
    pseudo_arclength,
)
from twistkit.continuation.branches import BranchesFileError, stored_status
from twistkit.models.base import Problem, Symmetry
from twistkit.models.graphon import GraphonContinuumProblem
from twistkit.models.perturbations import PerturbedProblem
from twistkit.solve.solution import Status

PALC = PseudoArclength()
SRC = Path(cont.__file__).parent


def _subcritical(modes=32):
    return tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=modes, backend="numpy")


def _pitchfork(modes=32):
    return tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=modes, backend="numpy")


# ---------------------------------------------------------------- options
def test_step_control_derives_its_bounds_from_ds():
    assert (StepControl().ds_min, StepControl().ds_max) == (1e-5, 0.05)
    big = StepControl(ds=0.2)
    assert (big.ds_min, big.ds_max) == (1e-5, 0.2)
    tiny = StepControl(ds=1e-6)
    assert (tiny.ds_min, tiny.ds_max) == (1e-6, 0.05)
    assert StepControl(ds=0.02, ds_min=1e-3, ds_max=0.1).ds_max == 0.1


@pytest.mark.parametrize("build,name", [
    (lambda: StepControl(ds=float("nan")), "ds"),
    (lambda: StepControl(ds="x"), "ds"),
    (lambda: StepControl(ds=0.01, ds_min=0.02), "ds_min"),
    (lambda: StepControl(ds=0.01, ds_min=0.0), "ds_min"),
    (lambda: StepControl(ds=0.1, ds_max=0.05), "ds_max"),
    (lambda: StepControl(max_steps=True), "max_steps"),
    (lambda: StepControl(max_steps=2.5), "max_steps"),
    (lambda: NewtonOptions(tol=0.0), "tol"),
    (lambda: NewtonOptions(tol=1.0), "tol"),
    (lambda: NewtonOptions(maxiter=1), "maxiter"),
    (lambda: NewtonOptions(maxiter=True), "maxiter"),
    (lambda: EventOptions(locate_tol=0.0), "locate_tol"),
    (lambda: EventOptions(at=(float("inf"),)), "at"),
    (lambda: SwitchOptions(amplitude0=0.0), "amplitude0"),
    (lambda: SwitchOptions(lattice="edge"), "lattice"),
    (lambda: ContinuationOptions(r_max=0.01), "amplitude0"),
    (lambda: ContinuationOptions(r_max=-1.0), "r_max"),
    (lambda: ContinuationOptions(blas_threads=0), "blas_threads"),
    (lambda: ContinuationOptions(step={"ds": 0.1}), "step"),
    (lambda: ContinuationOptions(param="kappa", start=0.3, stop=0.6), "stop"),
    (lambda: ContinuationOptions(param="sigma", start=0.0, stop=2.0), "stop"),
    (lambda: ContinuationOptions(start=0.6, stop=0.3, events=EventOptions(
        detectors=(UserPointDetector((0.9,)),))), "at"),
    (lambda: PseudoArclength(growth=0.5), "growth"),
    (lambda: PseudoArclength(fast_iters=-1), "fast_iters"),
    (lambda: PseudoArclength(land_min=0.0), "land_min"),
    (lambda: BifurcationDetector(kinds=("fold",)), "kinds"),
    (lambda: UserPointDetector((float("nan"),)), "values"),
])
def test_each_option_object_validates_its_fields(build, name):
    with pytest.raises(tk.ParameterError) as err:
        build()
    assert err.value.name == name and "\n" not in str(err.value)


def test_option_groups_are_frozen_small_and_sorted():
    opts = ContinuationOptions(events=EventOptions(at=(0.5, 0.4)))
    assert opts.events.at == (0.4, 0.5)
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.step.ds = 0.1  # type: ignore[misc]
    for cls in (ContinuationOptions, StepControl, NewtonOptions, EventOptions, SwitchOptions):
        assert len(dataclasses.fields(cls)) <= 10, cls
    # user values: at and the user-point detectors, once each
    ev = EventOptions(at=(0.4,), detectors=(*DEFAULT_DETECTORS, UserPointDetector((0.5, 0.4))))
    assert ev.user_values == (0.4, 0.5)


def test_public_callables_take_at_most_eight_parameters():
    """Functions and methods (and the constructors that are not a dataclass's fields)."""
    too_many = []
    for name in cont.__all__:
        obj = getattr(cont, name)
        members = [obj] if inspect.isfunction(obj) else [
            m for k, m in vars(obj).items() if inspect.isfunction(m) and not k.startswith("_")
        ] if inspect.isclass(obj) else []
        if inspect.isclass(obj) and not dataclasses.is_dataclass(obj):
            members.append(obj.__init__)
        for f in members:
            if len(inspect.signature(f).parameters) > 8:
                too_many.append(f"{name}.{f.__name__}")
    assert too_many == []


def test_continuation_probes_no_problem():
    """No getattr / hasattr / inspect anywhere in the package: what it needs of a problem is
    a member of the typed protocol."""
    offenders = []
    for path in sorted(SRC.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                    node.func.id in ("getattr", "hasattr"):
                offenders.append(f"{path.name}:{node.lineno}")
            if isinstance(node, ast.Import | ast.ImportFrom):
                names = [a.name for a in node.names] + [getattr(node, "module", None) or ""]
                if "inspect" in names:
                    offenders.append(f"{path.name}:{node.lineno}")
    assert offenders == []


# ---------------------------------------------------------------- algorithm
class _Circle:
    """x^2 + p^2 = 1."""

    n, weights = 1, np.ones(2)

    def __init__(self, tol_floor=0.0):
        self.tol_floor = tol_floor

    def residual(self, x, p):
        return np.array([x[0] ** 2 + p ** 2 - 1 + self.tol_floor])

    def jacobian(self, x, p, rows=None):
        return np.array([[2 * x[0]]]), np.array([2 * p])

    def fold_period(self, y):
        return None


class _Never:
    def check(self, x, p):
        return None


def test_pseudo_arclength_passes_the_fold_of_a_circle():
    start = StartPoint(np.array([1.0]), 0.0, np.array([0.0, 1.0]))
    res = PALC.trace(_Circle(), start, StepControl(ds=0.1, max_steps=30), NewtonOptions(),
                     _Never())
    assert isinstance(res, Trace) and res.status is Status.SUCCESS
    assert res.message == "max_steps (30) reached"
    assert max(pt.p for pt in res.points) > 0.99
    for pt in res.points:  # every point on the circle
        assert abs(pt.x[0] ** 2 + pt.p ** 2 - 1) < 1e-9
    # the function is the default algorithm
    again = pseudo_arclength(_Circle(), start, StepControl(ds=0.1, max_steps=30),
                             NewtonOptions(), _Never())
    assert [pt.p for pt in again.points] == [pt.p for pt in res.points]


def test_a_newton_failure_ends_the_trace_with_solver_failed():
    start = StartPoint(np.array([1.0]), 0.0, np.array([0.0, 1.0]))
    # x^2 + p^2 + 1 = 0 has no real solution near the start
    res = PALC.trace(_Circle(tol_floor=2.0), start,
                     StepControl(ds=0.1, ds_min=0.01, max_steps=5), NewtonOptions(), _Never())
    assert res.status is Status.SOLVER_FAILED and "did not converge" in res.message
    assert len(res.points) == 1


def test_continuation_runs_any_algorithm_object():
    class Counting(ContinuationAlgorithm):
        def __init__(self):
            self.calls = 0

        def trace(self, equations, start, step, newton, stop, targets=()):
            self.calls += 1
            return PALC.trace(equations, start, step, newton, stop, targets)

    alg = Counting()
    opts = ContinuationOptions(start=0.6, stop=0.45, events=EventOptions(at=(0.5,)))
    res = continuation(_pitchfork(), alg, opts)
    ref = continuation(_pitchfork(), PALC, opts)
    assert alg.calls == 1 and res.to_dict() == ref.to_dict()
    # a different step growth follows the same branch through other points
    slow = continuation(_pitchfork(), PseudoArclength(growth=1.0), opts)
    assert len(slow.branches[1]) != len(ref.branches[1])
    pts = {(p.branch, p.value): p.r for p in slow.points}
    for p in ref.points:
        assert abs(pts[(p.branch, p.value)] - p.r) < 1e-8


# ---------------------------------------------------------------- detectors
def test_without_the_fold_detector_no_fold_is_reported():
    base = ContinuationOptions(start=0.0, stop=0.6)
    with_fold = continuation(_subcritical(), PALC, base)
    assert [e.kind for e in with_fold.events] == ["pitchfork", "fold"]
    no_fold = dataclasses.replace(base, events=EventOptions(
        detectors=(PeriodDoublingDetector(), BifurcationDetector())))
    res = continuation(_subcritical(), PALC, no_fold)
    assert [e.kind for e in res.events] == ["pitchfork"]
    assert np.array_equal(res.branches[1].states, with_fold.branches[1].states)
    only_fold = dataclasses.replace(base, events=EventOptions(detectors=(FoldDetector(),)))
    assert continuation(_subcritical(), PALC, only_fold).events == with_fold.events


def test_a_user_point_detector_gives_the_points_of_at():
    at = ContinuationOptions(start=0.0, stop=0.6, events=EventOptions(at=(0.2,)))
    det = ContinuationOptions(start=0.0, stop=0.6, events=EventOptions(
        detectors=(*DEFAULT_DETECTORS, UserPointDetector((0.2,)))))
    a, d = (continuation(_subcritical(), PALC, o) for o in (at, det))
    assert [p.r for p in a.points] == [p.r for p in d.points]
    assert len([p for p in a.points if p.branch == 1]) == 2  # the subcritical branch twice
    assert a.to_dict() == d.to_dict()


def test_bifurcation_kinds_filter_the_reported_events():
    prob = tk.KuramotoProblem(tk.Params(n=120, q=2, kappa=0.4, b3=0.5), backend="numpy")
    base = ContinuationOptions(start=0.6, stop=0.36)
    every = continuation(prob, PALC, base)
    assert "branch-point" in [e.kind for e in every.events]
    hopf_only = dataclasses.replace(base, events=EventOptions(
        detectors=(FoldDetector(), BifurcationDetector(kinds=("hopf",)))))
    res = continuation(prob, PALC, hopf_only)
    assert [e.kind for e in res.events] == ["pitchfork"]


# ---------------------------------------------------------------- typed results
def test_results_are_typed_with_status(tmp_path):
    opts = ContinuationOptions(start=0.6, stop=0.45, events=EventOptions(at=(0.5,)))
    res = continuation(_pitchfork(), PALC, opts)
    assert isinstance(res, Branches) and all(isinstance(b, Branch) for b in res.branches)
    assert [b.status for b in res.branches] == [Status.SUCCESS, Status.SUCCESS]
    assert res.status is Status.SUCCESS
    res.branches[1].status = Status.SOLVER_FAILED
    assert res.status is Status.SOLVER_FAILED
    back = open_branches(res.save(tmp_path))
    assert [b.status for b in back.branches] == [Status.SUCCESS, Status.SOLVER_FAILED]
    assert back.to_dict() == res.to_dict()


def test_files_written_before_checksums_are_refused(tmp_path):
    """Files of the earlier format (no checksums; statuses stored as done / failed) cannot
    be trusted: refused with a message saying so, and how to get a sound file again."""
    b = Branch("twisted", None, np.array([0.6, 0.5]), np.zeros((2, 4)), np.zeros(2),
               np.array([True, True]), np.array([-0.1, -0.05]))
    ds = Branches("b1", "cl", [b, dataclasses.replace(b, kind="modulated")]).to_xarray()
    meta = json.loads(ds.attrs["branches_meta"])
    meta[0]["status"], meta[1]["status"] = "done", "failed"
    ds.attrs["branches_meta"] = json.dumps(meta)
    for k in ("checksums", "format"):
        del ds.attrs[k]
    tk.write_netcdf(ds, tmp_path / "branches.nc")
    with pytest.raises(BranchesFileError) as err:
        open_branches(tmp_path)
    assert "without checksums" in str(err.value) and "re-run" in str(err.value)
    assert err.value.name == "path" and "\n" not in str(err.value)
    assert stored_status("success") is Status.SUCCESS


def test_spectrum_is_a_value_not_state_on_the_problem():
    prob = _pitchfork()
    rep = RelativeEquilibriumProblem(prob, "b1", 2)
    x = cont.solve_at(rep, np.append(0.3 * np.sin(4 * np.pi * prob.x), 0.0), 0.5,
                      NewtonOptions())
    before = set(vars(rep))
    spec = rep.spectrum(x, 0.5)
    # the translation, broken on the coarse grid only by a small rate
    assert isinstance(spec, Spectrum) and spec.neutral_found and abs(spec.neutral) < 1e-3
    assert spec.max_re == float(spec.eigenvalues[0].real) < 0
    assert set(vars(rep)) == before
    assert not {"neutral_found", "aligned", "unaligned_max", "point_data"} & before


# ---------------------------------------------------------------- the Problem protocol
def _models():
    params = tk.Params(n=24, q=1, kappa=0.25, b1=0.3, b3=0.5)
    km = tk.KuramotoProblem(params, backend="numpy")
    return {
        "km": km,
        "cl": tk.ContinuumProblem(params, modes=24, backend="numpy"),
        "graphon": GraphonContinuumProblem(params, "1 - max(x, y)", modes=24,
                                           backend="numpy"),
        "perturbed": PerturbedProblem(km, delta_omega=0.01 * np.arange(24),
                                      mask=np.arange(24) % 2 == 0),
    }


@pytest.mark.parametrize("name", ["km", "cl", "graphon", "perturbed"])
def test_every_model_has_the_protocol_members_continuation_reads(name):
    prob = _models()[name]
    assert isinstance(prob, Problem)
    n = prob.n
    assert prob.x.shape == (n,) and prob.theta.shape == (n,)
    assert np.all((prob.x >= 0) & (prob.x <= 1))
    assert np.allclose(prob.theta, 2 * np.pi * prob.params.q * prob.x)
    v = 0.2 * np.sin(2 * np.pi * prob.x + 0.3)
    full = prob.jacobian(v)
    assert full.shape == (n, n)
    assert np.array_equal(prob.jacobian(v, rows=7), full[:7])
    assert np.array_equal(prob.jacobian(v, rows=None), full)
    assert isinstance(prob.continuous_parameters, tuple) and "b1" in prob.continuous_parameters
    assert isinstance(prob.symmetry, Symmetry)
    assert isinstance(prob.with_params(prob.params.replace(b1=0.4)), Problem)


def test_the_perturbed_jacobian_is_the_base_one_with_masked_gains():
    models = _models()
    km, pert = models["km"], models["perturbed"]
    v = 0.2 * np.sin(2 * np.pi * km.x)
    gain = km.params.b1 + 3 * km.params.b3 * v**2
    expected = km.jacobian(v) + np.diag(gain * (np.arange(24) % 2 == 1))
    assert np.allclose(pert.jacobian(v), expected, atol=1e-14)


def test_a_model_without_circulant_coupling_is_refused():
    prob = _models()["graphon"]
    with pytest.raises(tk.ParameterError):
        continuation(prob, PALC, ContinuationOptions(start=0.6, stop=0.4))


# ---------------------------------------------------------------- CLI and the API
def test_cli_large_ds_widens_ds_max_and_errors_name_the_flags(capsys):
    from twistkit.cli import main

    rc = main(["continue", "--model", "cl", "--modes", "16", "--q", "1", "--kappa", "0.4",
               "--b1", "0.3", "--to", "0.0", "--ds", "0.1", "--max-steps", "3", "--json"])
    assert rc == 0
    assert json.loads(capsys.readouterr().out)["parameter"] == "b1"
    rc = main(["continue", "--model", "cl", "--modes", "16", "--param", "sigma",
               "--sigma", "0.1", "--to", "2"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and "--to" in err and "pi/2" in err


def test_continuation_model_uses_numpy():
    spec = cont.continuation_model(tk.ModelSpec("km", backend=None))
    assert spec.backend == "numpy" and spec.build(tk.Params(n=20)).backend == "numpy"
    assert math.isclose(cont.parameter_value(tk.Params(b1=0.25), "b1"), 0.25)
    with pytest.raises(tk.ParameterError) as err:
        cont.parameter_value(tk.Params(), "omega")
    assert err.value.name == "param"
