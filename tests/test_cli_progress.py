"""``--progress/--no-progress`` of the long subcommands: a bar on a terminal's stderr (a
fake one in this process, a real pseudo-terminal in a subprocess), none when piped, and
stdout's JSON untouched either way."""

from __future__ import annotations

import io
import json
import os
import pty
import re
import select
import subprocess
import sys
import time

import pytest

from twistkit.cli import build_parser, main

#: Every subcommand that runs long and takes --progress.
LONG = ("reproduce", "simulate", "sweep", "bifurcation", "basin", "continue", "convergence",
        "ensemble", "benchmark", "warmup")


#: The one line a multi-point command prints on stderr when it ends (not a bar).
SUMMARY = re.compile(r"\d+ (points|members|samples): \d+ \w+(, \d+ \w+)*")


def no_bar(err: str) -> bool:
    """``err`` holds nothing but, for a multi-point command, its status summary line."""
    return all(SUMMARY.fullmatch(line) for line in err.splitlines())


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def run_main(argv: list[str], terminal: bool = True) -> tuple[int, str, str]:
    """``main(argv)`` with stderr a (fake) terminal or a pipe: ``(rc, stdout, stderr)``."""
    out, err = io.StringIO(), (_Tty() if terminal else io.StringIO())
    saved = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = out, err
    try:
        rc = main(argv)
    finally:
        sys.stdout, sys.stderr = saved
    return rc, out.getvalue(), err.getvalue()


def has_bar(text: str, count: str = "") -> bool:
    """Whether ``text`` holds a drawn bar (``label [###   ]  50% 2/4 points eta 00:01``)
    showing ``count``."""
    return any(re.search(r"\[[# ]+\] +\d+% .* eta ", line) and count in line
               for line in text.split("\r"))


# tiny runs of each long subcommand, and the final count their bar shows
def _cases(tmp) -> dict[str, tuple[list[str], str]]:
    return {
        "ensemble": (["ensemble", "--n", "40", "--t-end", "10", "--seeds", "0:2:3"],
                     "3/3 members"),
        "sweep": (["sweep", "--n", "32", "--t-end", "10", "--grid", "b1=0.3,0.5", "--out",
                   f"{tmp}/s", "--threads", "--workers", "1"], "2/2 points"),
        "bifurcation": (["bifurcation", "--n", "32", "--t-end", "10", "--b1", "0.3,0.5",
                         "--out", f"{tmp}/b", "--threads", "--workers", "1"], "2/2 points"),
        "basin": (["basin", "--n", "20", "--kappa", "0.1", "--b1", "0.5", "--samples", "4"],
                  "4/4 samples"),
        "continue": (["continue", "--model", "cl", "--modes", "32", "--q", "2", "--to",
                      "0.45"], "400/400 points"),
        "convergence": (["convergence", "--n", "32,64", "--t-end", "2"], "4/4 runs"),
        "warmup": (["warmup", "--serial-only", "--no-native"], "1/1 steps"),
    }


def test_every_long_subcommand_has_the_flag():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices
    for name in LONG:
        flags = {s for a in sub[name]._actions for s in a.option_strings}
        assert {"--progress", "--no-progress"} <= flags, name
        assert sub[name].get_default("progress") is None
    for name in ("theory", "table1", "plot"):  # quick ones have none
        flags = {s for a in sub[name]._actions for s in a.option_strings}
        assert "--progress" not in flags


@pytest.mark.parametrize("name", ["ensemble", "sweep", "bifurcation", "basin", "continue",
                                  "convergence", "warmup"])
def test_bar_on_a_terminal_none_when_piped_json_clean(name, tmp_path):
    argv, count = _cases(tmp_path)[name]
    rc, out, err = run_main([*argv, "--json"])
    assert rc == 0, err
    assert has_bar(err, count), err
    json.loads(out)  # stdout is the JSON object alone
    assert not has_bar(out) and "\r" not in out
    if name in ("sweep", "bifurcation"):  # a second run would resume the store
        argv = [a.replace(str(tmp_path), str(tmp_path / "again")) for a in argv]
    rc, out, err = run_main([*argv, "--json"], terminal=False)
    assert rc == 0 and no_bar(err) and json.loads(out)


def test_basin_grid_counts_points_as_their_tasks_finish(tmp_path):
    rc, out, err = run_main(["basin", "--n", "20", "--kappa", "0.1", "--b1", "0.5",
                             "--samples", "3", "--grid", "spread=0.5,1", "--out",
                             str(tmp_path / "g"), "--workers", "1", "--json"])
    assert rc == 0, err
    assert has_bar(err, "1/2 points") and has_bar(err, "2/2 points")
    assert len(json.loads(out)["grid"]) == 2


def test_flags_force_the_bar_either_way():
    argv = ["ensemble", "--n", "40", "--t-end", "10", "--seeds", "0:1:2", "--json"]
    rc, out, err = run_main([*argv, "--progress"], terminal=False)
    assert rc == 0 and has_bar(err, "2/2 members") and json.loads(out)
    rc, out, err = run_main([*argv, "--no-progress"], terminal=True)
    assert rc == 0 and no_bar(err) and json.loads(out)


def test_simulate_draws_only_runs_longer_than_two_seconds_unless_forced():
    argv = ["simulate", "--n", "50", "--t-end", "20", "--json"]
    rc, out, err = run_main(argv)
    assert rc == 0 and no_bar(err)  # quick: no bar left behind on the terminal
    rc, out, err = run_main([*argv, "--progress"], terminal=False)
    assert rc == 0 and has_bar(err, "t = 20/20") and json.loads(out)["status"] == "success"


def test_benchmark_and_reproduce_pass_the_bar_to_their_api(monkeypatch, tmp_path):
    import twistkit.bench.benchmark as bm
    import twistkit.bench.report as br
    import twistkit.reproduce as rp

    def fake_benchmarks(quick, *, progress=None, **kwargs):
        for k in range(3):
            progress.update(k + 1, 3, extra=f"({'abc'[k]})")
        return {"quick": quick}

    monkeypatch.setattr(bm, "run_benchmarks", fake_benchmarks)
    monkeypatch.setattr(br, "write_report", lambda res, md, plot: "table")
    rc, out, err = run_main(["benchmark", "--quick", "--json"])
    assert rc == 0 and has_bar(err, "3/3 items") and "(c)" in err
    assert json.loads(out) == {"quick": True}

    def fake_reproduce(out, *, progress=None, **kwargs):
        progress(5, 5)
        return {"index": str(out / "index.html"), "agree": 1, "evaluated": 1, "total": 1,
                "info": {"claims": {}, "missing": []}, "timings": {"total_s": 0.0}}

    monkeypatch.setattr(rp, "reproduce", fake_reproduce)
    rc, out, err = run_main(["reproduce", "--smoke", "--out", str(tmp_path), "--json"])
    assert rc == 0 and has_bar(err, "5/5 tasks") and json.loads(out)["claims_agree"] == 1
    rc, out, err = run_main(["reproduce", "--smoke", "--out", str(tmp_path), "--json"],
                            terminal=False)
    assert rc == 0 and no_bar(err)


# ------------------------------------------------------------------ a real terminal
def _run_on_pty(argv: list[str], env: dict[str, str], timeout: float = 120
                ) -> tuple[int, str, str]:
    """Run ``twistkit ARGV`` with stderr on a pseudo-terminal and stdout on a pipe."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "twistkit", *argv], stdout=subprocess.PIPE,
                            stderr=slave, stdin=subprocess.DEVNULL, env=env)
    os.close(slave)
    chunks: list[bytes] = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 0.2)
        if ready:
            try:
                data = os.read(master, 4096)
            except OSError:  # the terminal closed with the process
                break
            if not data:
                break
            chunks.append(data)
        elif proc.poll() is not None:
            break
    out = proc.communicate(timeout=timeout)[0].decode()
    os.close(master)
    return proc.returncode, out, b"".join(chunks).decode(errors="replace")


def test_a_real_terminal_shows_the_bar_and_a_pipe_does_not(subprocess_env):
    # a fresh pseudo-terminal has size 0 x 0, where tqdm by itself draws nothing
    argv = ["ensemble", "--n", "40", "--t-end", "10", "--seeds", "0:2:3", "--json"]
    rc, out, err = _run_on_pty(argv, subprocess_env)
    assert rc == 0, err
    assert has_bar(err, "3/3 members") and "ensemble [" in err
    assert len(json.loads(out)["members"]) == 3
    proc = subprocess.run([sys.executable, "-m", "twistkit", *argv], capture_output=True,
                          text=True, env=subprocess_env, timeout=120, check=False)
    assert proc.returncode == 0 and no_bar(proc.stderr) and json.loads(proc.stdout)
