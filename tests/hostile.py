"""A reusable runner of hostile command-line cases (docs/reliability.md).

Each :class:`HostileCase` runs ``python -m twistkit ARGS`` in a subprocess, in a fresh
working folder holding the fixture files (:func:`make_fixtures`), under a per-case time
limit, and checks the promise of the CLI for bad input: the expected exit status (2 for
bad input, 1 for a run that fails with a clear status), exactly one line on stderr, no
traceback, nothing on stdout, and no file left behind (the folder is compared before and
after).  :func:`run_cases` runs a table of cases on a small thread pool.

``{tmp}`` in an argument is replaced by the case's folder and ``{huge}`` by a
5000-character number.
"""

from __future__ import annotations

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
    ``timeout`` is the per-case limit in seconds.  ``file_size_limit``: the command runs
    under ``RLIMIT_FSIZE`` of that many bytes (writes beyond fail with ``EFBIG``, as on a
    full disk); ``interrupt_after``: SIGINT is sent to its process group (a terminal's
    Ctrl-C) after that many seconds.
    """

    name: str
    args: tuple[str, ...]
    rc: int = 2
    contains: str = ""
    absent: tuple[str, ...] = ()
    timeout: float = 60.0
    extra_lines_ok: bool = False
    file_size_limit: int | None = None
    interrupt_after: float | None = None

    def argv(self, tmp: Path) -> list[str]:
        huge = "1" * 5000
        return [a.replace("{tmp}", str(tmp)).replace("{huge}", huge) for a in self.args]


@dataclass
class Outcome:
    case: HostileCase
    rc: int | None
    stdout: str
    stderr: str
    problems: list[str] = field(default_factory=list)
    wall_s: float = 0.0


def make_fixtures(tmp: Path) -> None:
    """Foreign and damaged input files used by the cases."""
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
    if proc.returncode != case.rc:
        out.problems.append(f"exit status {proc.returncode}, expected {case.rc}")
    if "Traceback" in proc.stderr:
        out.problems.append("traceback on stderr")
    if len(lines) != 1 and not (case.extra_lines_ok and lines):
        out.problems.append(f"{len(lines)} stderr lines, expected 1")
    if proc.stdout.strip():
        out.problems.append("output on stdout")
    last = lines[-1] if lines else ""
    if case.contains and case.contains not in last:
        out.problems.append(f"stderr lacks {case.contains!r}")
    for word in case.absent:
        if word in proc.stderr:
            out.problems.append(f"stderr names {word!r}")
    if len(last) > 600:
        out.problems.append(f"stderr line of {len(last)} characters")
    stray = _listing(tmp) - before
    stray = {s for s in stray if "__pycache__" not in s}
    if stray:
        out.problems.append(f"stray files: {sorted(stray)[:5]}")
    return out


def run_cases(cases: Iterable[HostileCase], root: Path, workers: int = 2) -> list[Outcome]:
    """Run ``cases`` on ``workers`` threads, each in its own folder under ``root``."""
    cases = list(cases)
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
                                            "--seeds", "0:4", "--out", "{tmp}/e.nc"),
                rc=1, contains="File too large: ", file_size_limit=2000),
    # ---- Ctrl-C: exit 130, one line
    HostileCase("simulate interrupted", ("simulate", "--n", "20000", "--t-end", "1e5",
                                         "--save-every", "1e3"), rc=130,
                contains="simulate: interrupted", interrupt_after=6.0, timeout=90),
    HostileCase("ensemble interrupted", ("ensemble", "--n", "5000", "--t-end", "1e5",
                                         "--save-every", "1e3", "--seeds", "0:8"), rc=130,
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
