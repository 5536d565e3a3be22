"""Transcription of the inverse-design DAE into the NLP: shooting (IDAS in the graph) or direct collocation.

Both give the same thing, a :class:`SymbolicTrace`: the DAE states and the
geometry outputs of :data:`rpo.design.dae.GEOMETRY_OUTPUTS` on an output grid
of each branch (``y_w >= 0`` and ``y_w <= 0``), as CasADi MX expressions of the
scaled decision variables ``w`` (and, for collocation, of the node states,
which are extra NLP variables tied by equality constraints).

Shooting
    ``F = DesignDAE.integrator(t_grid)`` — ``ca.integrator(..., "idas", ...)`` —
    is *called* on MX arguments, so Ipopt sees the integrator as one node of the
    NLP graph; CasADi differentiates it with IDAS forward sensitivities (see
    :func:`shooting_trace` for why forward and not adjoint).
Collocation
    Node states ``x_k, z_k`` on the same grid are variables; the trapezoidal rule
    ``x_{k+1} = x_k + h/2 σ (f_k + f_{k+1})`` and ``alg(y_k, x_k, z_k) = 0`` are
    equality constraints (second order in ``h``; the measured difference to IDAS
    is in ``docs/optimization.md``).

The centre state is common: ``x0 = (φ(0), z_w(0))`` from the variables, ``z0``
from the DAE's own Newton rootfinder ``DesignDAE.init`` (an implicit function,
differentiated by CasADi), and the share band's centre radii from the centre
geometry, exactly as :func:`rpo.design.integrate.trace_design` does it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from rpo.design.dae import GEOMETRY_OUTPUTS, DesignDAE
from rpo.optimize.variables import DesignVariables

__all__ = [
    "Method",
    "SymbolicTrace",
    "BranchTrace",
    "SharedJacobian",
    "centre_parameters",
    "one_sided",
    "shooting_trace",
    "collocation_trace",
    "idas_nodes",
]

Method = Literal["shooting", "collocation"]

#: the centre of a branch is evaluated at ``y_w = σ CENTRE_SIDE`` [mm]: its one-sided limit
CENTRE_SIDE = 1e-9


@dataclass(frozen=True)
class BranchTrace:
    """One branch on its output grid (``y_w = σ t``), centre point first.

    Attributes
    ----------
    y_w : ndarray
        ``σ t`` including the centre ``0`` [mm].
    x, z : ca.MX
        States, shapes ``(nx, n)``, ``(nz, n)``.
    p : ca.MX
        Parameter vector of the branch.
    geo : dict
        ``GEOMETRY_OUTPUTS`` name -> ``(1, n)`` MX row.
    """

    y_w: np.ndarray
    x: ca.MX
    z: ca.MX
    p: ca.MX
    geo: dict[str, ca.MX]


@dataclass(frozen=True)
class SymbolicTrace:
    """Both branches plus the extra NLP variables / equality constraints of the transcription.

    Attributes
    ----------
    plus, minus : BranchTrace
    extra_w : ca.MX
        Extra variables (collocation node states), ``0 x 1`` for shooting.
    extra_start, extra_lower, extra_upper : ndarray
    equalities : ca.MX
        Constraints ``= 0`` of the transcription.
    """

    plus: BranchTrace
    minus: BranchTrace
    extra_w: ca.MX
    extra_start: np.ndarray
    extra_lower: np.ndarray
    extra_upper: np.ndarray
    equalities: ca.MX


def _centre_geometry(dae: DesignDAE, names: tuple[str, ...]) -> ca.Function:
    """``(x, z, p) ->`` the geometry outputs ``names`` at ``y_w = 0`` only.

    A Function of just these outputs: the full geometry Function's curvature of a follow band's followed rail
    is infinite at ``y_w = 0`` (that contact is stopped there), and a reverse-mode sweep through the whole
    Function multiplies it by zero seeds, turning the derivatives of every output into NaN.
    """
    x, z, p = ca.SX.sym("x", dae.nx), ca.SX.sym("z", dae.nz), ca.SX.sym("p", dae.layout.size)
    out = dae.geometry(0.0, x, z, p)
    return ca.Function("design_centre_geometry", [x, z, p], [out[GEOMETRY_OUTPUTS.index(n)] for n in names])


def centre_parameters(
    dae: DesignDAE, dv: DesignVariables, w: ca.MX, z0_guess: np.ndarray, roll_fixed: float, z0: ca.MX | None = None
):
    """Centre state and the parameter vectors of both branches, symbolic in ``w``.

    ``z0``: the centre's algebraic states as NLP variables (collocation; their consistency ``alg0 = 0`` is
    then the returned residual); by default they come from the DAE's Newton rootfinder ``DesignDAE.init``.

    Returns
    -------
    x0, z0, p_plus, p_minus, residual : ca.MX
        ``residual`` is empty unless ``z0`` was given.
    """
    lay = dae.layout
    roll0 = dv.roll0(w, roll_fixed)
    z_w0 = dv.values(w)["z_w0"]
    x0 = ca.vertcat(roll0, z_w0)
    rrd_p, band_p = dv.rrd_params(w), dv.band_params(w)
    parts = []
    for name, sl in lay.groups.items():
        if name == "rrd":
            parts.append(rrd_p)
        elif name == "band":
            parts.append(band_p)
        elif name == "u_left0":
            parts.append(band_p[0])
        else:
            parts.append(ca.MX(dv.p_start[sl]))
    p0 = ca.vertcat(*parts)
    if z0 is None:
        z0, residual = dae.init(ca.MX(z0_guess), x0, p0), ca.MX(0, 1)
    else:
        residual = dae.init_residual(z0, x0, p0)
    sub = {"u_right0": "y_rail_right", "r_left0": "r_left", "r_right0": "r_right"}
    centre = dict(zip(sub.values(), _centre_geometry(dae, tuple(sub.values()))(x0, z0, p0), strict=True))
    parts_plus, parts_minus = [], []
    for name, sl in lay.groups.items():
        if name in sub:
            val = centre[sub[name]]
        else:
            val = p0[sl]
        parts_plus.append(val)
        if name == "sigma":
            parts_minus.append(ca.MX(-1.0))
        elif name == "beta":
            parts_minus.append(ca.MX(0.0))
        else:
            parts_minus.append(val)
    return x0, z0, ca.vertcat(*parts_plus), ca.vertcat(*parts_minus), residual


def one_sided(y_w: np.ndarray, sigma: float) -> np.ndarray:
    """A branch's grid with its centre ``y_w = 0`` moved to the one-sided limit ``σ CENTRE_SIDE`` [mm]."""
    return np.where(y_w == 0.0, sigma * CENTRE_SIDE, y_w)


def _branch(dae: DesignDAE, sigma: float, y_w: np.ndarray, x: ca.MX, z: ca.MX, p: ca.MX) -> BranchTrace:
    """The geometry outputs of one branch on its grid ``y_w`` (centre first).

    The centre column is evaluated at its one-sided limit ``σ CENTRE_SIDE``: at ``y_w = 0`` exactly
    CasADi's ``d|y_w|/dy_w = 0`` stops a follow band's followed contact, so that rail's curvature output
    is infinite there; a reverse-mode sweep (collocation's Jacobian) multiplies that by zero seeds and
    turns every derivative of the column into NaN.
    """
    n = y_w.size
    out = dae.geometry.map(n)(ca.DM(one_sided(y_w, sigma)).T, x, z, ca.repmat(p, 1, n))
    return BranchTrace(y_w, x, z, p, dict(zip(GEOMETRY_OUTPUTS, out, strict=True)))


def output_grid(reach: float, step: float) -> np.ndarray:
    """``t`` grid ``step, 2 step, ..., reach`` (the last one exactly ``reach``) [mm]."""
    n = max(int(round(reach / step)), 2)
    t = reach * np.arange(1, n + 1) / n
    return t


def idas_integrator(dae: DesignDAE, t_grid: np.ndarray, tol: float) -> ca.Function:
    """IDAS on the design DAE with outputs at ``t_grid``: :meth:`DesignDAE.integrator` (built once per grid).

    It starts with a step of 1e-6 mm: IDAS's own first-step estimate from a coarse output grid fails its error
    test at ``t = 0`` (the algebraic rates are not known to it, ``calc_ic`` is off because the start is
    consistent). ``suppress_algebraic`` would also avoid that failure but makes the forward sensitivities of
    ``x`` wrong by up to 1e-3 (measured, ``docs/optimization.md``).
    """
    return dae.integrator(np.asarray(t_grid, dtype=float), tol, tol)


_ROOTS: dict[int, ca.Function] = {}


def algebraic_root(dae: DesignDAE) -> ca.Function:
    """Newton rootfinder ``(z_guess, y_w, x, p) -> z`` with ``alg(y_w, x, z, p) = 0`` (built once per DAE).

    Its derivative does not depend on the guess (implicit function theorem), so the
    algebraic states' sensitivities come from those of ``x`` and ``p`` only.
    """
    key = id(dae)
    if key not in _ROOTS:
        z = ca.SX.sym("z", dae.nz)
        y = ca.SX.sym("y_w")
        x = ca.SX.sym("x", dae.nx)
        p = ca.SX.sym("p", dae.layout.size)
        alg = dae.residual(y, x, z, p)[1]
        g = ca.Function("design_alg", [z, y, x, p], [alg])
        _ROOTS[key] = ca.rootfinder("design_alg_root", "newton", g, {"abstol": 1e-12, "max_iter": 30})
    return _ROOTS[key]


def shooting_trace(
    dae: DesignDAE,
    dv: DesignVariables,
    w: ca.MX,
    z0_guess: np.ndarray,
    roll_fixed: float,
    t_grid: np.ndarray,
    tol: float = 1e-8,
) -> SymbolicTrace:
    """Single shooting from the centre on each branch, with IDAS called in the NLP graph.

    Notes
    -----
    The NLP has ~10 variables and several hundred outputs per branch, so the
    Jacobian of the constraints is obtained with one IDAS forward-sensitivity
    run of ``n_w`` directions, cheaper than one adjoint run per output. The
    objective gradient would by default use an adjoint (reverse) sweep through
    IDAS with the algebraic states among the outputs, where CasADi has known
    issues; ``tests/test_optimize_gradient.py`` measures the forward one. The integrator
    is therefore wrapped with reverse mode disabled, so every derivative CasADi
    forms goes through forward sensitivities.
    """
    x0, z0, p_plus, p_minus, _ = centre_parameters(dae, dv, w, z0_guess, roll_fixed)
    n = t_grid.size
    F = idas_integrator(dae, t_grid, tol)
    root = algebraic_root(dae).map(n)
    branches = []
    for sigma, p in ((1.0, p_plus), (-1.0, p_minus)):
        out = F(x0=x0, z0=z0, p=p)
        xf, zf = out["xf"][:, :n], out["zf"][:, :n]
        y = sigma * t_grid
        # z from x by Newton on alg (IDAS's z only as the guess): exact implicit-function sensitivities
        zf = root(zf, ca.DM(y).T, xf, ca.repmat(p, 1, n))
        X = ca.horzcat(x0, xf)
        Z = ca.horzcat(z0, zf)
        branches.append(_branch(dae, sigma, sigma * np.concatenate([[0.0], t_grid]), X, Z, p))
    empty = np.zeros(0)
    return SymbolicTrace(branches[0], branches[1], ca.MX(0, 1), empty, empty, empty, ca.MX(0, 1))


def collocation_trace(
    dae: DesignDAE,
    dv: DesignVariables,
    w: ca.MX,
    z0_guess: np.ndarray,
    roll_fixed: float,
    t_grid: np.ndarray,
    start: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> SymbolicTrace:
    """Direct collocation (trapezoidal rule) of the same DAE on the output grid.

    Parameters
    ----------
    start : (x_plus, z_plus, x_minus, z_minus)
        Node states of a start trace on ``t_grid`` (without the centre), e.g. from IDAS.

    Notes
    -----
    The centre's algebraic states are node variables too (their consistency an equality), so that the
    whole NLP is a graph of SX Functions: Ipopt can use its exact Hessian on the expanded graph (no
    rootfinder, no integrator in it).
    """
    Z0 = ca.MX.sym("z_centre", dae.nz)
    x0, z0, p_plus, p_minus, centre_residual = centre_parameters(dae, dv, w, z0_guess, roll_fixed, z0=Z0)
    nx, nz, n = dae.nx, dae.nz, t_grid.size
    ws, starts, eqs, branches = [Z0], [np.asarray(z0_guess, dtype=float).ravel()], [centre_residual], []
    t_all = np.concatenate([[0.0], t_grid])
    h = np.diff(t_all)
    res = dae.residual.map(n + 1)
    for k, (sigma, p) in enumerate(((1.0, p_plus), (-1.0, p_minus))):
        Xn = ca.MX.sym(f"x_nodes_{k}", nx, n)
        Zn = ca.MX.sym(f"z_nodes_{k}", nz, n)
        ws += [ca.vec(Xn), ca.vec(Zn)]
        xs, zs = start[2 * k], start[2 * k + 1]
        starts += [np.asarray(xs, dtype=float).ravel(order="F"), np.asarray(zs, dtype=float).ravel(order="F")]
        X = ca.horzcat(x0, Xn)
        Z = ca.horzcat(z0, Zn)
        y = sigma * t_all
        rhs, alg = res(ca.DM(y).T, X, Z, ca.repmat(p, 1, n + 1))
        # dx/dt = σ rhs(y_w = σ t)
        f = sigma * rhs
        eqs.append(ca.vec(X[:, 1:] - X[:, :-1] - 0.5 * ca.repmat(ca.DM(h).T, nx, 1) * (f[:, 1:] + f[:, :-1])))
        eqs.append(ca.vec(alg[:, 1:]))
        branches.append(_branch(dae, sigma, y, X, Z, p))
    extra = ca.vertcat(*ws)
    s = np.concatenate(starts)
    return SymbolicTrace(
        branches[0], branches[1], extra, s, np.full(s.size, -np.inf), np.full(s.size, np.inf), ca.vertcat(*eqs)
    )


def idas_nodes(
    dae: DesignDAE,
    dv: DesignVariables,
    w: ca.MX,
    z0_guess: np.ndarray,
    roll_fixed: float,
    t_grid: np.ndarray,
    tol: float,
) -> ca.MX:
    """Collocation's node variables at the design ``w``, from the IDAS trace (:func:`shooting_trace`).

    In the order of :attr:`SymbolicTrace.extra_w` of :func:`collocation_trace`: the centre's algebraic
    states, then per branch (plus, minus) the node ``x`` and ``z`` column by column. A collocation start
    at any design (a screened candidate, another method's optimum): its transcription residuals are then
    the trapezoidal rule's local error, not a design violation.
    """
    st = shooting_trace(dae, dv, w, z0_guess, roll_fixed, t_grid, tol)
    parts = [st.plus.z[:, 0]]
    for br in (st.plus, st.minus):
        parts += [ca.vec(br.x[:, 1:]), ca.vec(br.z[:, 1:])]
    return ca.vertcat(*parts)


def _call_or_nan(fun: ca.Function, args: list, owner) -> list:
    """``fun(args)``; where it fails (IDAS cannot integrate there), NaN outputs and ``owner.error`` set.

    Ipopt takes NaN as an evaluation error and shortens its step, as it would for the exception; returning NaN
    keeps CasADi from printing the exception's whole graph dump on stderr at every failed trial point.
    """
    try:
        out = fun.call(args)
    except RuntimeError as e:
        owner.error = _idas_reason(str(e))
        return [ca.DM(fun.sparsity_out(i), np.nan) for i in range(fun.n_out())]
    return list(out) if isinstance(out, list | tuple) else [out]


def _idas_reason(message: str) -> str:
    """The informative line of a CasADi/IDAS error (e.g. ``IDASolve returned "IDA_CONV_FAIL"``)."""
    lines = [ln.strip() for ln in message.splitlines() if "returned" in ln or "IDA_" in ln]
    return (lines[-1] if lines else message.strip().splitlines()[-1])[:300]


class _LastJacobian(ca.Callback):
    """The Jacobian Function of a trace, evaluated once per point: the last result is reused at the same input."""

    def __init__(self, name: str, jacobian: ca.Function) -> None:
        ca.Callback.__init__(self)
        self._jacobian = jacobian
        self._key: bytes | None = None
        self._value: list = []
        self.evaluations = 0
        self.seconds: list[float] = []
        self.error = ""
        self.construct(name, {})

    def get_n_in(self) -> int:
        return self._jacobian.n_in()

    def get_n_out(self) -> int:
        return self._jacobian.n_out()

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return self._jacobian.sparsity_in(i)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return self._jacobian.sparsity_out(i)

    def eval(self, args: list) -> list:
        # the other inputs are the nominal outputs, functions of the first one: the first is the key
        key = np.asarray(args[0], dtype=float).tobytes()
        if key != self._key:
            t0 = time.perf_counter()
            self._value = _call_or_nan(self._jacobian, args, self)
            self.seconds.append(time.perf_counter() - t0)
            self._key = key
            self.evaluations += 1
        return self._value

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(self, name: str, inames, onames, opts) -> ca.Function:
        # the trace's second derivatives are dropped (generalised Gauss-Newton Hessian, see SharedJacobian)
        ins = [ca.MX.sym(n, self.sparsity_in(i)) for i, n in enumerate(inames[: self.n_in()])]
        ins += [ca.MX.sym(n, self.sparsity_out(i)) for i, n in enumerate(inames[self.n_in() :])]
        outs = [
            ca.MX(ca.Sparsity(self.sparsity_out(i).numel(), self.sparsity_in(j).numel()))
            for i in range(self.n_out())
            for j in range(self.n_in())
        ]
        return ca.Function(name, ins, outs, inames, onames, opts)


class SharedJacobian(ca.Callback):
    """A one-input Function whose Jacobian is computed once per input value, however often it is asked for.

    Ipopt evaluates the objective gradient and the constraint Jacobian as two Functions at the same point;
    through IDAS each would repeat the forward-sensitivity run (measured: 60 % of a flagship NLP iteration).
    Here both take the trace's Jacobian (``fun.jacobian()``, forward sensitivities, as without the cache)
    from one evaluation; the trace's values too are computed once per point (Ipopt's objective, constraints and
    best-iterate check ask for them separately). Its own second derivatives are zero (the Gauss-Newton Hessian).
    """

    def __init__(self, fun: ca.Function) -> None:
        ca.Callback.__init__(self)
        self._fun = fun
        self._jac: _LastJacobian | None = None
        self._key: bytes | None = None
        self._value: list = []
        self.error = ""
        self.construct(f"{fun.name()}_shared", {"enable_fd": False})

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return self._fun.n_out()

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return self._fun.sparsity_in(i)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return self._fun.sparsity_out(i)

    def eval(self, args: list) -> list:
        key = np.asarray(args[0]).tobytes()
        if key != self._key:
            self._value = _call_or_nan(self._fun, args, self)
            self._key = key
        return self._value

    @property
    def last_error(self) -> str:
        """The last IDAS failure of the trace or its Jacobian (empty if none) — detail for a failure message."""
        errors = [e for e in (self.error, self._jac.error if self._jac is not None else "") if e]
        return errors[-1] if errors else ""

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(self, name: str, inames, onames, opts) -> ca.Function:
        # one cached Jacobian for the gradient, the constraint Jacobian and the Hessian graphs alike
        if self._jac is None:
            self._jac = _LastJacobian(name, self._fun.jacobian())
        return self._jac

    @property
    def jacobian_seconds(self) -> list[float]:
        """Wall time of each evaluation of the trace's Jacobian (IDAS forward sensitivities) [s]."""
        return list(self._jac.seconds) if self._jac is not None else []

    @property
    def jacobian_evaluations(self) -> int:
        """How many times the trace's Jacobian was actually computed."""
        return self._jac.evaluations if self._jac is not None else 0
