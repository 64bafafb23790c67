"""The faster routes of the reproduction give the numbers of the direct ones."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from _reproduce_smoke import smoke_report  # noqa: F401 (a fixture)
from twistkit import estimators as est
from twistkit.experiments.simulate import simulate
from twistkit.params import Params, RunSettings
from twistkit.reproduce import claims as claims_mod
from twistkit.reproduce.experiments import RunSpec
from twistkit.reproduce.pipeline import load_theory
from twistkit.reproduce.runner import RunCache, execute_into, local_writes


@pytest.mark.parametrize("q, offset", [(0, 1), (3, 1), (2, 0)])
def test_order_parameter_equals_the_complex_exponential_mean(q, offset):
    rng = np.random.default_rng(1)
    n = 257
    u = rng.uniform(-20, 20, size=(40, n))
    u[0] = 2 * np.pi * q * np.arange(offset, n + offset) / n  # the exact q-twisted state
    th = 2 * np.pi * q * np.arange(offset, n + offset) / n
    direct = np.abs(np.mean(np.exp(1j * (u - th)), axis=-1))
    fast = est.order_parameter(u, q, offset=offset)
    # both are sums of n unit vectors in double precision: they agree to a few ulp of 1
    np.testing.assert_allclose(fast, direct, rtol=0, atol=1e-14)
    assert fast[0] == pytest.approx(1.0, abs=1e-14)


def test_execute_into_stores_what_it_returns_and_the_direct_summary(tmp_path):
    spec = RunSpec(q=2, kappa=0.4, sigma=0.0, b1=0.55, b3=0.5, n=60, t_end=20.0,
                   save_every=1.0, seed=0, store="trajectory", frames=10)
    ds = execute_into(spec, str(tmp_path))
    back = RunCache(tmp_path).load(spec)
    xr.testing.assert_identical(back, ds)
    # the summary taken from the dataset is the one SimulationResult.summary() computes
    res = simulate(Params(n=60, q=2, kappa=0.4, b1=0.55, b3=0.5, target="continuum"),
                   RunSettings(t_end=20.0, save_every=1.0, seed=0), raise_on_failure=False)
    ours = json.loads(ds.attrs["summary"])
    direct = json.loads(json.dumps(res.summary()))
    for key in set(direct) - {"wall_s"}:
        assert ours[key] == direct[key], key
    assert set(ours) - set(direct) == {"shape_deviation"}


def test_local_writes_write_the_same_file_under_a_client(tmp_path):
    from twistkit.experiments.cluster import Execution, dask_client
    from twistkit.io import open_dataset, write_netcdf

    ds = xr.Dataset({"r": ("time", np.linspace(0, 1, 7)),
                     "f": ("frame", np.arange(3, dtype=np.float32))},
                    coords={"time": np.arange(7.0)}, attrs={"q": 2, "spec": "{}"})
    with dask_client(Execution(processes=False, workers=1)):
        write_netcdf(ds, tmp_path / "lock.nc")
        with local_writes():
            write_netcdf(ds, tmp_path / "local.nc")
    a, b = open_dataset(tmp_path / "lock.nc"), open_dataset(tmp_path / "local.nc")
    xr.testing.assert_identical(a, b)
    assert a["f"].dtype == np.float32


def test_theory_claims_on_a_worker_equal_the_direct_evaluation(smoke_report):  # noqa: F811
    """The pipeline evaluates the theory claims in a worker task: the report holds exactly
    what ``theory_claims`` gives here."""
    out, _ = smoke_report
    reported = {c["id"]: c for c in json.loads((out / "claims.json").read_text())}
    direct = [c.to_dict() for c in claims_mod.theory_claims(load_theory())]
    assert len(direct) >= 20
    for c in direct:
        c["group"] = "theory"
        c = json.loads(json.dumps(c))
        rep = dict(reported[c["id"]])
        assert rep.pop("note").startswith(c.pop("note")), c["id"]  # the report adds why
        assert rep == c, c["id"]


def test_scalar_box_multiplier_has_the_bits_of_the_array_route():
    from twistkit.graphs.coupling_kernels import box_multiplier

    rng = np.random.default_rng(3)
    kappas = np.r_[rng.uniform(1e-3, 0.5, 40), 0.4, 0.5]
    ms = np.r_[np.arange(-40, 41), rng.integers(-10**6, 10**6, 20)]
    for kappa in kappas:
        arr = box_multiplier(ms, float(kappa))  # the vectorised route
        one = np.array([box_multiplier(int(m), float(kappa)) for m in ms])
        assert np.array_equal(arr, one)  # bitwise
        assert box_multiplier(0, np.float64(kappa)) == 2 * kappa
        assert type(box_multiplier(np.int64(2), kappa)) is float
    # and the closed form S(m) = int_{-kappa}^{kappa} exp(2 pi i m s) ds, by quadrature
    s, w = np.polynomial.legendre.leggauss(64)
    for m in (0, 1, 3, 7):
        quad = 0.4 * np.sum(w * np.cos(2 * np.pi * m * 0.4 * s))
        assert box_multiplier(m, 0.4) == pytest.approx(quad, abs=1e-13)


def test_run_cache_npz_round_trip_is_exact(tmp_path):
    from twistkit.reproduce.runner import dataset_from_npz, dataset_to_npz

    rng = np.random.default_rng(5)
    ds = xr.Dataset(
        {"r": ("time", rng.normal(size=9), {"long_name": "amplitude"}),
         "u_frames": (("frame", "node"), rng.normal(size=(3, 4)).astype(np.float32)),
         "flag": ("node", np.array([1, 0, -1, 1], dtype=np.int8)),
         "kind": ("panel", np.array(["modulated", "none"]))},
        coords={"time": np.linspace(0, 8, 9), "node": np.arange(1, 5),
                "x": ("node", np.linspace(0.25, 1, 4)),
                "frame_time": ("frame", [0.0, 4.0, 8.0])},
        attrs={"q": 3, "b1": 0.1 + 0.2, "nan": float("nan"), "summary": '{"r": 1e-300}',
               "Omega_D": np.float64(-0.25), "status": "success"})
    back = dataset_from_npz(dataset_to_npz(ds, tmp_path / "a.npz"))
    assert list(back.data_vars) == list(ds.data_vars) and list(back.coords) == list(ds.coords)
    for name in ds.variables:
        assert back[name].dtype == ds[name].dtype and back[name].dims == ds[name].dims
        assert back[name].attrs == ds[name].attrs
        assert np.array_equal(back[name].values, ds[name].values)  # bitwise for floats
    attrs = dict(back.attrs)
    assert np.isnan(attrs.pop("nan")) and attrs == {k: v for k, v in ds.attrs.items()
                                                     if k != "nan"}
    (tmp_path / "bad.npz").write_bytes(b"not a cache file")
    with pytest.raises(Exception):  # noqa: B017 - the cache then recomputes the run
        dataset_from_npz(tmp_path / "bad.npz")


def test_simulation_result_computes_u_and_the_fit_once_and_read_only():
    import pickle

    res = simulate(Params(n=80, q=2, kappa=0.4, b1=0.5, b3=0.5),
                   RunSettings(t_end=10, save_every=1))
    u, fit = res.u, res.fit()
    assert res.u is u and res.fit() is fit
    assert not u.flags.writeable and not fit.r.flags.writeable
    # the same numbers as the direct formulas
    np.testing.assert_array_equal(u, res.problem.to_phase(res.t, res.v))
    direct = est.leading_term(res.problem.to_phase(res.t, res.v), 2, offset=res.offset)
    for name in ("Omega_t", "r", "psi", "c", "s"):
        np.testing.assert_array_equal(getattr(fit, name), getattr(direct, name))
    ds = res.dataset  # owns writable copies
    assert ds["u"].values.flags.writeable and ds["r"].values.flags.writeable
    ds["u"].values[0, 0] += 1.0
    assert res.u[0, 0] == u[0, 0] != ds["u"].values[0, 0]
    back = pickle.loads(pickle.dumps(res))  # the cache is not shipped
    assert back._memo == {} and np.array_equal(back.u, u)


def _same(value):
    """``value`` with a float NaN replaced by a marker that compares equal to itself."""
    if isinstance(value, float) and value != value:
        return "nan"
    return value


def test_figures_written_by_this_process_equal_those_the_workers_write(smoke_report, tmp_path):  # noqa: F811
    """With a scheduler of its own (workers that may not share this file system) the
    reproduction writes the figures itself as the tasks return them; the embedded cluster's
    workers write their own (``pipeline.render_into``).  Same PNG bytes, same data, same
    keys and claims either way."""
    from distributed import LocalCluster

    from twistkit.reproduce.pipeline import reproduce

    embedded, _ = smoke_report
    out = tmp_path / "external"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        info = reproduce(out, mode="smoke", scheduler=cluster.scheduler_address,
                         progress=False)
    assert info["agree"] >= 1 and info["evaluated"] >= info["agree"]
    pngs = sorted(p.name for p in (embedded / "figures").glob("*.png"))
    assert len(pngs) >= 10 and pngs == sorted(p.name for p in (out / "figures").glob("*.png"))
    for name in pngs:
        assert (out / "figures" / name).read_bytes() == (embedded / "figures" / name).read_bytes()
        key = "." + name.replace(".png", ".key")
        assert (out / "figures" / key).read_text() == (embedded / "figures" / key).read_text()
    skip = {"created", "command", "git_commit"}
    for nc in sorted((embedded / "data").glob("*.nc")):
        a, b = xr.open_dataset(nc).load(), xr.open_dataset(out / "data" / nc.name).load()
        assert a.attrs["figure"] == b.attrs["figure"]
        # NaN marks a value that does not exist (a degenerate point a case lacks): equal here
        assert {k: _same(v) for k, v in a.attrs.items() if k not in skip} == {
            k: _same(v) for k, v in b.attrs.items() if k not in skip}
        a.attrs, b.attrs = {}, {}
        xr.testing.assert_identical(a, b)
    assert (json.loads((out / "claims.json").read_text())
            == json.loads((embedded / "claims.json").read_text()))
