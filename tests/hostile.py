"""A reusable runner of hostile command-line cases (docs/reliability.md).

Each :class:`HostileCase` runs ``python -m twistkit ARGS`` in a subprocess, in a fresh
working folder holding the fixture files (:func:`make_fixtures`), under a per-case time
limit, and checks the promise of the CLI for bad input: the expected exit status (2 for
bad input, 1 for a run that fails with a clear status), exactly one line on stderr, no
traceback, nothing on stdout, and no file left behind (the folder is compared before and
after).  :func:`run_cases` runs a table of cases on a small thread pool.

``{tmp}`` in an argument is replaced by the case's folder, ``{huge}`` by a 5000-character
number and ``{big}`` by a sparse file just over the input-file bound
(:data:`twistkit.inputs.MAX_INPUT_BYTES`), made once next to the case folders.

A case that runs to completion on purpose (a sweep over a store holding forged records)
sets ``stdout_ok`` and ``writes_ok``; with ``extra_lines_ok`` its warnings may take several
lines, and ``contains`` is then looked for in all of them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SRC = Path(__file__).resolve().parents[1] / "src"


@dataclass(frozen=True)
class HostileCase:
    """One hostile invocation and what it must give.

    ``rc`` is the exit status expected (2: refused input; 1: a run failed with a clear
    status); ``contains`` must appear in the stderr line and ``absent`` must not;
    ``timeout`` is the per-case limit in seconds: it catches a command that runs away or
    hangs, not a slow one (the cases take seconds alone, but run beside other test
    processes that compile and integrate).  ``file_size_limit``: the command runs
    under ``RLIMIT_FSIZE`` of that many bytes (writes beyond fail with ``EFBIG``, as on a
    full disk); ``interrupt_after``: SIGINT is sent to its process group (a terminal's
    Ctrl-C) after that many seconds.
    """

    name: str
    args: tuple[str, ...]
    rc: int = 2
    contains: str = ""
    absent: tuple[str, ...] = ()
    timeout: float = 300.0
    extra_lines_ok: bool = False
    stdout_ok: bool = False
    writes_ok: bool = False
    file_size_limit: int | None = None
    interrupt_after: float | None = None

    def argv(self, tmp: Path) -> list[str]:
        huge = "1" * 5000
        big = str(big_file(tmp.parent))
        return [a.replace("{tmp}", str(tmp)).replace("{huge}", huge).replace("{big}", big)
                for a in self.args]


@dataclass
class Outcome:
    case: HostileCase
    rc: int | None
    stdout: str
    stderr: str
    problems: list[str] = field(default_factory=list)
    wall_s: float = 0.0


def big_file(root: Path) -> Path:
    """A sparse file of ``MAX_INPUT_BYTES + 1`` bytes in ``root`` (no disk is used)."""
    from twistkit.inputs import MAX_INPUT_BYTES

    path = root / "big-input.txt"
    if not path.exists():
        root.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as fh:
            fh.truncate(MAX_INPUT_BYTES + 1)
    return path


#: The sweep of the forged-store cases (``--out`` is added).
FORGED_SWEEP = ("sweep", "--n", "24", "--kappa", "0.3", "--b3", "0.5", "--t-end", "10",
                "--grid", "b1=0.3,0.5", "--threads", "--workers", "1")


def _forged_store(store: Path, fault: str) -> None:
    """A store of :data:`FORGED_SWEEP` whose first point's record is forged: ``unsigned``
    (no checksum; any values), ``negative`` (r < 0, a valid checksum), ``elsewhere`` (the
    record of another point, a valid checksum) or ``final`` (a final state whose bytes are
    not those its record names; the sweep then has ``--save-final``)."""
    from twistkit.cli import build_parser
    from twistkit.cli.common import model_spec_from_args, params_from_args, settings_from_args
    from twistkit.cli.sweep import steady_from_args
    from twistkit.experiments.sweep import parse_grid, plan_sweep
    from twistkit.experiments.sweep.store import open_store, point_npy, write_point

    argv = [*FORGED_SWEEP, "--out", str(store)] + (["--save-final"] if fault == "final" else [])
    args = build_parser().parse_args(argv)
    grid = dict(parse_grid(spec) for spec in args.grid)
    plan = plan_sweep(params_from_args(args), settings_from_args(args), grid,
                      model_spec_from_args(args), steady_from_args(args), args.save_final)
    open_store(store, plan)
    rec = {"r": 0.2, "psi": 0.1, "Omega_t": 0.0, "max_deviation": 0.5, "rms_deviation": 0.3,
           "oscillating": False, "rotation_rate": 0.0, "rotation_period": float("nan"),
           "converged": True, "t_reached": 10.0, "nfev": 100, "wall_s": 0.1,
           "status": "success", "message": "stationary", "index": 0, **plan.identity(0)}
    if fault == "unsigned":
        (store / "points" / "p0000000.json").write_text(json.dumps({**rec, "r": 0.999},
                                                                   allow_nan=True))
    elif fault == "negative":
        write_point(store, {**rec, "r": -3.0}, None)
    elif fault == "elsewhere":
        write_point(store, {**rec, **plan.identity(1), "index": 0}, None)
    else:
        write_point(store, rec, np.zeros(24))
        np.save(point_npy(store, 0), np.ones(24))  # same shape and dtype, other bytes


def make_fixtures(tmp: Path) -> None:
    """Foreign, damaged and hostile input files and stores used by the cases."""
    import scipy.io
    import scipy.sparse as sp
    import xarray as xr

    tmp.mkdir(parents=True, exist_ok=True)
    u = np.random.default_rng(0).random((4, 8))
    xr.Dataset({"u": (("time", "node"), u)}, coords={"time": np.arange(4.0)}).to_netcdf(
        tmp / "foreign.nc", engine="h5netcdf")
    xr.Dataset({"u": (("time",), u[:, 0])}).to_netcdf(tmp / "u1d.nc", engine="h5netcdf")
    xr.Dataset({"u": (("time", "node"), np.empty((0, 8)))}).to_netcdf(
        tmp / "empty.nc", engine="h5netcdf")
    xr.Dataset({"u": (("time", "node"), np.full((3, 8), np.nan))}).to_netcdf(
        tmp / "nan.nc", engine="h5netcdf")
    (tmp / "text.nc").write_text("not a netcdf file\n")
    c = sp.csr_matrix(np.array([[0, 1 + 2j, 1], [1 - 2j, 0, 1], [1, 1, 0]]))
    sp.save_npz(tmp / "complex.npz", c)
    scipy.io.mmwrite(tmp / "complex.mtx", c)
    np.savez(tmp / "huge.npz", format=b"csr", shape=np.array([10**9, 10**9]),
             data=np.ones(1), indices=np.zeros(1, np.int32), indptr=np.zeros(2, np.int32))
    (tmp / "huge.mtx").write_text("%%MatrixMarket matrix coordinate real general\n"
                                  "1000000000 1000000000 1\n1 2 1.0\n")
    m = sp.random(50, 50, density=0.2, format="csr", random_state=0)
    m.indices[0] = 70
    np.savez(tmp / "badindex.npz", format=b"csr", shape=np.array([50, 50]), data=m.data,
             indices=m.indices, indptr=m.indptr)
    store = tmp / "store"
    (store / "points").mkdir(parents=True)
    (store / "sweep.json").write_text('{"config_hash": "x", "config": {}}')
    (tmp / "kernel.txt").write_text("abc def\n")
    # node-value files that must be refused, not coerced
    np.save(tmp / "complex.npy", np.full(50, 0.01 + 0.02j))
    np.save(tmp / "table.npy", np.zeros((5, 10)))
    np.save(tmp / "mask.npy", np.ones(50, bool))
    (tmp / "cplx.txt").write_text(" ".join(["1+2j"] * 50) + "\n")
    (tmp / "ctl.txt").write_text("1 3 5 40\n")
    (tmp / "k308.txt").write_text("1e308\n1e308\n")
    (tmp / "offsets.txt").write_text(" ".join(["0.01"] * 50) + "\n")
    ring = np.zeros((12, 12))
    for k in range(12):
        ring[k, (k + 1) % 12] = ring[k, (k - 1) % 12] = 1e308
    sp.save_npz(tmp / "strong.npz", sp.csr_matrix(ring))
    (tmp / "adjdir.npz").mkdir()
    for fault in ("unsigned", "negative", "elsewhere", "final"):
        _forged_store(tmp / f"forged-{fault}", fault)
    _continuation_fixtures(tmp)


# ---- continuation: branches files (sound, damaged, forged, old) and overlay sweep stores
def _continuation_fixtures(tmp: Path) -> None:
    import json

    import twistkit as tk
    from twistkit.continuation import Branch, Branches
    from twistkit.continuation.branches import _checksums
    from twistkit.experiments.sweep import plan_sweep

    values = np.array([0.3, 0.2, 0.1])
    states = np.outer([0.0, 0.25, 0.5], np.sin(2 * np.pi * np.arange(8) / 8)) + 0.125
    tw = Branch("twisted", None, values, np.zeros((3, 8)), np.zeros(3), np.ones(3, bool),
                -values)
    mod = Branch("modulated", 1, values, states, np.array([0.0, 0.25, 0.5]),
                 np.zeros(3, bool), values)
    good = Branches("b1", "km", [tw, mod], params={"n": 8, "q": 1}).save(tmp / "branches")
    data = bytearray(good.read_bytes())
    at = data.find(np.float64(states[2, 2]).tobytes())
    data[at + 7] ^= 0x7F
    (tmp / "flipped.nc").write_bytes(bytes(data))

    def variant(name, edit, reseal=False):
        ds = tk.open_dataset(good)
        edit(ds)
        if reseal:
            ds.attrs["checksums"] = _checksums(ds)
        tk.write_netcdf(ds, tmp / name)

    def phantom(ds):
        meta = json.loads(ds.attrs["branches_meta"])
        ds.attrs["branches_meta"] = json.dumps(meta + meta[-1:])

    def old(ds):
        del ds.attrs["checksums"], ds.attrs["format"]

    variant("phantom.nc", phantom)
    variant("forged_r.nc", lambda ds: ds["r"].values.__setitem__(1, -0.25), reseal=True)
    variant("old_branches.nc", old)

    def store(name, grid, **params):
        base = tk.Params(**{"n": 50, "q": 1, "kappa": 0.4, "b3": 0.5, **params})
        plan = plan_sweep(base, tk.RunSettings(t_end=20), grid)
        (tmp / name / "points").mkdir(parents=True)
        (tmp / name / "sweep.json").write_text(
            json.dumps({"config_hash": plan.config_hash, "config": plan.config}))

    store("sweep_q2", {"b1": [0.1, 0.2]}, q=2)
    store("sweep_n60", {"b1": [0.1, 0.2]}, n=60)
    store("sweep_b3", {"b3": [0.1, 0.2]})
    (tmp / "basin_store").mkdir()
    (tmp / "basin_store" / "sweep.json").write_text(
        json.dumps({"config_hash": "x", "config": {"format": "twistkit-basin/1"}}))


def _listing(tmp: Path) -> set[str]:
    return {str(p.relative_to(tmp)) for p in tmp.rglob("*")}


def run_case(case: HostileCase, tmp: Path, fixtures: Path | None = None) -> Outcome:
    """Run one case in ``tmp`` (fixtures copied from ``fixtures`` or made there) and collect
    what broke its promise."""
    import shutil
    import time

    if fixtures is None:
        make_fixtures(tmp)
    else:
        shutil.copytree(fixtures, tmp)
    before = _listing(tmp)
    start = time.perf_counter()
    env = dict(os.environ, PYTHONPATH=str(SRC), TWISTKIT_NO_PROGRESS="1")
    try:
        proc = _invoke(case, tmp, env)
    except subprocess.TimeoutExpired as err:
        out = Outcome(case, None, str(err.stdout or ""), str(err.stderr or ""),
                      wall_s=time.perf_counter() - start)
        out.problems.append(f"no answer within {case.timeout:g} s")
        return out
    out = Outcome(case, proc.returncode, proc.stdout, proc.stderr,
                  wall_s=time.perf_counter() - start)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    search = "\n".join(lines) if case.extra_lines_ok else (lines[-1] if lines else "")
    if proc.returncode != case.rc:
        out.problems.append(f"exit status {proc.returncode}, expected {case.rc}")
    if "Traceback" in proc.stderr:
        out.problems.append("traceback on stderr")
    if len(lines) != 1 and not (case.extra_lines_ok and lines):
        out.problems.append(f"{len(lines)} stderr lines, expected 1")
    if proc.stdout.strip() and not case.stdout_ok:
        out.problems.append("output on stdout")
    last = lines[-1] if lines else ""
    if case.contains and case.contains not in search:
        out.problems.append(f"stderr lacks {case.contains!r}")
    for word in case.absent:
        if word in proc.stderr:
            out.problems.append(f"stderr names {word!r}")
    if len(last) > 600:
        out.problems.append(f"stderr line of {len(last)} characters")
    stray = _listing(tmp) - before
    stray = {s for s in stray if "__pycache__" not in s}
    if stray and not case.writes_ok:
        out.problems.append(f"stray files: {sorted(stray)[:5]}")
    return out


def compile_kernels() -> None:
    """Compile the serial numba kernels and the native library once, before any case runs.

    A case's time limit is for the command's own work: on a fresh checkout the first
    command that integrates compiles its kernels (tens of seconds, more while other test
    processes compile too), which no case should be charged for.  Later calls only load
    the cache (about a second).
    """
    env = dict(os.environ, PYTHONPATH=str(SRC), TWISTKIT_NO_PROGRESS="1")
    subprocess.run([sys.executable, "-m", "twistkit", "warmup", "--serial-only"],
                   capture_output=True, text=True, env=env, stdin=subprocess.DEVNULL,
                   timeout=1800, check=True)


def run_cases(cases: Iterable[HostileCase], root: Path, workers: int = 2) -> list[Outcome]:
    """Run ``cases`` on ``workers`` threads, each in its own folder under ``root``.

    The kernels are compiled first (:func:`compile_kernels`), so that the per-case time
    limits measure the commands, not the compiler.
    """
    cases = list(cases)
    compile_kernels()
    fixtures = root / "fixtures"
    make_fixtures(fixtures)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run_case, c, root / f"case{i:03d}", fixtures) for i, c in
                   enumerate(cases)]
        return [f.result() for f in futures]


def report(outcomes: list[Outcome]) -> str:
    """One line per case that broke its promise (empty if none)."""
    bad = [o for o in outcomes if o.problems]
    return "\n".join(
        f"{o.case.name}: {'; '.join(o.problems)} | rc={o.rc} | stderr: "
        f"{o.stderr.strip()[-300:]!r}" for o in bad
    )


# ---- disk full, interruption: how a case is started (file_size_limit, interrupt_after)
def _invoke(case: HostileCase, tmp: Path, env: dict[str, str]) -> subprocess.CompletedProcess:
    """Run ``case`` in ``tmp``: under its file size limit, interrupted after its delay."""
    import resource
    import signal
    import time

    def limit() -> None:
        if case.file_size_limit is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of a core dump
            resource.setrlimit(resource.RLIMIT_FSIZE, (case.file_size_limit,) * 2)

    argv = [sys.executable, "-m", "twistkit", *case.argv(tmp)]
    if case.interrupt_after is None:
        return subprocess.run(argv, cwd=tmp, capture_output=True, text=True,
                              timeout=case.timeout, env=env, stdin=subprocess.DEVNULL,
                              preexec_fn=limit)
    proc = subprocess.Popen(argv, cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, stdin=subprocess.DEVNULL, preexec_fn=limit,
                            start_new_session=True)
    time.sleep(case.interrupt_after)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=case.timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        raise subprocess.TimeoutExpired(argv, case.timeout, out, err) from None
    return subprocess.CompletedProcess(argv, proc.returncode, out, err)


#: Cases of docs/reliability.md section "Full disks, interruptions, dense spectra, warnings
#: and options without effect": each class with its neighbours.
RELIABILITY_CASES = [
    # ---- a write that fails (file size limit: EFBIG, as ENOSPC on a full disk)
    HostileCase("simulate file too large", ("simulate", "--n", "200", "--t-end", "40",
                                            "--out", "{tmp}/new/x.nc"), rc=1,
                contains="File too large: ", file_size_limit=4000),
    HostileCase("continue file too large", ("continue", "--to", "0.3", "--out", "{tmp}/br"),
                rc=1, contains="File too large: ", file_size_limit=4000),
    HostileCase("basin file too large", ("basin", "--samples", "8", "--n", "30", "--out",
                                         "{tmp}/b"), rc=1, contains="File too large: ",
                file_size_limit=4000),
    HostileCase("ensemble file too large", ("ensemble", "--n", "50", "--t-end", "20",
                                            "--seeds", "0:3:4", "--out", "{tmp}/e.nc"),
                rc=1, contains="File too large: ", file_size_limit=2000),
    # ---- Ctrl-C: exit 130, one line
    HostileCase("simulate interrupted", ("simulate", "--n", "20000", "--t-end", "1e5",
                                         "--save-every", "1e3"), rc=130,
                contains="simulate: interrupted", interrupt_after=6.0, timeout=90),
    HostileCase("ensemble interrupted", ("ensemble", "--n", "5000", "--t-end", "1e5",
                                         "--save-every", "1e3", "--seeds", "0:7:8"), rc=130,
                contains="ensemble: interrupted", interrupt_after=6.0, timeout=90),
    # ---- dense spectra out of proportion: refused up front, naming --n
    HostileCase("theory dense partial control", ("theory", "--n", "1e7", "--b1", "0.6",
                                                 "--controlled", "fraction:0.5"),
                contains="--n: ", timeout=40),
    HostileCase("theory dense every:3", ("theory", "--n", "1e7", "--b1", "0.6",
                                         "--controlled", "every:3"), contains="n <= ",
                timeout=40),
    HostileCase("theory huge block-circulant", ("theory", "--n", "1e10", "--b1", "0.6",
                                                "--controlled", "every:64"),
                contains="--n: ", timeout=40),
    # ---- warnings beside the error line; delays beyond the roots
    HostileCase("theory delay 1e300", ("theory", "--b1", "0.6", "--delay", "1e300"),
                contains="--delay: "),
    HostileCase("simulate empty kernel file", ("simulate", "--n", "50", "--t-end", "5",
                                               "--kernel-file", "/dev/null"),
                contains="--kernel-file"),
    HostileCase("simulate empty omegas", ("simulate", "--n", "50", "--t-end", "5",
                                          "--omegas", "/dev/null"), contains="--omegas"),
    # ---- options that act on nothing
    HostileCase("simulate dt without noise", ("simulate", "--n", "50", "--t-end", "5",
                                              "--dt", "0.005"), contains="--dt: "),
    HostileCase("simulate Radau with noise", ("simulate", "--n", "50", "--t-end", "5",
                                              "--noise", "1e-3", "--method", "Radau"),
                contains="--method: "),
    HostileCase("simulate RK45 with delay", ("simulate", "--n", "50", "--t-end", "5",
                                             "--delay", "0.5", "--method", "RK45"),
                contains="--method: "),
    HostileCase("simulate omega-dist without spread", ("simulate", "--n", "50", "--t-end",
                                                       "5", "--omega-dist", "lorentzian"),
                contains="--omega-dist: "),
    HostileCase("ensemble omega-seed without spread", ("ensemble", "--n", "50", "--t-end",
                                                       "5", "--omega-seed", "4"),
                contains="--omega-seed: "),
    HostileCase("sweep dt without noise", ("sweep", "--grid", "b1=0.1,0.2", "--t-end", "20",
                                           "--dt", "0.005", "--out", "{tmp}/s"),
                contains="--dt: "),
    HostileCase("theory control-seed without fraction", ("theory", "--n", "50", "--b1", "0.6",
                                                         "--control-seed", "3"),
                contains="--control-seed: "),
]

#: Step limits, stability regions, tolerances and failed basins (the solvers' own refusals).
SOLVER_CASES = [
    # ---- delays: the step limit holds, and too small a delay is refused up front
    HostileCase("simulate tiny delay", ("simulate", "--n", "50", "--t-end", "1e6",
                                        "--save-every", "1e5", "--b1", "0.6", "--b3", "0.5",
                                        "--delay", "1e-6", "--max-steps", "1000"),
                contains="--delay: ", timeout=40),
    HostileCase("ensemble tiny delay", ("ensemble", "--n", "50", "--t-end", "1e6",
                                        "--save-every", "1e5", "--b1", "0.6", "--delay",
                                        "1e-6", "--max-steps", "1000"),
                contains="--delay: ", timeout=40),
    HostileCase("sweep tiny delay", ("sweep", "--n", "50", "--t-end", "1e6", "--save-every",
                                     "1e5", "--delay", "1e-6", "--max-steps", "1000",
                                     "--grid", "b1=0.5,0.6", "--out", "{tmp}/s"),
                contains="--delay: ", timeout=40),
    HostileCase("simulate delay step limit", ("simulate", "--n", "50", "--t-end", "100",
                                              "--save-every", "10", "--b1", "0.6", "--b3",
                                              "0.5", "--delay", "0.5", "--max-steps", "250"),
                rc=1, contains="max_steps = 250", timeout=60),
    # ---- fixed steps (noise): more than max_steps refused up front, naming --dt
    HostileCase("simulate noise step limit", ("simulate", "--n", "50", "--t-end", "100",
                                              "--b1", "0.6", "--noise", "1e-3", "--dt",
                                              "0.01", "--max-steps", "1000"),
                contains="--dt: ", timeout=40),
    HostileCase("ensemble noise step limit", ("ensemble", "--n", "50", "--t-end", "100",
                                              "--b1", "0.6", "--noise", "1e-3", "--dt",
                                              "0.01", "--max-steps", "1000"),
                contains="--dt: ", timeout=40),
    HostileCase("sweep noise step limit", ("sweep", "--n", "50", "--t-end", "100", "--noise",
                                           "1e-3", "--dt", "0.01", "--max-steps", "1000",
                                           "--grid", "b1=0.5,0.6", "--out", "{tmp}/s"),
                contains="--dt: ", timeout=40),
    # ---- fixed steps outside the scheme's stability region: refused, never garbage
    HostileCase("simulate noise unstable dt", ("simulate", "--n", "50", "--t-end", "5",
                                               "--b1", "0.6", "--b3", "0.5", "--noise",
                                               "1e-12", "--dt", "2.5", "--save-every", "2.5",
                                               "--json"),
                contains="stability region", timeout=60),
    HostileCase("simulate noise strong feedback", ("simulate", "--n", "50", "--t-end", "10",
                                                   "--b1", "2.0", "--noise", "1e-6", "--dt",
                                                   "1", "--save-every", "1"),
                contains="stability region", timeout=60),
    HostileCase("ensemble noise unstable dt", ("ensemble", "--n", "50", "--t-end", "5",
                                               "--b1", "0.6", "--noise", "1e-12", "--dt",
                                               "2.5", "--save-every", "2.5", "--seeds", "0:1:2"),
                contains="stability region", timeout=60),
    # ---- tolerances below double precision: refused, naming --rtol
    HostileCase("basin rtol 1e-300", ("basin", "--n", "30", "--kappa", "1/30", "--samples",
                                      "5", "--rtol", "1e-300", "--atol", "1e-300"),
                contains="--rtol: "),
    HostileCase("simulate rtol 1e-15", ("simulate", "--n", "30", "--t-end", "5", "--rtol",
                                        "1e-15"), contains="--rtol: "),
    HostileCase("ensemble rtol 1e-20", ("ensemble", "--n", "30", "--t-end", "5", "--rtol",
                                        "1e-20"), contains="--rtol: "),
    # ---- basin output folders checked before any sample runs
    HostileCase("basin out non-empty dir", ("basin", "--samples", "3000", "--out",
                                            "{tmp}/store"), contains="non-empty directory",
                timeout=30),
    HostileCase("basin out another store", ("basin", "--samples", "3000", "--n", "200",
                                            "--out", "{tmp}/forged-final"),
                contains="non-empty directory", timeout=30),
    HostileCase("basin out a file", ("basin", "--samples", "3000", "--out",
                                     "{tmp}/kernel.txt"), contains="--out", timeout=30),
    # ---- an unreachable scheduler leaves no new basin store behind
    HostileCase("basin grid unreachable scheduler", ("basin", "--grid", "b1=0.1,0.2",
                                                     "--samples", "3", "--n", "30",
                                                     "--scheduler", "tcp://127.0.0.1:1",
                                                     "--out", "{tmp}/bs"),
                contains="cannot connect", timeout=120),
    HostileCase("basin grid unreachable spread", ("basin", "--grid", "spread=0.5,1",
                                                  "--samples", "3", "--n", "30",
                                                  "--scheduler", "tcp://127.0.0.1:1",
                                                  "--out", "{tmp}/bs2"),
                contains="cannot connect", timeout=120),
    HostileCase("basin grid missing scheduler file", ("basin", "--grid", "b1=0.1,0.2",
                                                      "--samples", "3", "--scheduler",
                                                      "{tmp}/none.json", "--out",
                                                      "{tmp}/bs3"),
                contains="--scheduler: "),
]
