"""fig:4a's stability maps (reproduce.maps) and their claims."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt

from twistkit.reproduce.claims import base as cl
from twistkit.reproduce.claims import branches as cl_branches
from twistkit.reproduce.experiments import experiments
from twistkit.reproduce.maps import case_map


def _ctx(ds):
    import twistkit.theory as theory

    exps = {e.id: e for e in experiments(with_b1_grids=False)}
    return cl.ClaimContext(experiments=exps, panel_run=lambda f, lab: None,
                           bif=lambda f: ds if f == "fig:4a" else None, t_end=1000.0,
                           theory=theory)


def test_case_map_checks_of_the_subcritical_case():
    smap, checks = case_map(dict(q=1, kappa=0.4, sigma=0.0, b3=0.0), modes=16)
    assert abs(checks["b3_degenerate"] - checks["b3_beta_zero"]) < 1e-6
    assert abs(checks["fold_curve_b3_0"] - checks["fold_one_parameter_b3_0"]) < 1e-8
    assert smap.fractions()["both"] > 0


def test_fig_4a_maps_and_their_claims():
    from twistkit.reproduce.figures import fig_4a

    fig, ds = fig_4a(modes=32)
    plt.close(fig)
    assert len(fig.axes) == 4
    ctx = _ctx(ds)
    deg, fold = cl_branches._c_map_degenerate(ctx), cl_branches._c_map_fold(ctx)
    assert deg.agrees is True and fold.agrees is True
    # q = 2 (panel c) has no degenerate point in b3 in [0, 1.5], nor a zero of beta there
    assert math.isnan(ds.attrs["b3_degenerate_c"])
    assert abs(ds.attrs["b3_degenerate_d"] - 0.66386014654) < 1e-6
    # the rules can fail
    ds.attrs["b3_degenerate_d"] += 1e-3
    ds.attrs["fold_curve_b3_0_d"] += 1e-6
    assert cl_branches._c_map_degenerate(_ctx(ds)).agrees is False
    assert cl_branches._c_map_fold(_ctx(ds)).agrees is False
