"""The command line: simulate / plot, bad input, atomic output."""

import json
import subprocess

import pytest

from twistkit.cli import main

SMALL = ["--n", "60", "--q", "2", "--kappa", "0.4", "--b1", "0.3", "--b3", "0.5",
         "--t-end", "5", "--save-every", "1"]


def run_cli(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_simulate_json_has_required_keys(capsys):
    code, out, err = run_cli(["simulate", *SMALL, "--sigma", "pi/3", "--json"], capsys)
    assert code == 0, err
    obj = json.loads(out)
    for key in ("max_deviation", "r", "psi", "Omega_t", "t_end", "nfev", "wall_s"):
        assert key in obj
    assert obj["t_end"] == 5.0
    assert obj["params"]["sigma"] == pytest.approx(1.0471975511965976)


def test_simulate_writes_netcdf_and_plot_renders(tmp_path, capsys):
    out = tmp_path / "run.nc"
    code, text, err = run_cli(["simulate", *SMALL, "--out", str(out)], capsys)
    assert code == 0, err
    assert out.is_file() and "written" in text
    from twistkit.io import open_dataset

    ds = open_dataset(out)
    assert ds["u"].shape == (6, 60)
    assert json.loads(ds.attrs["settings"])["t_end"] == 5.0
    figs = tmp_path / "figs"
    code, text, err = run_cli(["plot", str(out), "--out", str(figs)], capsys)
    assert code == 0, err
    for name in ("time_history", "space_time", "final_state", "deviation"):
        png = figs / f"{name}.png"
        assert png.is_file() and png.stat().st_size > 5000
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cl_model_from_cli(capsys):
    code, out, err = run_cli(["simulate", "--model", "cl", "--modes", "32", "--q", "1",
                              "--b1", "0.3", "--t-end", "3", "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["model"] == "cl"


def test_integer_flags_take_exponent_notation(capsys):
    args = [a if a != "60" else "6e1" for a in SMALL]
    code, out, err = run_cli(["simulate", *args, "--seed", "1e0", "--json"], capsys)
    assert code == 0, err
    rec = json.loads(out)
    assert rec["params"]["n"] == 60
    code, _, err = run_cli(["simulate", *SMALL, "--n", "6.25e1"], capsys)
    assert code == 2 and "--n" in err and "not an integer" in err


@pytest.mark.parametrize(
    "args, flag",
    [
        (["--kappa", "0.7"], "--kappa"),
        (["--kappa", "0"], "--kappa"),
        (["--kappa", "pi/"], "--kappa"),
        (["--sigma", "__import__('os')"], "--sigma"),
        (["--sigma", "inf"], "--sigma"),
        (["--n", "2"], "--n"),
        (["--n", "12.5"], "--n"),
        (["--q", "0"], "--q"),
        (["--q", "30"], "--q"),
        (["--b1", "-0.1"], "--b1"),
        (["--b3", "nan"], "--b3"),
        (["--omega", "1/0"], "--omega"),
        (["--t-end", "0"], "--t-end"),
        (["--t-end", "-1"], "--t-end"),
        (["--save-every", "100"], "--save-every"),
        (["--rtol", "0"], "--rtol"),
        (["--atol", "-1"], "--atol"),
        (["--seed", "-3"], "--seed"),
        (["--seed", "x"], "--seed"),
        (["--method", "Euler"], "--method"),
        (["--model", "pde"], "--model"),
        (["--graph", "torus"], "--graph"),
        (["--graph", "complete", "--kappa", "0.4"], "--kappa"),
        (["--modes", "4", "--model", "cl"], "--modes"),
        (["--target", "moon"], "--target"),
    ],
)
def test_bad_input_one_line_exit_2_no_file(args, flag, tmp_path, capsys):
    out = tmp_path / "bad.nc"
    code, text, err = run_cli(["simulate", *SMALL, *args, "--out", str(out)], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert flag in lines[0] and "Traceback" not in err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_bad_out_suffix_and_unknown_flag(tmp_path, capsys):
    code, _, err = run_cli(["simulate", *SMALL, "--out", str(tmp_path / "x.txt")], capsys)
    assert code == 2 and "--out" in err
    with pytest.raises(SystemExit) as ex:
        main(["simulate", "--bogus", "1"])
    assert ex.value.code == 2


def test_failed_run_keeps_previous_file_and_exits_1(tmp_path, capsys):
    out = tmp_path / "run.nc"
    assert main(["simulate", *SMALL, "--out", str(out)]) == 0
    before = out.read_bytes()
    code, _, err = run_cli(["simulate", *SMALL, "--b3", "1e308", "--out", str(out)], capsys)
    assert code == 1
    assert "failed" in err and "b3=1e+308" in err and "Traceback" not in err
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]


def test_plot_rejects_missing_and_foreign_files(tmp_path, capsys):
    code, _, err = run_cli(["plot", str(tmp_path / "none.nc")], capsys)
    assert code == 2 and "does not exist" in err
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    code, _, err = run_cli(["plot", str(junk)], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1


def test_console_entry_point_subprocess(python, subprocess_env, tmp_path):
    bad = subprocess.run([python, "-m", "twistkit", "simulate", "--kappa", "0.9"],
                         capture_output=True, text=True, env=subprocess_env, timeout=120)
    assert bad.returncode == 2
    assert bad.stderr.strip() == (
        "twistkit simulate: error: --kappa: 0.9 is out of range; allowed: 0 < kappa <= 1/2"
    )
    ok = subprocess.run([python, "-m", "twistkit", "simulate", *SMALL, "--json"],
                        capture_output=True, text=True, env=subprocess_env, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert ok.stderr == ""  # no progress bar when not on a terminal
    json.loads(ok.stdout)


def test_help_loads_no_numerical_library():
    """``twistkit --help`` builds every subcommand's parser without importing NumPy, SciPy,
    numba or Dask (they load only when a command runs): the CLI's cold start."""
    import subprocess
    import sys

    code = ("import sys, twistkit.cli as c; c.build_parser(); "
            "print(sorted(m for m in ('numpy', 'scipy', 'numba', 'distributed', 'xarray') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out


def test_a_closed_pipe_ends_the_command_quietly(python, subprocess_env):
    """``twistkit table1 | head -1``: the reader goes away before the table is written; the
    command exits 0 with nothing on stderr (no traceback, no error line)."""
    proc = subprocess.Popen([python, "-m", "twistkit", "table1"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=subprocess_env)
    proc.stdout.close()  # before the table is written: the write meets a closed pipe
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert err == ""
    shell = subprocess.run(["bash", "-o", "pipefail", "-c",
                            f"'{python}' -m twistkit table1 | head -1"],
                           capture_output=True, text=True, env=subprocess_env, timeout=120)
    assert shell.returncode == 0, shell.stderr
    assert shell.stderr == "" and len(shell.stdout.splitlines()) == 1


# ------------------------------------------------------------------ interruption
def _interrupt_sweep(python, env, out, sig, group):
    """Start a sweep on worker processes, wait for its first point, send ``sig`` (to the
    whole process group, as a terminal's Ctrl-C does, or to the command only)."""
    import os
    import time

    args = ["sweep", "--n", "40", "--t-end", "200", "--grid", "b1=0.1:0.5:16", "--workers",
            "2", "--batch", "1", "--out", str(out)]
    proc = subprocess.Popen([python, "-m", "twistkit", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env={**env, "TWISTKIT_NO_PROGRESS": "1"})
    start = time.monotonic()
    while not list((out / "points").glob("p*.json")):
        assert proc.poll() is None and time.monotonic() - start < 240, proc.stderr.read()
        time.sleep(0.1)
    if group:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


@pytest.mark.parametrize("sig, group, status", [("SIGINT", True, 130), ("SIGTERM", False, 143),
                                                ("SIGTERM", True, 143)])
def test_interrupted_sweep_says_one_line_and_resumes(sig, group, status, tmp_path, python,
                                                     subprocess_env):
    """Ctrl-C (SIGINT to the process group: the workers get it too) or SIGTERM: exit status
    130 or 143, exactly ``twistkit sweep: interrupted`` on stderr (no worker traceback, no
    leaked-semaphore warning); the rerun reuses the finished points and gives the results of
    an uninterrupted sweep."""
    import signal

    import xarray as xr

    from twistkit.experiments.sweep import open_sweep

    out = tmp_path / "s"
    code, err = _interrupt_sweep(python, subprocess_env, out, getattr(signal, sig), group)
    assert code == status, err
    assert err.splitlines() == ["twistkit sweep: interrupted"], err
    done = len(list((out / "points").glob("p*.json")))
    assert 1 <= done
    again = subprocess.run([python, "-m", "twistkit", "sweep", "--n", "40", "--t-end", "200",
                            "--grid", "b1=0.1:0.5:16", "--threads", "--out", str(out),
                            "--json"], capture_output=True, text=True, timeout=600,
                           env={**subprocess_env, "TWISTKIT_NO_PROGRESS": "1"})
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["reused"] >= done
    ref = subprocess.run([python, "-m", "twistkit", "sweep", "--n", "40", "--t-end", "200",
                          "--grid", "b1=0.1:0.5:16", "--threads", "--out",
                          str(tmp_path / "ref")], capture_output=True, text=True, timeout=600,
                         env={**subprocess_env, "TWISTKIT_NO_PROGRESS": "1"})
    assert ref.returncode == 0, ref.stderr
    xr.testing.assert_equal(open_sweep(out).drop_vars("wall_s"),
                            open_sweep(tmp_path / "ref").drop_vars("wall_s"))


# ------------------------------------------------------------------ warnings
def test_a_failing_command_prints_only_its_error_line(tmp_path, capsys):
    """NumPy's warnings while a command fails (an empty kernel file) are not printed."""
    empty = tmp_path / "empty.txt"
    empty.write_text("")
    code, out, err = run_cli(["simulate", *SMALL, "--kernel-file", str(empty)], capsys)
    assert code == 2
    assert len(err.splitlines()) == 1 and "error: --kernel-file:" in err, err


def test_held_warnings_are_printed_once_when_the_command_succeeds(capsys):
    """A parameter-range RuntimeWarning is printed after a command that succeeds, once, as
    one ``twistkit: warning:`` line."""
    code, out, err = run_cli(["simulate", *SMALL, "--sigma", "1.6"], capsys)
    assert code == 0, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("twistkit: warning: sigma = 1.6"), err


def test_warnings_are_held_or_printed_by_origin(capsys):
    """Held until the command ends: RuntimeWarnings and other libraries' warnings; printed
    at once: the other warnings twistkit itself issues (a damaged store record)."""
    import io
    import warnings

    import numpy as np

    from twistkit.cli import _Warnings
    from twistkit.experiments.sweep import store

    shown = _Warnings()
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = shown.show
        with np.errstate(over="warn"):
            np.exp(np.array([1000.0]))
        np.loadtxt(io.StringIO(""))
        store._damaged(__import__("pathlib").Path("p0000001.json"), "not JSON")
    assert len(shown.held) == 2
    assert shown.held[0] == "twistkit: warning: overflow encountered in exp"
    assert "loadtxt: input contained no data" in shown.held[1]
    assert capsys.readouterr().err.startswith("twistkit: warning: p0000001.json: damaged")
    shown.release()
    assert len(capsys.readouterr().err.splitlines()) == 2 and shown.held == []
