import math
import warnings

import numpy as np
import pytest

from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr
from twistkit.params import Params, RunSettings, default_omega


@pytest.mark.parametrize(
    "text, value",
    [
        ("pi/3", math.pi / 3),
        ("-pi/6", -math.pi / 6),
        ("0.4", 0.4),
        ("2/5", 0.4),
        ("2*pi/5", 2 * math.pi / 5),
        ("(1+2)*3", 9.0),
        ("sqrt(2)/2", math.sqrt(2) / 2),
        ("1e-3", 1e-3),
        ("tau/4", math.pi / 2),
        ("2**-3", 0.125),
        (" pi / 3 ", math.pi / 3),
    ],
)
def test_parse_expr_accepts(text, value):
    assert parse_expr(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize(
    "text",
    [
        "",
        "pi/",
        "__import__('os').system('echo hi')",
        "a+b",
        "1/0",
        "1e400",
        "[1]",
        "pi.real",
        "lambda: 1",
        "sin(1, 2)",
        "10**1000",
        "True",
        "'0.4'",
    ],
)
def test_parse_expr_rejects(text):
    with pytest.raises(ParameterError) as err:
        parse_expr(text, "sigma")
    assert "sigma" in str(err.value)
    assert "\n" not in str(err.value)


def test_default_omega_is_eq_omega():
    p = Params(n=100, q=2, kappa=0.4, sigma=math.pi / 3)
    expected = -math.sin(2 * math.pi * 2 * 0.4) * math.sin(math.pi / 3) / (2 * math.pi)
    assert p.omega == pytest.approx(expected, rel=1e-15)
    assert p.omega == default_omega(2, 0.4, math.pi / 3)
    # eq. (8): the CL twisted solution then does not rotate
    assert abs(p.Omega) < 1e-16
    # eq. (26): zero for sigma = 0 or kappa = 1/2
    assert Params(q=3, kappa=0.5, sigma=1.0).omega == pytest.approx(0.0, abs=1e-15)
    assert Params(q=3, kappa=0.3, sigma=0.0).omega == 0.0


def test_params_accept_expressions_and_explicit_omega():
    p = Params(n="50", q=2, kappa="2/5", sigma="pi/3", omega="0.1", b1="0.25", b3=0)
    assert (p.n, p.kappa, p.sigma, p.omega, p.b1) == (50, 0.4, math.pi / 3, 0.1, 0.25)
    assert p.replace(b1=0.3).b1 == 0.3


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(n=2), "n"),
        (dict(n=10.5), "n"),
        (dict(n="ten"), "n"),
        (dict(n=True), "n"),
        (dict(q=0), "q"),
        (dict(q=1.5), "q"),
        (dict(n=10, q=5), "q"),
        (dict(kappa=0.0), "kappa"),
        (dict(kappa=-0.1), "kappa"),
        (dict(kappa=0.51), "kappa"),
        (dict(kappa=float("nan")), "kappa"),
        (dict(sigma=float("inf")), "sigma"),
        (dict(sigma="pi/"), "sigma"),
        (dict(b1=-0.1), "b1"),
        (dict(b1=float("nan")), "b1"),
        (dict(b3=-1), "b3"),
        (dict(b3=float("inf")), "b3"),
        (dict(omega=float("nan")), "omega"),
        (dict(target="moon"), "target"),
    ],
)
def test_params_reject(kw, name):
    with pytest.raises(ParameterError) as err:
        Params(**kw)
    assert err.value.name == name
    msg = str(err.value)
    assert msg.startswith(name) and "allowed" in msg and "\n" not in msg


def test_sigma_outside_theory_warns_but_is_accepted():
    with pytest.warns(RuntimeWarning, match="sigma"):
        p = Params(sigma=2.0)
    assert p.sigma == 2.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Params(sigma=1.5)  # inside (-pi/2, pi/2): no warning


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(t_end=0), "t_end"),
        (dict(t_end=-5), "t_end"),
        (dict(t_end=10, save_every=20), "save_every"),
        (dict(save_every=0), "save_every"),
        (dict(rtol=0), "rtol"),
        (dict(atol=-1e-9), "atol"),
        (dict(rtol=2), "rtol"),
        (dict(seed=-1), "seed"),
        (dict(seed=1.5), "seed"),
        (dict(method="Euler"), "method"),
        (dict(max_step=0), "max_step"),
    ],
)
def test_settings_reject(kw, name):
    with pytest.raises(ParameterError) as err:
        RunSettings(**kw)
    assert err.value.name == name


def test_t_eval_includes_end():
    t = RunSettings(t_end=10, save_every=3).t_eval()
    np.testing.assert_allclose(t, [0, 3, 6, 9, 10])
    t = RunSettings(t_end=1000, save_every=1).t_eval()
    assert len(t) == 1001 and t[-1] == 1000.0 and np.all(np.diff(t) > 0)
    t = RunSettings(t_end=0.3, save_every=0.1).t_eval()
    assert len(t) == 4 and t[-1] == 0.3


def test_save_from_keeps_t0_and_the_tail_of_the_grid():
    full = RunSettings(t_end=100, save_every=2.5).t_eval()
    tail = RunSettings(t_end=100, save_every=2.5, save_from=80).t_eval()
    assert tail[0] == 0.0 and tail[1] == 80.0 and tail[-1] == 100.0
    assert np.array_equal(tail, np.r_[full[:1], full[full >= 80]])  # the same numbers
    assert np.array_equal(RunSettings(t_end=100, save_every=2.5, save_from=100).t_eval(),
                          [0.0, 100.0])
    # the default leaves the stored configurations (hashes) as they were
    assert "save_from" not in RunSettings().to_dict()
    assert RunSettings(save_from=500).to_dict()["save_from"] == 500.0


@pytest.mark.parametrize("bad", [-1.0, 1001.0, float("nan"), "x"])
def test_save_from_out_of_range_is_refused(bad):
    with pytest.raises(ParameterError, match="save_from"):
        RunSettings(t_end=1000, save_from=bad)


def test_integer_options_take_exponent_notation_that_is_an_integer():
    from twistkit.errors import ParameterError
    from twistkit.expressions import parse_int

    assert parse_int("1e6", "n", "x") == 1_000_000 and parse_int("2.5e3", "n", "x") == 2500
    assert parse_int(" 1000 ", "n", "x") == 1000 and parse_int("-3", "seed", "x") == -3
    assert parse_int(str(2**60 + 1), "n", "x") == 2**60 + 1  # digits stay exact
    for bad in ("2.5", "1e-3", "inf", "nan", "1e30", "pi", "0x10", ""):
        with pytest.raises(ParameterError, match="not an integer"):
            parse_int(bad, "n", "an integer n >= 3")
    assert Params(n="1e3").n == 1000  # the API and every CLI flag share the parser
    with pytest.raises(ParameterError, match="n = '1e3.5'|not an integer"):
        Params(n="1e3.5")
