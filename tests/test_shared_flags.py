"""The shared flags have the same default in every subcommand, or say why in --help."""

from __future__ import annotations

import pytest

from twistkit.cli import build_parser
from twistkit.cli.common import OWN_DEFAULT, SHARED_DEFAULTS, own_default


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices


def _shared_actions():
    for cmd, p in _subparsers().items():
        for a in p._actions:
            name = a.dest
            if name in SHARED_DEFAULTS and f"--{name}" in a.option_strings and not a.required:
                yield cmd, p, a


def test_every_shared_flag_has_the_shared_default_or_says_why():
    seen = set()
    for cmd, p, a in _shared_actions():
        seen.add((cmd, a.dest))
        default = a.default
        if a.dest == "kappa" and default is None and p.get_default("_kappa_default"):
            default = p.get_default("_kappa_default")
        shared = SHARED_DEFAULTS[a.dest]
        ok = str(default) == shared or OWN_DEFAULT in (a.help or "") or (
            default is None and f"default {shared}" in (a.help or ""))
        assert ok, f"twistkit {cmd} --{a.dest}: default {default!r}, shared {shared}"
    # the subcommands that run models all have the model flags
    for cmd in ("simulate", "sweep", "ensemble", "bifurcation", "continue", "convergence"):
        assert {(cmd, k) for k in ("n", "q", "kappa", "sigma", "b3", "modes")} <= seen


@pytest.mark.parametrize("cmd", ["simulate", "sweep", "ensemble"])
def test_the_running_subcommands_use_the_shared_defaults(cmd):
    p = _subparsers()[cmd]
    for name, value in SHARED_DEFAULTS.items():
        default = p.get_default("_kappa_default") if name == "kappa" else p.get_default(name)
        assert str(default) == value, (cmd, name)


def test_own_defaults_are_explained():
    p = _subparsers()["continue"]
    helps = {a.dest: a.help for a in p._actions}
    for name in ("n", "modes", "b1", "b3"):
        assert OWN_DEFAULT in helps[name] and helps[name].split(":", 1)[1].strip()
    assert own_default("b3", "0.5", "why").startswith("default 0.5, not the shared default 0")
