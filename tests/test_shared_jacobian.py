"""SharedJacobian: one Jacobian evaluation per Ipopt point for grad_f and jac_g, same iterates as without."""

from __future__ import annotations

import casadi as ca
import numpy as np

from rpo.optimize.transcription import SharedJacobian

OPTS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.hessian_approximation": "limited-memory"}


def _nlp(outputs):
    a, b = outputs
    return ca.sumsqr(a - 1) + b[0], ca.vertcat(b[1] + a[0], a[2])


def test_same_optimum_with_one_jacobian_per_point():
    w = ca.MX.sym("w", 3)
    fun = ca.Function("toy_trace", [w], [ca.sin(w) * w[0], ca.vertcat(w[1] ** 2, ca.exp(w[2]))])
    shared = SharedJacobian(fun)
    x = ca.MX.sym("x", 3)
    args = dict(x0=[0.5, 0.5, 0.5], lbg=[-1, -1], ubg=[1, 1])
    f1, g1 = _nlp(shared(x))
    s1 = ca.nlpsol("shared", "ipopt", {"x": x, "f": f1, "g": g1}, OPTS)
    r1 = s1(**args)
    f2, g2 = _nlp(fun(x))
    s2 = ca.nlpsol("plain", "ipopt", {"x": x, "f": f2, "g": g2}, OPTS)
    r2 = s2(**args)
    assert s1.stats()["return_status"] == s2.stats()["return_status"] == "Solve_Succeeded"
    # the same derivatives, so the same iterates: equal to round-off
    np.testing.assert_allclose(np.array(r1["x"]), np.array(r2["x"]), rtol=0, atol=1e-12)
    st = s1.stats()
    asked = st["n_call_nlp_grad_f"] + st["n_call_nlp_jac_g"]
    # Ipopt asks for both at every accepted point; the trace's Jacobian is computed once per distinct point
    assert shared.jacobian_evaluations <= max(st["n_call_nlp_grad_f"], st["n_call_nlp_jac_g"])
    assert shared.jacobian_evaluations < asked


def test_a_failing_evaluation_gives_nan_and_keeps_the_reason():
    w = ca.MX.sym("w")
    # a rootfinder that cannot converge (no real root) fails like IDAS does: a RuntimeError in the call
    z = ca.MX.sym("z")
    root = ca.rootfinder("no_root", "newton", ca.Function("g", [z, w], [z * z + 1 + w * w]), {"max_iter": 5})
    fun = ca.Function("failing_trace", [w], [root(0.3, w)])
    shared = SharedJacobian(fun)
    out = shared(ca.DM(0.0))
    assert np.isnan(float(out))
    assert shared.last_error


def test_gauss_newton_hessian_drops_only_the_trace_second_derivatives():
    # a zero-residual least-squares toy: r(w) = trace(w) - data with a nonlinear trace behind SharedJacobian
    w = ca.MX.sym("w", 2)
    fun = ca.Function("toy_trace", [w], [ca.vertcat(ca.sin(w[0]) + w[1] ** 2, ca.exp(w[1]) - w[0], w[0] * w[1])])
    shared = SharedJacobian(fun)
    w_star = np.array([0.3, -0.4])
    data = np.array(fun(w_star)).ravel()
    x = ca.MX.sym("x", 2)
    f = ca.sumsqr(shared(x) - data)
    # the Hessian CasADi forms through the shared trace is the Gauss-Newton one, 2 J^T J (exact outer part)
    x0 = np.array([1.0, 0.5])
    h = np.array(ca.Function("h", [x], [ca.hessian(f, x)[0]])(x0))
    jac = np.array(ca.Function("j", [x], [ca.jacobian(fun(x), x)])(x0))
    np.testing.assert_allclose(h, 2 * jac.T @ jac, rtol=1e-12, atol=1e-12)
    solver = ca.nlpsol("gn", "ipopt", {"x": x, "f": f}, {**OPTS, "ipopt.hessian_approximation": "exact"})
    r = solver(x0=x0)
    st = solver.stats()
    # on a zero-residual problem Gauss-Newton converges like Newton: a handful of iterations
    assert st["return_status"] == "Solve_Succeeded" and st["iter_count"] <= 12
    np.testing.assert_allclose(np.array(r["x"]).ravel(), w_star, atol=1e-6)
