"""Direct collocation of the design DAE in the NLP: its derivatives at the start."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from rpo.problem import load_problem
from rpo.problem.optimize import problem_nlp, settings_of

ROOT = Path(__file__).resolve().parents[1]
#: the ±8 mm knee-band design; 0.25 mm nodes keep the collocation NLP at ~300 variables
PROBLEM = ROOT / "problems" / "lma_cn60_worn_tread.yaml"
STEP = 0.25


@pytest.fixture(scope="module")
def nlps():
    lp = load_problem(PROBLEM)
    return {"collocation": problem_nlp(lp, settings_of(lp, method="collocation", step=STEP)).nlp}


def _rows(nlp):
    xs = ca.MX.sym("x", nlp.lbx.size)
    pv = np.concatenate([np.ones(5), np.full(5, 1e6)])
    rows = ca.vertcat(nlp.terms_f(xs), nlp.g_f(xs, pv))
    return ca.Function("rows", [xs], [rows]), ca.Function("rows_jacobian", [xs], [ca.jacobian(rows, xs)])


def test_collocation_jacobian_is_finite_and_matches_central_differences(nlps):
    # a follow band's followed contact is stopped at y_w = 0 exactly, where its curvature output is
    # infinite; the reverse sweep of collocation's Jacobian used to turn every derivative w.r.t. the
    # design variables into NaN (Ipopt refused the first evaluation)
    nlp = nlps["collocation"]
    value, jacobian = _rows(nlp)
    x = nlp.x_start()
    jac = np.array(jacobian(x))
    assert np.all(np.isfinite(jac))
    # design-variable columns against central differences: no integrator in the graph, so the only error
    # of the differences is truncation and rounding; measured largest relative difference 3.5e-4 / 4.3e-5 /
    # 4.8e-6 at h = 3e-5 / 1e-5 / 3e-6 (scaled variables): O(h^2) truncation from the sharp exponentials of the
    # KS aggregates (rho = 1000 /mm in the least-removal shift) — a wrong derivative would not shrink with h
    h = 3e-6
    fd = np.column_stack(
        [
            (np.array(value(x + h * e)).ravel() - np.array(value(x - h * e)).ravel()) / (2 * h)
            for e in np.eye(x.size)[: nlp.n_w]
        ]
    )
    scale = np.maximum(1.0, np.abs(fd))
    assert np.max(np.abs(jac[:, : nlp.n_w] - fd) / scale) < 5e-5
