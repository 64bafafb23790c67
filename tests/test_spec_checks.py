"""The checks of the option objects that the CLI's flags build (graph, model, kernel, the
complete graph's kappa), the library's input errors, and the trajectory-file reader, each
at the library level: the CLI only maps the parameter named to its flag."""

from __future__ import annotations

import pytest

from twistkit.errors import InputError, ParameterError
from twistkit.graphs import GraphSpec, graph_spec
from twistkit.models.spec import ModelSpec
from twistkit.params import Params, RunSettings


def _names(call) -> str:
    with pytest.raises(ParameterError) as err:
        call()
    return err.value.name


@pytest.fixture
def adjacency_file(tmp_path):
    path = tmp_path / "ring.txt"
    path.write_text("".join(f"{k} {(k + 1) % 12}\n" for k in range(12)))
    return str(path)


def test_graph_spec_refuses_unknown_kinds_and_foreign_options(adjacency_file):
    assert _names(lambda: GraphSpec("torus")) == "graph"
    assert _names(lambda: GraphSpec("adjacency")) == "adjacency"
    assert _names(lambda: GraphSpec("ring", adjacency=adjacency_file)) == "graph"
    assert _names(lambda: GraphSpec("ring", sparsity=0.3)) == "sparsity"
    assert _names(lambda: GraphSpec("w-random", sparsity=0.3)) == "sparsity"
    assert _names(lambda: GraphSpec("sparse-random")) == "sparsity"
    assert _names(lambda: GraphSpec("sparse-random", sparsity=0.6)) == "sparsity"
    assert _names(lambda: GraphSpec("w-random", graph_seed=-1)) == "graph_seed"
    assert _names(lambda: GraphSpec("w-random", graph_seed="x")) == "graph_seed"
    assert GraphSpec("sparse-random", sparsity=0.3).sparsity == 0.3
    assert GraphSpec("adjacency", adjacency=adjacency_file).adjacency_sha256 is not None


def test_graph_spec_gives_plain_names_for_the_deterministic_graphs(adjacency_file):
    assert graph_spec("ring") == "ring" and graph_spec("complete") == "complete"
    assert graph_spec("w-random", graph_seed="3") == GraphSpec("w-random", graph_seed=3)
    assert graph_spec("adjacency", adjacency=adjacency_file).kind == "adjacency"
    assert _names(lambda: graph_spec("complete", sparsity=0.2)) == "sparsity"


def test_model_spec_refuses_what_the_model_cannot_use(adjacency_file):
    assert _names(lambda: ModelSpec("pde")) == "model"
    assert _names(lambda: ModelSpec("cl", graph="adjacency")) == "graph"
    assert _names(lambda: ModelSpec("cl", GraphSpec("adjacency",
                                                    adjacency=adjacency_file))) == "graph"
    assert ModelSpec("km", GraphSpec("adjacency", adjacency=adjacency_file)).is_network
    for model in ("km", "cl"):
        assert _names(lambda m=model: ModelSpec(m, "complete", kernel="exp:0.2")) == "graph"
        assert _names(lambda m=model: ModelSpec(m, GraphSpec("w-random"),
                                                kernel="exp:0.2")) == "graph"
    assert ModelSpec("cl", modes=32, kernel="exp:0.2").kernel is not None


@pytest.mark.parametrize("model", ["km", "cl"])
def test_the_complete_graph_has_kappa_one_half(model):
    spec = ModelSpec(model, "complete", modes=32)
    params = Params(n=32, q=1, kappa=0.4)
    assert _names(lambda: spec.check(params)) == "kappa"
    assert _names(lambda: spec.build(params)) == "kappa"
    spec.check(params.replace(kappa=0.5))
    assert spec.build(params.replace(kappa=0.5)).n == 32


def test_the_input_errors_share_one_base():
    from twistkit.experiments.cluster import ClusterError
    from twistkit.experiments.sweep import SweepStoreError
    from twistkit.viz.simulation import TrajectoryFileError

    for cls in (ParameterError, SweepStoreError, ClusterError, TrajectoryFileError):
        assert issubclass(cls, InputError), cls
    assert issubclass(SweepStoreError, ValueError) and issubclass(ClusterError, RuntimeError)


def test_the_cli_prints_a_library_input_error_and_exits_2(tmp_path, capsys):
    from twistkit.cli import main

    store = tmp_path / "store"
    store.mkdir()
    (store / "something").write_text("x")
    rc = main(["sweep", "--n", "20", "--t-end", "20", "--grid", "b1=0,0.1", "--out",
               str(store)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert "not a twistkit sweep store" in err


def test_trajectory_files_are_refused_with_one_line(tmp_path):
    import xarray as xr

    from twistkit.viz.simulation import (
        TrajectoryFileError,
        check_trajectory,
        open_trajectory_file,
    )

    store = tmp_path / "store"
    store.mkdir()
    (store / "sweep.json").write_text("{}")
    text = tmp_path / "text.nc"
    text.write_text("not netcdf")
    cases = {str(tmp_path / "none.nc"): "does not exist",
             str(tmp_path): "is a directory, not a trajectory file",
             str(store): "is a sweep store, not a trajectory file",
             str(text): "is not a twistkit NetCDF file"}
    for path, words in cases.items():
        with pytest.raises(TrajectoryFileError) as err:
            open_trajectory_file(path)
        assert str(err.value).startswith(f"file: {path!r} ") and words in str(err.value)
    with pytest.raises(TrajectoryFileError, match="cannot be plotted: no variable u"):
        check_trajectory(xr.Dataset(), "x.nc")


def test_the_cold_start_plan_reports_what_the_cli_prints():
    from twistkit.solve.kernels.coldstart import ColdStart

    cold = ColdStart(background_warmup_pid=12)
    assert cold.report() == {"reason": "the numba cache has no compiled integrator yet",
                             "used": {"method": "DOP853", "backend": "numpy"},
                             "background_warmup_pid": 12,
                             "switch_off": "TWISTKIT_COLD_START=compile"}
    assert "(pid 12, once, about 15 s)" in cold.note()
    assert "TWISTKIT_COLD_START=compile compiles now instead." in cold.note()
    settings, model = cold.apply(RunSettings(t_end=10), ModelSpec())
    assert (settings.method, model.backend, settings.t_end) == ("DOP853", "numpy", 10.0)
