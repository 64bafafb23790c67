"""The integrator's kernels compiled in two parts (``twistkit.solve.kernels.parts``) and the
reproduction's use of them (``twistkit.reproduce.runner.submit_warm_up``).

Independent route: numba's own compile events.  After the two parts, compiling the
dense-output integrator must compile nothing but the integrator and the stage function that
joins the parts; a signature of a part that differed from the one the integrator asks for
would be compiled again and show up.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from twistkit.solve.kernels.parts import PARTS, compile_part

pytest.importorskip("numba")

_LISTEN = r"""
import json, sys
from numba.core import event
names = set()
class L(event.Listener):
    def on_start(self, ev):
        names.add(ev.data["dispatcher"].py_func.__qualname__)
    def on_end(self, ev):
        pass
event.register("numba:compile", L())
what = sys.argv[1]
if what == "run":
    import numpy as np
    from twistkit import KuramotoProblem, Params
    from twistkit.solve.kernels.integrator import integrate_spec
    from twistkit.solve.options import BuildPolicy, ComputeOptions
    prob = KuramotoProblem(Params(n=64, q=1, kappa=0.25, b1=0.5, b3=0.5), backend="numpy")
    integrate_spec(prob.kernel_spec(), prob.initial_deviation(0), np.array([0.0, 0.5, 1.0]),
                   compute=ComputeOptions(parallel=False), build=BuildPolicy(native=False))
else:
    from twistkit.solve.kernels.parts import compile_part
    compile_part(what)
print(json.dumps(sorted(n for n in names if "impl" not in n and not n.startswith("ol_"))))
"""


def _compiled(what: str, cache: str) -> set[str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "TWISTKIT_COLD_START": "compile"}
    out = subprocess.run([sys.executable, "-c", _LISTEN, what], env=env, check=True,
                         capture_output=True, text=True, timeout=300).stdout
    return set(json.loads(out.strip().splitlines()[-1]))


def test_after_both_parts_the_integrator_compiles_only_what_joins_them(tmp_path):
    cache = str(tmp_path / "numba")
    first = _compiled("pass1", cache)
    second = _compiled("pass2", cache)
    assert {"_pass1_block", "combine_full", "_quadratic_couple"} <= first
    assert {"_pass2", "_ring_couple", "_total_couple"} <= second
    assert "_quadratic_couple" not in second  # loaded: compiled by the first part
    assert not first & second
    assert _compiled("run", cache) == {"advance", "stage_rhs"}
    assert _compiled("run", cache) == set()  # and then everything is in the cache


def test_compile_part_refuses_an_unknown_part():
    with pytest.raises(ValueError, match="part: 'pass3' is not one of pass1, pass2"):
        compile_part("pass3")


class _Client:
    """The part of ``distributed.Client`` that ``submit_warm_up`` uses."""

    def __init__(self, workers):
        self.workers = workers
        self.calls = []

    def scheduler_info(self):
        return {"workers": {w: {} for w in self.workers}}

    def submit(self, fn, *args, **kw):
        self.calls.append((fn.__name__, args, kw))
        return f"future-{len(self.calls)}"


def test_warm_up_splits_over_two_workers_and_waits_for_both():
    from twistkit.reproduce.runner import submit_warm_up

    client = _Client(["tcp://b", "tcp://a", "tcp://c"])
    final = submit_warm_up(client, "spec", split=True)
    (f1, a1, k1), (f2, a2, k2), (f3, a3, k3) = client.calls
    assert (f1, f2, f3) == ("compile_part", "compile_part", "warm_kernels")
    assert (a1, a2) == ((PARTS[0],), (PARTS[1],))
    assert k1["workers"] != k2["workers"]  # one part on each of two workers
    assert a3 == ("spec", "future-1", "future-2")  # the run waits for both parts
    assert final == "future-3"


@pytest.mark.parametrize("workers, split", [(["tcp://a"], True), (["tcp://a", "tcp://b"], False)])
def test_warm_up_in_one_piece_on_one_worker_or_a_foreign_cluster(workers, split):
    from twistkit.reproduce.runner import submit_warm_up

    client = _Client(workers)
    submit_warm_up(client, "spec", split=split)
    assert [(c[0], c[1]) for c in client.calls] == [("warm_kernels", ("spec",))]


def _record_parts(monkeypatch, ready):
    import twistkit.solve.kernels.build as build
    import twistkit.solve.kernels.parts as parts

    calls = []
    monkeypatch.setattr(build, "serial_ready", lambda: ready)
    monkeypatch.setattr(parts, "start", lambda name: calls.append(("start", name)) or name)
    monkeypatch.setattr(parts, "finish", lambda proc: calls.append(("finish", proc)) or 0.25)
    monkeypatch.setattr(parts, "compile_part", lambda name: calls.append(("here", name)))
    monkeypatch.setattr(parts, "compile_entries",
                        lambda par: calls.append(("entries", par)) or {f"e{par}": 0.5})
    return calls


def test_warm_up_on_a_cold_cache_uses_a_second_process(monkeypatch):
    from twistkit.solve.kernels import warm_up

    calls = _record_parts(monkeypatch, ready=False)
    times = warm_up(parallel=True, native=False, split=True)
    # the halves at once (pass 2 there, pass 1 here); then the threaded variants there while
    # the serial ones are made here; then the threaded ones loaded here
    assert calls == [("start", "pass2"), ("here", "pass1"), ("finish", "pass2"),
                     ("start", "threaded"), ("entries", False), ("finish", "threaded"),
                     ("entries", True)]
    assert set(times) == {"parts", "threaded", "eFalse", "eTrue"}
    calls.clear()
    warm_up(parallel=False, native=False, split=True)
    assert calls == [("start", "pass2"), ("here", "pass1"), ("finish", "pass2"),
                     ("entries", False)]


@pytest.mark.parametrize("ready, split", [(True, True), (False, False)])
def test_warm_up_in_this_process_alone_when_warm_or_not_split(monkeypatch, ready, split):
    from twistkit.solve.kernels import warm_up

    calls = _record_parts(monkeypatch, ready=ready)
    warm_up(parallel=True, native=False, split=split)
    assert calls == [("entries", False), ("entries", True)]


def test_parts_module_runs_one_named_part(capsys):
    from twistkit.solve.kernels.parts import main, start

    assert main(["pass3"]) == 2
    assert ("usage: python -m twistkit.solve.kernels.parts {pass1,pass2,threaded}"
            in capsys.readouterr().err)
    with pytest.raises(ValueError, match="part: 'pass3'"):
        start("pass3")
    assert main(["pass2"]) == 0
