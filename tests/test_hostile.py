"""The hostile command-line table (tests/hostile.py): every subcommand, every class of
defect that docs/reliability.md lists."""

from __future__ import annotations

import subprocess
import sys

import pytest

from hostile import FORGED_SWEEP, RELIABILITY_CASES, SRC, HostileCase, report, run_cases

C = HostileCase
SMALL = ("--n", "50", "--t-end", "5")
CONT = ("--n", "50", "--q", "1", "--b1", "0.3", "--to", "0.1")

CASES = [
    # ---- design and map: bad values, huge sizes and grids
    C("design bad margin", ("design", "--q", "2", "--margin", "-1"), contains="--margin"),
    C("design huge n", ("design", "--n", "1e9", "--q", "2", "--margin", "0.1"),
      contains="--n"),
    C("map reversed axis", ("map", "--x", "b1=0.5:0.1", "--y", "b3=0:1"), contains="--x"),
    C("map huge resolution", ("map", "--x", "b1=0.1:0.5", "--y", "b3=0:1", "--resolution",
                              "1e9"), contains="--resolution"),
    C("map huge n", ("map", "--n", "1e9", "--x", "b1=0.1:0.5", "--y", "b3=0:1"),
      contains="available"),
    # ---- simulate: bad values, huge sizes, unwritable paths, foreign files, runaways
    C("simulate bad n", ("simulate", "--n", "abc"), contains="--n"),
    C("simulate huge input echoed", ("simulate", "--kappa", "{huge}"), contains="chars"),
    C("simulate huge n", ("simulate", "--n", "1000000000000"), contains="available"),
    C("simulate huge modes", ("simulate", "--model", "cl", "--modes", "1000000000000"),
      contains="available"),
    C("simulate out in /proc", ("simulate", *SMALL, "--out", "/proc/x.nc"),
      contains="--out"),
    C("simulate out is a dir", ("simulate", *SMALL, "--out", "{tmp}"), contains="--out"),
    C("simulate out below a file", ("simulate", *SMALL, "--out", "/etc/hostname/x.nc"),
      contains="not a directory"),
    C("simulate stiff", ("simulate", "--n", "200", "--t-end", "10", "--b1", "1e12",
                         "--b3", "0.5"), rc=1, contains="stiff"),
    C("simulate stiff scipy", ("simulate", "--method", "RK45", "--n", "100", "--t-end", "10",
                               "--b1", "1e12", "--b3", "0.5"), rc=1, contains="Radau"),
    C("simulate endless", ("simulate", "--n", "50", "--t-end", "1e15", "--save-every",
                           "1e14"), rc=1, contains="stopped"),
    C("simulate step limit", ("simulate", *SMALL, "--max-steps", "3"), rc=1,
      contains="max_steps"),
    C("simulate omega overflow", ("simulate", *SMALL, "--omega", "1e308"),
      contains="--omega"),
    C("simulate complex adjacency", ("simulate", "--adjacency", "{tmp}/complex.npz",
                                     "--n", "3", "--kappa", "1/3"), contains="complex"),
    C("simulate complex mtx", ("simulate", "--adjacency", "{tmp}/complex.mtx", "--n", "3",
                               "--kappa", "1/3"), contains="complex"),
    C("simulate huge adjacency header", ("simulate", "--adjacency", "{tmp}/huge.npz",
                                         "--n", "50"), contains="1000000000"),
    C("simulate huge mtx header", ("simulate", "--adjacency", "{tmp}/huge.mtx", "--n", "50"),
      contains="1000000000"),
    C("simulate adjacency index", ("simulate", "--adjacency", "{tmp}/badindex.npz",
                                   "--n", "50"), contains="indices"),
    C("simulate graph seed", ("simulate", *SMALL, "--graph", "w-random", "--graph-seed",
                              "abc"), contains="--graph-seed"),
    C("simulate kernel file", ("simulate", *SMALL, "--kernel-file", "{tmp}/kernel.txt"),
      contains="--kernel-file"),
    # ---- plot: foreign files, sweep directories, unwritable folders
    C("plot foreign nc", ("plot", "{tmp}/foreign.nc", "--out", "{tmp}/figs"),
      contains="attribute"),
    C("plot 1-d u", ("plot", "{tmp}/u1d.nc", "--out", "{tmp}/figs"), contains="dimensions"),
    C("plot empty u", ("plot", "{tmp}/empty.nc", "--out", "{tmp}/figs"), contains="empty"),
    C("plot all-NaN u", ("plot", "{tmp}/nan.nc", "--out", "{tmp}/figs"), contains="finite"),
    C("plot text file", ("plot", "{tmp}/text.nc", "--out", "{tmp}/figs"),
      contains="not a twistkit NetCDF"),
    C("plot store without a format", ("plot", "{tmp}/store"), contains="names no format"),
    C("plot missing", ("plot", "{tmp}/nothing.nc"), contains="does not exist"),
    C("plot out is a file", ("plot", "{tmp}/foreign.nc", "--out", "/etc/hostname"),
      contains="--out"),
    # ---- theory and table1
    C("theory tiny kappa", ("theory", "--kappa", "1e-9"), contains="--kappa"),
    C("theory huge q", ("theory", "--q", "10000"), contains="--q"),
    C("theory huge n", ("theory", "--n", "1000000000000"), contains="available"),
    C("theory bad q", ("theory", "--q", "abc"), contains="--q"),
    C("table1 bad precision", ("table1", "--precision", "abc")),
    C("warmup unknown option", ("warmup", "--threads", "3")),
    # ---- sweep and bifurcation: stores, schedulers, grids
    C("sweep scheduler file", ("sweep", "--grid", "b1=0.1,0.2", "--t-end", "20",
                               "--scheduler", "/nonexistent.json", "--out", "{tmp}/s")),
    C("sweep seed overflow", ("sweep", "--grid", "seed=9223372036854775807,0",
                              "--out", "{tmp}/s"), contains="grid seed"),
    C("sweep max_step runaway", ("sweep", "--grid", "max_step=1e-7,1e-6", "--t-end", "200",
                                 "--out", "{tmp}/s"), contains="max_step"),
    C("sweep out below a file", ("sweep", "--grid", "b1=0.1", "--out", "/etc/hostname/s"),
      contains="--out"),
    C("sweep default chunk", ("sweep", "--grid", "b1=0.1", "--t-end", "5", "--out",
                              "{tmp}/s"), absent=("--chunk",)),
    C("sweep foreign store", ("sweep", "--grid", "b1=0.1", "--t-end", "20", "--out",
                              "{tmp}/store"), contains="different configuration"),
    C("sweep vary truncation", ("sweep", "--grid", "n=50.7,60", "--out", "{tmp}/s"),
      contains="integer"),
    C("bifurcation plot in /proc", ("bifurcation", "--b1", "0.1:0.2:2", "--out", "{tmp}/b",
                                    "--plot", "/proc/b.png"), contains="--plot"),
    C("bifurcation bad b1", ("bifurcation", "--b1", "abc", "--out", "{tmp}/b")),
    # ---- ensemble
    C("ensemble out is a dir", ("ensemble", *SMALL, "--out", "{tmp}"), contains="--out"),
    C("ensemble vary truncation", ("ensemble", *SMALL, "--vary", "n=50.7,60")),
    C("ensemble huge seeds", ("ensemble", *SMALL, "--seeds", "0:1000000000000:1000000000001"),
      contains="--seeds"),
    C("ensemble graph seed", ("ensemble", *SMALL, "--graph", "w-random", "--graph-seed",
                              "abc"), contains="--graph-seed"),
    # ---- basin
    C("basin bad samples", ("basin", "--samples", "abc")),
    C("basin out in /proc", ("basin", "--grid", "b1=0.1,0.2", "--out", "/proc/x"),
      contains="--out"),
    C("basin plot below a file", ("basin", "--plot", "/etc/hostname/x.png"),
      contains="--plot"),
    # ---- convergence, benchmark, reproduce
    C("convergence plot in /proc", ("convergence", "--plot", "/proc/x.png"),
      contains="--plot"),
    C("convergence bad seeds", ("convergence", "--seeds", "abc")),
    C("benchmark plot in /proc", ("benchmark", "--quick", "--plot", "/proc/x.png"),
      contains="--plot"),
    C("reproduce out in /proc", ("reproduce", "--out", "/proc/rep"), contains="--out"),
    C("reproduce bad workers", ("reproduce", "--workers", "0", "--out", "{tmp}/r")),
    C("ensemble a million threads", ("ensemble", "--seeds", "0:3:4", "--workers", "1e6"),
      contains="1 <= workers <= 256"),
    C("sweep a million workers", ("sweep", "--grid", "b1=0.1,0.2", "--workers", "1e6", "--out",
                                  "{tmp}/s"), contains="1 <= workers <= 256"),
    # ---- continue
    C("continue to equals start", ("continue", "--b1", "0.5", "--to", "0.5"), contains="--to"),
    C("continue ds zero", ("continue", "--to", "0.3", "--ds", "0"), contains="--ds"),
    C("continue kappa in the network", ("continue", "--param", "kappa", "--to", "0.3"),
      contains="--param"),
    C("continue at outside", ("continue", "--to", "0.3", "--at", "0.9"), contains="--at"),
    C("continue plot in /proc", ("continue", "--to", "0.3", "--plot", "/proc/x.png"),
      contains="--plot"),
    C("continue out below a file", ("continue", "--to", "0.3", "--out", "/etc/hostname/b"),
      contains="--out"),
    C("continue huge n", ("continue", "--to", "0.3", "--n", "1000000000000"),
      contains="available"),
    # ---- the robustness flags (simulate, theory, sweep, ensemble)
    C("simulate negative noise", ("simulate", *SMALL, "--noise", "-1"), contains="--noise"),
    C("simulate negative delay", ("simulate", *SMALL, "--delay", "-0.5"), contains="--delay"),
    C("simulate negative spread", ("simulate", *SMALL, "--omega-spread", "-1"),
      contains="--omega-spread"),
    C("simulate fraction outside", ("simulate", *SMALL, "--controlled", "fraction:1.5"),
      contains="--controlled"),
    C("simulate every zero", ("simulate", *SMALL, "--controlled", "every:0"),
      contains="--controlled"),
    C("simulate missing omegas", ("simulate", *SMALL, "--omegas", "{tmp}/nothing.npy"),
      contains="--omegas"),
    C("theory negative delay", ("theory", "--delay", "-1"), contains="--delay"),
    C("sweep negative noise axis", ("sweep", "--grid", "noise=-1,0.1", "--out", "{tmp}/s"),
      contains="noise"),
    C("ensemble bad control file", ("ensemble", *SMALL, "--controlled",
                                    "file:{tmp}/nothing.txt"), contains="--controlled"),
    # ---- input files: one reader (a regular file of bounded size, read once, hashed)
    C("omegas /dev/zero", ("simulate", *SMALL, "--omegas", "/dev/zero"),
      contains="--omegas: '/dev/zero' is not a regular file"),
    C("kernel file /dev/zero", ("simulate", *SMALL, "--kernel-file", "/dev/zero"),
      contains="--kernel-file: '/dev/zero' is not a regular file"),
    C("adjacency /dev/zero", ("simulate", *SMALL, "--adjacency", "/dev/zero"),
      contains="--adjacency: '/dev/zero' is not a regular file"),
    C("control file /dev/zero", ("sweep", *SMALL, "--controlled", "file:/dev/zero", "--grid",
                                 "b1=0.1", "--out", "{tmp}/s"), contains="--controlled"),
    C("kernel file: /dev/zero", ("theory", "--kernel", "file:/dev/zero"),
      contains="--kernel: '/dev/zero' is not a regular file"),
    C("omegas too large", ("simulate", *SMALL, "--omegas", "{big}"), contains="larger than"),
    C("kernel file too large", ("theory", "--kernel-file", "{big}"), contains="larger than"),
    C("control file too large", ("ensemble", *SMALL, "--controlled", "file:{big}"),
      contains="larger than"),
    C("adjacency a directory", ("simulate", "--n", "12", "--adjacency", "{tmp}/adjdir.npz"),
      contains="a directory"),
    C("omegas a directory", ("theory", "--omegas", "{tmp}"), contains="a directory"),
    # ---- stored records are reused only when they prove themselves (the run says so)
    C("sweep unsigned record", (*FORGED_SWEEP, "--out", "{tmp}/forged-unsigned"), rc=0,
      contains="no checksum", extra_lines_ok=True, stdout_ok=True, writes_ok=True),
    C("sweep forged r < 0", (*FORGED_SWEEP, "--out", "{tmp}/forged-negative"), rc=0,
      contains="outside", extra_lines_ok=True, stdout_ok=True, writes_ok=True),
    C("sweep record of another point", (*FORGED_SWEEP, "--out", "{tmp}/forged-elsewhere"),
      rc=0, contains="not the plan's", extra_lines_ok=True, stdout_ok=True, writes_ok=True),
    C("sweep altered final state", (*FORGED_SWEEP, "--save-final", "--out",
                                    "{tmp}/forged-final"), rc=0,
      contains="final state checksum mismatch", extra_lines_ok=True, stdout_ok=True,
      writes_ok=True),
    # ---- kernels checked where they are used (the nodes of a network)
    C("theory kernel negative at a node", ("theory", "--n", "10", "--kernel",
                                           "1 - 2*exp(-((x-0.3)*1e5)**2)"),
      contains="--kernel:", absent=("--weights",)),
    C("simulate kernel negative at a node", ("simulate", "--n", "10", "--t-end", "5",
                                             "--kernel", "1 - 2*exp(-((x-0.3)*1e5)**2)"),
      contains="--kernel:", absent=("--weights",)),
    C("continue kernel negative at a node", ("continue", "--n", "10", "--to", "0.3",
                                             "--kernel", "1 - 2*exp(-((x-0.3)*1e5)**2)"),
      contains="--kernel:", absent=("--weights",)),
    C("ensemble kernel negative at a node", ("ensemble", *SMALL, "--kernel",
                                             "1 - 2*exp(-((x-0.3)*1e5)**2)"),
      contains="node weights W(d/n) of n = 50", absent=("--weights",)),
    # ---- kernels and weights too strong: one line naming the option, never an overflow
    C("simulate kernel 1e308", ("simulate", *SMALL, "--kernel", "1e308"), contains="--kernel"),
    C("continue kernel 1e308", ("continue", "--to", "0.3", "--kernel", "1e308"),
      contains="--kernel"),
    C("ensemble kernel 1e308", ("ensemble", *SMALL, "--kernel", "1e308"), contains="--kernel"),
    C("convergence kernel 1e308", ("convergence", "--kernel", "1e308"), contains="--kernel"),
    C("theory kernel 1e308", ("theory", "--kernel", "1e308"), contains="--kernel"),
    C("simulate kernel 1e200", ("simulate", *SMALL, "--kernel", "1e200"),
      contains="--kernel", absent=("--omega",)),
    C("kernel file of 1e308", ("simulate", *SMALL, "--kernel-file", "{tmp}/k308.txt"),
      contains="--kernel-file"),
    C("kernel exp overflow", ("theory", "--kernel", "exp(700*x)"), contains="--kernel"),
    C("adjacency weights 1e308", ("simulate", "--n", "12", "--kappa", "1/12", "--t-end", "5",
                                  "--adjacency", "{tmp}/strong.npz"),
      contains="--adjacency", absent=("--omega",)),
    # ---- node-value files refused, not coerced (complex, 2-D, boolean)
    C("omegas complex", ("simulate", *SMALL, "--omegas", "{tmp}/complex.npy"),
      contains="complex"),
    C("omegas 2-d", ("simulate", *SMALL, "--omegas", "{tmp}/table.npy"), contains="(5, 10)"),
    C("omegas boolean", ("simulate", *SMALL, "--omegas", "{tmp}/mask.npy"),
      contains="boolean"),
    C("omegas complex text", ("ensemble", *SMALL, "--omegas", "{tmp}/cplx.txt"),
      contains="not numbers"),
    C("control file complex", ("simulate", *SMALL, "--controlled", "file:{tmp}/complex.npy"),
      contains="complex"),
    C("control file boolean", ("theory", "--n", "50", "--controlled", "file:{tmp}/mask.npy"),
      contains="boolean"),
    C("control file 2-d", ("sweep", *SMALL, "--controlled", "file:{tmp}/table.npy", "--grid",
                           "b1=0.1", "--out", "{tmp}/s"), contains="(5, 10)"),
    # ---- every grid point checked before the store is made (nothing written)
    C("sweep noise step", ("sweep", "--n", "50", "--grid", "noise=0,1e-4", "--dt", "0.03",
                           "--t-end", "20", "--out", "{tmp}/s"), contains="--dt"),
    C("sweep noise chunk", ("sweep", "--n", "50", "--grid", "noise=0,1e-4", "--chunk",
                            "5.005", "--t-end", "20", "--out", "{tmp}/s"), contains="--dt"),
    C("sweep noise save-every", ("sweep", "--n", "50", "--grid", "noise=0,1e-4", "--dt", "0.1",
                                 "--save-every", "0.25", "--t-end", "20", "--out", "{tmp}/s"),
      contains="--save-every"),
    C("sweep delay with noise", ("sweep", "--n", "50", "--noise", "1e-4", "--grid",
                                 "delay=0,0.5", "--t-end", "20", "--out", "{tmp}/s"),
      contains="--delay"),
    C("sweep huge spread", ("sweep", "--n", "50", "--grid", "omega_spread=0,1e300", "--t-end",
                            "20", "--out", "{tmp}/s"), contains="--omega-spread"),
    C("sweep phase range", ("sweep", "--n", "50", "--omega", "1e11", "--t-end", "20", "--grid",
                            "b1=0.1,0.2", "--out", "{tmp}/s"), contains="--omega"),
    C("sweep control set beyond n", ("sweep", "--controlled", "file:{tmp}/ctl.txt", "--t-end",
                                     "20", "--grid", "n=50,30", "--out", "{tmp}/s"),
      contains="--controlled"),
    C("sweep offsets beyond n", ("sweep", "--omegas", "{tmp}/offsets.txt", "--t-end", "20",
                                 "--grid", "n=50,60", "--out", "{tmp}/s"), contains="--omegas"),
    # ---- continuation: branches files, the twisted target, overlays, steps, --out, flags
    C("plot flipped branches", ("plot", "{tmp}/flipped.nc", "--out", "{tmp}/figs"),
      contains="damaged"),
    C("plot phantom branch", ("plot", "{tmp}/phantom.nc", "--out", "{tmp}/figs"),
      contains="damaged"),
    C("plot forged negative r", ("plot", "{tmp}/forged_r.nc", "--out", "{tmp}/figs"),
      contains="r is negative"),
    C("plot branches without checksums", ("plot", "{tmp}/old_branches.nc", "--out",
                                          "{tmp}/figs"), contains="re-run"),
    C("continue target drifts at zero gain", ("continue", *CONT, "--sigma", "0.5", "--b3",
                                              "0", "--to", "0", "--target", "continuum"),
      contains="--to"),
    C("continue target drifts, sigma", ("continue", *CONT, "--param", "sigma", "--to",
                                        "0.6", "--b1", "0", "--b3", "0", "--target",
                                        "continuum"), contains="--target"),
    C("continue overlay other q", ("continue", *CONT, "--plot", "{tmp}/d.png",
                                   "--overlay-sweep", "{tmp}/sweep_q2"), contains="at q = 2"),
    C("continue overlay other n", ("continue", *CONT, "--plot", "{tmp}/d.png",
                                   "--overlay-sweep", "{tmp}/sweep_n60"), contains="at n = 60"),
    C("continue overlay other axis", ("continue", *CONT, "--plot", "{tmp}/d.png",
                                      "--overlay-sweep", "{tmp}/sweep_b3"),
      contains="not along"),
    C("continue overlay basin store", ("continue", *CONT, "--plot", "{tmp}/d.png",
                                       "--overlay-sweep", "{tmp}/basin_store"),
      contains="basin store"),
    C("continue overlay broken store", ("continue", *CONT, "--plot", "{tmp}/d.png",
                                        "--overlay-sweep", "{tmp}/store"),
      contains="not a sweep store"),
    C("continue ds huge", ("continue", *CONT, "--ds", "1e300"), contains="--ds"),
    C("continue ds tiny", ("continue", *CONT, "--ds", "1e-300"), contains="--ds"),
    C("continue to huge", ("continue", *CONT, "--to", "1e300"), contains="--to"),
    C("continue max steps huge", ("continue", *CONT, "--max-steps", "1000000000000"),
      contains="--max-steps"),
    C("continue ds-max flag", ("continue", *CONT, "--ds-max", "1e300"),
      contains="unrecognized"),
    C("continue out is a .nc name", ("continue", *CONT, "--out", "X.nc"), contains="--out"),
    C("continue out is a file", ("continue", *CONT, "--out", "{tmp}/foreign.nc"),
      contains="--out"),
    C("continue r-max below the first point", ("continue", *CONT, "--r-max", "0.01"),
      contains="--r-max", absent=("amplitude0",)),
    C("continue no neighbours", ("continue", *CONT, "--kappa", "0.01"), contains="--kappa"),
    C("simulate no neighbours", ("simulate", *SMALL, "--kappa", "0.01"), contains="--kappa"),
    C("ensemble no neighbours", ("ensemble", *SMALL, "--kappa", "0.01", "--seeds", "0:1:2"),
      contains="--kappa"),
]


def _subcommands() -> set[str]:
    """The subcommands' names (a module ``continue_`` is the command ``continue``)."""
    from twistkit.cli import SUBCOMMANDS

    return {name.rstrip("_") for name in SUBCOMMANDS}


def test_table_covers_every_subcommand():
    covered = {c.args[0] for c in CASES}
    missing = _subcommands() - covered
    assert not missing, f"no hostile case for: {sorted(missing)}"


def test_hostile_cases(tmp_path):
    outcomes = run_cases(CASES, tmp_path, workers=2)
    problems = report(outcomes)
    assert not problems, "\n" + problems


def test_helper_catches_a_broken_promise(tmp_path):
    """The runner itself can fail: a case expecting the wrong status is reported."""
    wrong = HostileCase("expects success", ("theory", "--q", "abc"), rc=0)
    (out,) = run_cases([wrong], tmp_path, workers=1)
    assert out.problems and "exit status 2" in out.problems[0]


@pytest.mark.parametrize("flag", ["--help"])
def test_help_lists_subcommands(flag):
    text = subprocess.run([sys.executable, "-m", "twistkit", flag], capture_output=True,
                          text=True, env={"PYTHONPATH": str(SRC)}, check=True).stdout
    for name in _subcommands():
        assert name in text


def test_reliability_cases(tmp_path):
    """Full disks, interruptions, dense spectra, warnings and options without effect."""
    outcomes = run_cases(RELIABILITY_CASES, tmp_path, workers=2)
    problems = report(outcomes)
    assert not problems, "\n" + problems


def test_solver_cases(tmp_path):
    """Step limits, stability regions, tolerances and failed basins."""
    from hostile import SOLVER_CASES

    outcomes = run_cases(SOLVER_CASES, tmp_path, workers=2)
    problems = report(outcomes)
    assert not problems, "\n" + problems
