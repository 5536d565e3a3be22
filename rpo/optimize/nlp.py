"""The design NLP: variables, transcription, objective terms, grinding constraints, Ipopt.

The constraint families are modules that return their rows: :mod:`rpo.optimize.blocks` (terms, removal,
shape, clearance), :mod:`rpo.optimize.grinding_rows` (gauge widening, cut depth beyond the band),
:mod:`rpo.optimize.patch_rows` (conformal patches); Ipopt's Hessians and callback are in :mod:`rpo.optimize.ipopt`.

``DesignNLP`` builds one Ipopt solver per design structure; the objective
weights and the ε bounds are NLP *parameters*, so a Pareto sweep re-solves the
same solver with other weights and a warm start.

Constraints (all scaled to order 1; ``j`` runs over the traced points of a rail,
``k`` over wheel poses in the design range, both branches):

* removal ``0 <= z_stock(u_j) - z_j <= max_removal`` (vertical, in the rail frame)
  — the stock rail is the CasADi spline of the worn profile;
* the splice's cut beyond the band within ``max_removal`` (normal depth): no wheel
  pose the splice keeps clear, lowered by the clearance, passes below the stock moved
  ``max_removal`` inward along its normal (:func:`rpo.optimize.grinding_rows.cut_rows`);
* convex ground head: the traced tangent angle turns clockwise, ``∓ dθ/dy_w >= -1e-3`` rad/mm;
* monotone contact travel: ``du_L/dy_w >= 0``, ``du_R/dy_w <= 0`` (a stationary
  contact is allowed, a fold is not);
* reachable ΔR*: the contacts stay on the tread / flange root
  (:func:`rpo.design.integrate.default_wheel_range`); ΔR* increasing
  (``delta_r_end >= 2 conicity y_end`` for the parametric form, increments >= 0 for
  the B-spline form); the DAE itself must integrate (an IDAS failure is an
  evaluation error that Ipopt answers by a shorter step);
* clearance and conformity: for every wheel pose ``k`` and traced rail point ``j``
  of another pose, ``gap_kj >= δ (1 - exp(-(Δu/d)²))`` with ``Δu = u_j - u_k``:
  no other part of the designed rail comes closer than ``δ`` (the approach at the
  design load) at a distance of ``d`` or more, and near the contact the relative
  curvature is at least ``2 δ / d²`` — so the loaded patch stays about ``2 d``
  wide and the loaded ΔR on the rigid one — an objective term
  (``f_conformity``), not a row;
* no conformal patch (``NLPSettings.no_conformal_patch``, from ``goals.no_conformal_patch``): every
  design-range pose's loaded patch width, from its gaps to the traced rail and to the splice's rail
  beyond the band, within the verification's conformal limit (:mod:`rpo.optimize.conformity`,
  :func:`rpo.optimize.patch_rows.patch_rows`).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np
from scipy.stats import qmc

from rpo.contact.pair import WheelRailPair
from rpo.design.dae import DesignDAE
from rpo.design.integrate import WheelRange, default_wheel_range, trace_design
from rpo.design.kinematics import DesignGeometry
from rpo.design.pipeline import least_removal_trace
from rpo.design.targets import BandTarget, RRDTarget
from rpo.errors import SolveError
from rpo.optimize.blocks import RRD_TAU_UNIT, nlp_blocks
from rpo.optimize.contact_state import CONTACT_STATE_OUTPUTS, contact_state
from rpo.optimize.ipopt import (
    HESSIAN_OPTIONS,
    BestIterate,
    FeasibleAt,
    captured_stderr,
    gauss_newton_hessian,
    reduced_hessian,
)
from rpo.optimize.objectives import SCALES, TERMS
from rpo.optimize.row_context import RowContext
from rpo.optimize.settings import NLPResult, NLPSettings, WarmStart
from rpo.optimize.transcription import (
    SharedJacobian,
    collocation_trace,
    idas_nodes,
    one_sided,
    output_grid,
    shooting_trace,
)
from rpo.optimize.variables import DesignVariables, design_variables, tread_centre_range
from rpo.track import SIDES

__all__ = ["NLPSettings", "NLPResult", "WarmStart", "DesignNLP"]

#: trust-region radii tried in turn (fraction of each variable's bound range) while Ipopt ends infeasible
TRUST_RADII = (1.0, 0.25, 0.0625)
#: Ipopt return statuses of a solved NLP
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: seed of the scrambled Sobol sequence of the screening stage (:meth:`DesignNLP.screen`): runs are repeatable
SCREEN_SEED = 20261215


def _full(minus: ca.MX, plus: ca.MX) -> ca.MX:
    """Row over the whole grid, ``y_w`` increasing: the minus branch reversed (without its centre), then plus."""
    n = minus.shape[1]
    return ca.horzcat(minus[:, list(range(n - 1, 0, -1))], plus)


class DesignNLP:
    """The NLP of one design problem (built once; solved for many weights / ε / starts).

    Parameters
    ----------
    pair : WheelRailPair
        Current (e.g. worn) pair: the stock rails.
    rrd, band : start targets
    required : RRDTarget
        The vehicle-requirement ΔR of the problem (``f_rrd`` is measured against it).
    y_end, margin : float
        Design range ``|y_w| <= y_end`` and the extra traced length [mm].
    max_removal : float
        Largest allowed removal depth [mm]: at the traced points (vertical) and of the splice's cut beyond the
        band (:func:`rpo.optimize.grinding_rows.cut_rows`).
    conicity_window : (float, float)
        Goal window of the equivalent conicity at 1-3 mm [-].
    load : float
        Wheel load of the stress term [N].
    p_ref : float
        Reference pressure of ``f_stress`` (the worn rail's largest KP p_max) [MPa].
    settings : NLPSettings
    roll0 : float
        Centre roll when it is not a variable [rad].
    max_contact_angle : float
        The contact may run up the flange root to this angle [rad] (``design.max_contact_angle``).
    max_gauge_widening : float, optional
        Largest gauge widening per rail [mm] (``grinding.max_gauge_widening``): no wheel pose the splice keeps
        clear (the design range and ``RESERVE`` beyond it) may come within ``clearance`` of the stock rail's
        gauge face at that widening (:func:`rpo.optimize.grinding_rows.gauge_rows`).
    clearance : float
        The splice's clearance under the wheels beyond the band [mm] (``CLEARANCE_FACTOR`` gap tolerances).
    """

    def __init__(
        self,
        pair: WheelRailPair,
        rrd: RRDTarget,
        band: BandTarget,
        required: RRDTarget,
        y_end: float,
        margin: float,
        max_removal: float,
        conicity_window: tuple[float, float],
        load: float,
        p_ref: float,
        settings: NLPSettings,
        roll0: float = 0.0,
        max_contact_angle: float = 1.0,
        max_gauge_widening: float | None = None,
        clearance: float = 0.02,
    ) -> None:
        t_build = time.perf_counter()
        self.pair, self.settings = pair, settings
        self.y_end, self.reach = y_end, y_end + margin
        self.required = required
        self.roll_fixed = roll0
        self.max_gauge_widening, self.clearance = max_gauge_widening, clearance
        self.geometry = DesignGeometry(pair)
        self.wheel_range: WheelRange = default_wheel_range(self.geometry, max_angle=max_contact_angle)
        start = self._start_trace(rrd, band, roll0)
        dae: DesignDAE = start.dae
        self.dae = dae
        self.variables: DesignVariables = design_variables(
            dae,
            rrd,
            band,
            start.p_plus,
            float(start.x0[1]),
            roll0,
            settings.free_roll,
            settings.bounds,
            centre_range=self._centre_range(start),
        )
        dv = self.variables
        self.t_grid = output_grid(self.reach, settings.step)
        w = ca.MX.sym("w", dv.size)
        if settings.method == "shooting":
            st = shooting_trace(dae, dv, w, start.z0, roll0, self.t_grid, settings.idas_tol)
            x_all = w
            outs = self._trace_outputs(st)
            # the whole trace as one Function whose reverse mode is disabled: every derivative
            # through IDAS is then formed from forward sensitivities (the adjoint fails, see docs)
            trace_f = ca.Function("design_trace", [w], list(outs.values()), {"enable_reverse": False})
            # Ipopt asks for the objective gradient and the constraint Jacobian separately at the same
            # point: the trace's Jacobian (one IDAS forward-sensitivity run) is computed once for both
            self._trace = SharedJacobian(trace_f)
            wq = ca.MX.sym("w", dv.size)
            vals = self._trace(wq)
            outs = dict(zip(outs.keys(), vals if isinstance(vals, list | tuple) else [vals], strict=True))
            x_all, w = wq, wq
            self._nodes_f = None
            eq = ca.MX(0, 1)
            lbx_extra = ubx_extra = x0_extra = np.zeros(0)
        else:
            self._trace = None
            starts = self._collocation_start(start)
            st = collocation_trace(dae, dv, w, start.z0, roll0, self.t_grid, starts)
            # node states of any design from its IDAS trace (screening, a start at given variables)
            nodes = idas_nodes(dae, dv, w, start.z0, roll0, self.t_grid, settings.idas_tol)
            self._nodes_f = ca.Function("collocation_nodes", [w], [nodes])
            outs = self._trace_outputs(st)
            x_all = ca.vertcat(w, st.extra_w)
            eq = st.equalities
            lbx_extra, ubx_extra, x0_extra = st.extra_lower, st.extra_upper, st.extra_start
        self.n_w = dv.size
        #: collocation's node states after the design variables (none for shooting), then f_rrd's epigraph
        self.n_nodes = x_all.numel() - dv.size
        y = self.y_full
        tau = ca.MX.sym("tau_rrd", int(np.count_nonzero(np.abs(y) <= self.y_end + 1e-9)))
        x_all = ca.vertcat(x_all, tau)
        ctx = RowContext(
            pair=pair,
            geometry=self.geometry,
            dae=dae,
            settings=settings,
            required=required,
            wheel_range=self.wheel_range,
            y_end=y_end,
            clearance=clearance,
            max_gauge_widening=max_gauge_widening,
            start=start,
            band_middle={
                side: 0.5 * float(np.min(start.data[f"y_rail_{side}"]) + np.max(start.data[f"y_rail_{side}"]))
                for side in SIDES
            },
        )
        blocks = nlp_blocks(ctx, dv, outs, w, tau, y, load, p_ref, max_removal, conicity_window)
        terms, cons = blocks.terms, blocks.constraints
        weights = ca.MX.sym("weights", len(TERMS))
        eps = ca.MX.sym("eps", len(TERMS))
        scaled = ca.vertcat(*[terms[n] / SCALES[n] for n in TERMS])
        f = ca.dot(weights, scaled)
        cons["epsilon"] = (scaled - eps, -np.inf, 0.0)
        if eq.numel():
            cons["transcription"] = (eq, 0.0, 0.0)
        g = ca.vertcat(*[v[0] for v in cons.values()])
        #: constraint block of each row of g (names of the KS blocks, e.g. "gauge_widening"), for failure reports
        self.row_blocks = [name for name, v in cons.items() for _ in range(v[0].numel())]
        lbg = np.concatenate([np.broadcast_to(np.asarray(v[1], float), (v[0].numel(),)) for v in cons.values()])
        ubg = np.concatenate([np.broadcast_to(np.asarray(v[2], float), (v[0].numel(),)) for v in cons.values()])
        self.lbg, self.ubg = lbg, ubg
        #: f_rrd's epigraph: its rows and its variables (after the design variables and node states)
        self._epigraph_rows = np.array([i for i, b in enumerate(self.row_blocks) if b == "rrd_epigraph"])
        self._tau_slice = slice(self.n_w + self.n_nodes, self.n_w + self.n_nodes + tau.numel())
        lbw, ubw = dv.bounds()
        self.lbx = np.concatenate([lbw, lbx_extra, np.zeros(tau.numel())])
        self.ubx = np.concatenate([ubw, ubx_extra, np.full(tau.numel(), np.inf)])
        self.x_extra_start = x0_extra
        self.terms_f = ca.Function("objective_terms", [x_all], [scaled])
        #: Eq. 13 of ΔR* itself (smooth |·|), the reported f_rrd (the NLP's epigraph sum only bounds it)
        self.rrd_error_f = ca.Function("rrd_error", [x_all], [blocks.rrd_error])
        #: the tightest epigraph of the design variables (τ_i = |ΔR*_i - ΔR_req,i| / RRD_TAU_UNIT)
        self._tau_f = ca.Function("rrd_epigraph_of", [w], [ca.fabs(blocks.rrd_deviation) / RRD_TAU_UNIT])
        # objective and constraints in one Function (one trace, no derivatives) for the screening
        self.fg_f = ca.Function("objective_constraints", [x_all, ca.vertcat(weights, eps)], [f, g])
        self.g_f = ca.Function("constraints", [x_all, ca.vertcat(weights, eps)], [g])
        self.stress_f = ca.Function("stress_rows", [x_all], [blocks.stress_rows])
        #: CONFORMAL_FACTOR x the patch width over its limit per (side, load) row and pose (no_conformal_patch),
        #: at the loads patch_loads [N] and the poses patch_poses [mm]
        self.patch_ratio_f = self.patch_loads = self.patch_poses = None
        if blocks.patch is not None:
            self.patch_ratio_f = ca.Function("patch_ratios", [x_all], [blocks.patch.ratios])
            self.patch_loads, self.patch_poses = blocks.patch.loads, blocks.patch.poses
        opts = {
            "ipopt.tol": settings.ipopt_tol,
            # the objective is evaluated through IDAS at idas_tol (1e-6 by default): the dual infeasibility stays
            # at 1e-3-1e-2 while the objective no longer moves, so the acceptable exit is on the objective's change
            # with the constraints met (docs/optimization.md §2)
            "ipopt.acceptable_tol": 1e-2,
            "ipopt.acceptable_obj_change_tol": 1e-4,
            "ipopt.acceptable_constr_viol_tol": 1e-4,
            "ipopt.acceptable_iter": settings.acceptable_iter,
            "ipopt.max_iter": settings.max_iter,
            "ipopt.print_level": settings.print_level,
            "ipopt.sb": "yes",
            "print_time": False,
            **HESSIAN_OPTIONS[settings.hessian],
            "ipopt.mu_strategy": "monotone",
            "ipopt.mu_init": 1e-4,
            "ipopt.nlp_scaling_method": "gradient-based",
        }
        nlp = {"x": x_all, "p": ca.vertcat(weights, eps), "f": f, "g": g}
        #: the parameters and lower bounds of the solve under way, for Ipopt's iteration callback
        self._feasible = FeasibleAt(self.g_f, lbg, self.ubg, 2 * len(TERMS))
        self._best = BestIterate("best_iterate", self.lbx.size, lbg.size, 2 * len(TERMS), self._feasible)
        opts["iteration_callback"] = self._best
        if settings.hessian == "gauss-newton":
            # the conformal-patch rows enter by their exact Jacobian but not in the Hessian: their second
            # derivatives (Newton solves over thousands of gap samples) took 15 s to build on the tread problem
            curved = [i for i, name in enumerate(self.row_blocks) if name != "conformal_patch"]
            kept = [(name, v[0]) for name, v in cons.items() if name != "conformal_patch"]
            pw = ca.vertcat(weights, eps)
            if settings.method == "shooting":
                # f_conformity (thousands of pose-point gaps) by its Gauss-Newton form: out of f and its ε row
                ic = TERMS.index("f_conformity")
                rest = ca.vertcat(*[0 if n == "f_conformity" else terms[n] / SCALES[n] for n in TERMS])
                g_rest = ca.vertcat(*[rest - eps if name == "epsilon" else v for name, v in kept])
                conformity = (blocks.conformity_residuals, weights[ic], self.row_blocks.index("epsilon") + ic)
                opts["hess_lag"] = gauss_newton_hessian(
                    x_all, pw, ca.dot(weights, rest), g_rest, curved, g.numel(), conformity
                )
            else:
                g_curved = ca.vertcat(*[v for _, v in kept])
                opts["hess_lag"] = reduced_hessian(
                    x_all, pw, f, g_curved, curved, g.numel(), eq, self.n_w, self.n_nodes
                )
        self.solver = ca.nlpsol("design_nlp", "ipopt", nlp, opts)
        # a neighbour's optimum as the start: Ipopt takes its multipliers too and does not push x into the
        # interior again (else a warm start only moves x0)
        warm_opts = {
            **opts,
            "ipopt.warm_start_init_point": "yes",
            "ipopt.warm_start_bound_push": 1e-9,
            "ipopt.warm_start_mult_bound_push": 1e-9,
            "ipopt.warm_start_slack_bound_push": 1e-9,
        }
        self.solver_warm = ca.nlpsol("design_nlp_warm", "ipopt", nlp, warm_opts)
        self.build_time_s = time.perf_counter() - t_build

    # -- construction -------------------------------------------------------------------------------

    def _violation(self, g: np.ndarray, lbg: np.ndarray) -> float:
        """Largest violation of the rows ``g`` of a solve with lower bounds ``lbg`` (scaled rows)."""
        return float(max(np.max(lbg - g, initial=0.0), np.max(g - self.ubg, initial=0.0)))

    def _start_trace(self, rrd: RRDTarget, band: BandTarget, roll0: float):
        """The start design traced by IDAS and shifted for least removal, as ``rpo design`` does."""
        kw = dict(
            y_range=(-self.reach, self.reach), step=self.settings.step / 2, roll0=roll0, wheel_range=self.wheel_range
        )
        try:
            tr = trace_design(self.geometry, rrd, band, **kw)
            return least_removal_trace(self.geometry, self.pair, tr, rrd, band, **kw)[0]
        except SolveError as e:
            raise SolveError("NLP start", f"the start design cannot be traced: {e}") from e

    def _centre_range(self, start) -> tuple[float, float]:
        """Default bounds of ``band.centre``: the wheel's tread over the rail head (:func:`tread_centre_range`)."""
        i = int(np.argmin(np.abs(start.y_w)))
        offset = float(start.data["y_rail_left"][i] - start.data["y_wheel_left"][i])
        cant = self.geometry.rail_placement("left").cant
        return tread_centre_range(self.geometry.wheel("left"), self.pair.rail("left"), offset, cant)

    def _collocation_start(self, start) -> tuple[np.ndarray, ...]:
        """Node states of the start trace on the NLP grid (IDAS at half the step, every other point)."""
        y = start.y_w
        out = []
        for sigma in (1.0, -1.0):
            idx = [int(np.argmin(np.abs(y - sigma * t))) for t in self.t_grid]
            x = np.vstack([start.data["roll"][idx], start.data["z_w"][idx]])
            z = np.vstack([start.data["y_wheel_left"][idx], start.data["y_wheel_right"][idx]])
            out += [x, z]
        return tuple(out)

    def _trace_outputs(self, st) -> dict[str, ca.MX]:
        """Everything the terms need, as rows over the whole grid (``y_w`` increasing)."""
        cs = contact_state(self.dae, self.geometry)
        outs: dict[str, ca.MX] = {}
        for name in (
            "y_rail_left",
            "z_rail_left",
            "y_rail_right",
            "z_rail_right",
            "y_wheel_left",
            "y_wheel_right",
            "gamma_left",
            "gamma_right",
            "roll",
            "z_w",
        ):
            outs[name] = _full(st.minus.geo[name], st.plus.geo[name])
        for br, key, sigma in ((st.minus, "minus", -1.0), (st.plus, "plus", 1.0)):
            n = br.y_w.size
            # the rates at the centre are the branch's one-sided ones: at y_w = 0 exactly, CasADi's
            # d|y_w|/dy_w = 0 would stop the followed contact of a follow band (du = 0), a spurious
            # rail corner (6060 MPa Hertz on the flagship start against 2808 MPa one step away)
            loc = cs.local.map(n)(ca.DM(one_sided(br.y_w, sigma)).T, br.x, br.z, ca.repmat(br.p, 1, n), 1.0)
            for name, v in zip(CONTACT_STATE_OUTPUTS, loc, strict=True):
                outs[f"{key}:{name}"] = v
        for name in CONTACT_STATE_OUTPUTS:
            outs[name] = _full(outs.pop(f"minus:{name}"), outs.pop(f"plus:{name}"))
        outs["p_plus"] = st.plus.p
        return outs

    @property
    def y_full(self) -> np.ndarray:
        """The grid of the full rows [mm]."""
        return np.concatenate([-self.t_grid[::-1], [0.0], self.t_grid])

    # -- solving ------------------------------------------------------------------------------------

    def weights_vector(self, weights: dict[str, float]) -> np.ndarray:
        """Weights in the order of :data:`TERMS` (missing terms weigh 0)."""
        unknown = set(weights) - set(TERMS)
        if unknown:
            raise SolveError("NLP setup", f"unknown objective terms {sorted(unknown)}; expected {TERMS}")
        return np.array([float(weights.get(n, 0.0)) for n in TERMS])

    def x_start(self) -> np.ndarray:
        """Full start vector (variables, transcription states, f_rrd's epigraph)."""
        w = self.variables.start()
        return np.concatenate([w, self.x_extra_start, self._tau(w)])

    def _tau(self, w: np.ndarray) -> np.ndarray:
        """The epigraph variables of f_rrd at the design ``w``: ``|ΔR* - ΔR_req|`` [RRD_TAU_UNIT]."""
        return np.array(self._tau_f(w)).ravel()

    def point(self, w: np.ndarray) -> np.ndarray:
        """Full NLP vector at the scaled design variables ``w``: collocation's node states from the IDAS trace,
        f_rrd's epigraph at ``|ΔR* - ΔR_req|``."""
        w = np.asarray(w, dtype=float).ravel()[: self.n_w]
        nodes = np.zeros(0) if self._nodes_f is None else np.array(self._nodes_f(w)).ravel()
        return np.concatenate([w, nodes, self._tau(w)])

    def evaluate_terms(self, x: np.ndarray) -> dict[str, float]:
        """Unscaled objective terms at a full NLP vector ``x`` (f_rrd: Eq. 13 of ΔR*, not its epigraph sum)."""
        v = np.array(self.terms_f(x)).ravel()
        out = {n: float(v[i] * SCALES[n]) for i, n in enumerate(TERMS)}
        out["f_stress"] = float(np.max(np.array(self.stress_f(x)).ravel()))
        out["f_rrd"] = float(self.rrd_error_f(x))
        return out

    def screen(self, p: np.ndarray, n: int) -> tuple[np.ndarray, dict]:
        """Global screening: the NLP's objective and constraints on a space-filling set, the best as the start.

        The NLP is not convex and Ipopt is a local solver: from a start in a poor basin it stays there. The
        band's parameters (the rest at their start values; ΔR* is tied to the requirement by f_rrd) are
        sampled by ``n`` scrambled Sobol points (:data:`SCREEN_SEED`) over their bounds; with the problem's own
        start, each is evaluated by the NLP's own Functions without derivatives (one IDAS trace per branch). The best
        feasible candidate (least objective) is returned, or the least-violating one if none is feasible.
        Collocation evaluates each candidate at its IDAS trace's node states (:meth:`point`) and leaves the
        transcription rows (the trapezoidal rule's local error there) out of the violation.

        Parameters
        ----------
        p : ndarray
            NLP parameters (weights and ε bounds).
        n : int
            Number of candidates (a power of 2).

        Returns
        -------
        x0 : ndarray
            The chosen start (full NLP vector).
        record : dict
            ``candidates``, ``feasible``, ``chosen`` (``"start"`` or ``"screened"``), objective and
            violation of the start and of the chosen point, the screened variables and ``time_s``.
        """
        t0 = time.perf_counter()
        dv = self.variables
        names = [nm for nm in dv.names if nm.startswith("band.")]
        idx = [dv.index(nm) for nm in names]
        lo, hi = self.lbx[idx], self.ubx[idx]
        x_start = self.x_start()
        cand = np.tile(x_start, (n + 1, 1))
        cand[1:, idx] = lo + qmc.Sobol(len(idx), scramble=True, seed=SCREEN_SEED).random(n) * (hi - lo)
        f = np.full(n + 1, np.inf)
        viol = np.full(n + 1, np.inf)
        design_rows = np.array([b != "transcription" for b in self.row_blocks])
        lbg, ubg = self.lbg[design_rows], self.ubg[design_rows]
        with captured_stderr():
            for k in range(n + 1):
                try:
                    if k > 0:
                        cand[k] = self.point(cand[k])
                    fk, gk = self.fg_f(cand[k], p)
                except RuntimeError:
                    continue
                gk = np.array(gk).ravel()[design_rows]
                v = max(np.max(lbg - gk, initial=0.0), np.max(gk - ubg, initial=0.0))
                if np.isfinite(float(fk)) and np.isfinite(v):
                    f[k], viol[k] = float(fk), float(v)
        feasible = viol <= 0.0
        best = int(np.argmin(np.where(feasible, f, np.inf))) if feasible.any() else int(np.argmin(viol))
        record = {
            "candidates": n,
            "evaluated": int(np.isfinite(viol[1:]).sum()),
            "feasible": int(feasible[1:].sum()),
            "variables": names,
            "chosen": "start" if best == 0 else "screened",
            "start_objective": float(f[0]),
            "start_violation": float(viol[0]),
            "objective": float(f[best]),
            "violation": float(viol[best]),
            "values": {nm: float(cand[best, i] * dv.scale[i]) for nm, i in zip(names, idx, strict=True)},
            "time_s": time.perf_counter() - t0,
        }
        return cand[best].copy(), record

    def solve(
        self,
        weights: dict[str, float] | None = None,
        epsilon: dict[str, float] | None = None,
        warm: NLPResult | WarmStart | None = None,
        trust_region: bool = True,
        start: np.ndarray | None = None,
    ) -> NLPResult:
        """Solve for the given weights and ε bounds (unscaled, in the units of each term).

        ``start``: scaled design variables to cold-start from instead of the screened start (collocation's
        node states from their IDAS trace, :meth:`point`), e.g. the other method's optimum.

        ``trust_region``: when Ipopt ends infeasible, solve again in boxes around the start shrunk by
        :data:`TRUST_RADII` (a Pareto chain turns it off for its warm-started points: an ε level that is not
        reached from the neighbour's optimum is recorded as infeasible rather than re-solved twice); when it
        gives up after a feasible iterate (a restoration phase declaring the problem infeasible), solve again
        from that iterate in the next box.

        Raises
        ------
        SolveError
            ``stage="NLP"`` when the start point cannot be evaluated (the start design's DAE fails).
        """
        wv = self.weights_vector(weights or self.settings.weights)
        ev = np.full(len(TERMS), 1e6)
        for name, bound in (epsilon or {}).items():
            ev[TERMS.index(name)] = bound / SCALES[name]
        if isinstance(warm, NLPResult):
            warm = warm.warm_start
        x0 = self.x_start() if warm is None else warm.x
        start_terms = self.evaluate_terms(self.x_start())
        screening: dict = {}
        if start is not None:
            x0 = self.point(start)
        elif warm is None and self.settings.screening > 0:
            x0, screening = self.screen(np.concatenate([wv, ev]), self.settings.screening)
        # f_rrd idle (no weight, no ε bound): its epigraph variables would be moved by the barrier alone, and
        # Ipopt's one primal step length, cut to keep them inside their bounds, stalled every other variable (a
        # reduced collocation NLP ended at 2.55 from 1.31, measured): they are fixed and their rows relaxed
        idle = wv[TERMS.index("f_rrd")] == 0.0 and "f_rrd" not in (epsilon or {})
        lbg = self.lbg.copy()
        if idle:
            lbg[self._epigraph_rows] = -np.inf
        t0 = time.perf_counter()
        n_jac = len(self._trace.jacobian_seconds) if self._trace is not None else 0
        attempts = []
        closest = None
        # a trust region around the start: if Ipopt ends infeasible, solve again in a box shrunk 4 times
        for radius in TRUST_RADII if trust_region else TRUST_RADII[:1]:
            lbx, ubx = self._box(x0, radius)
            if idle:
                lbx[self._tau_slice] = ubx[self._tau_slice] = x0[self._tau_slice]
            args = dict(x0=x0, p=np.concatenate([wv, ev]), lbx=lbx, ubx=ubx, lbg=lbg, ubg=self.ubg)
            solver = self.solver
            if warm is not None:
                args.update(lam_g0=warm.lam_g, lam_x0=warm.lam_x)
                solver = self.solver_warm
            self._feasible.start(args["p"], lbg)
            self._best.reset()
            try:
                with captured_stderr() as said:
                    sol = solver(**args)
            except RuntimeError as e:
                raise SolveError(
                    "NLP", f"Ipopt could not evaluate the NLP at its start: {str(e).splitlines()[-1]}"
                ) from e
            st = solver.stats()
            messages = said
            if st.get("return_status") == "Invalid_Number_Detected" and int(st.get("iter_count", 0)) == 0:
                why = self._trace.last_error if self._trace is not None else ""
                raise SolveError(
                    "NLP", "Ipopt could not evaluate the NLP at its start" + (f": {why}" if why else " (NaN)")
                )
            x = np.array(sol["x"]).ravel()
            g = np.array(sol["g"]).ravel()
            viol = self._violation(g, lbg)
            best = self._best.best
            kept = None
            converged = st.get("return_status") == "Solve_Succeeded" and viol <= 1e-6
            if best is not None and not converged and (viol > 1e-6 or float(sol["f"]) > best[0]):
                # Ipopt ended infeasible or above its best feasible iterate (restoration phase): keep that one;
                # a point that meets Ipopt's full tolerance is a KKT point and stays the answer (an earlier
                # iterate below it lies in another basin the barrier steered away from)
                x, kept = best[1], best[2]
                g = np.array(self.g_f(x, args["p"])).ravel()
                viol = self._violation(g, lbg)
            attempts.append(
                {
                    "radius": radius,
                    "status": st.get("return_status"),
                    "violation": viol,
                    "iterations": int(st.get("iter_count", -1)),
                    "objective_end": float(sol["f"]),
                    "best_iterate": kept,
                }
            )
            ipopt_ok = bool(st.get("success", False)) or st.get("return_status") in SUCCESS_STATUSES
            if closest is None or viol <= closest[0]:  # a later attempt started from the earlier one's end
                closest = (viol, x, g, sol, st, messages)
            if viol <= 1e-4:
                # solved, or Ipopt's own end point is feasible (e.g. the iteration limit): that is the answer
                if ipopt_ok or kept is None:
                    break
                # Ipopt gave up (its restoration phase declared the problem infeasible) after a feasible iterate:
                # solve again from that iterate, in the next, smaller box around it
                x0 = x.copy()
        # none feasible: the attempt that came closest (its violated blocks name what cannot be met)
        viol, x, g, sol, st, messages = closest
        wall = time.perf_counter() - t0
        w = x[: self.n_w]
        try:
            rrd, band = self.variables.targets(w)
        except SolveError:  # an infeasible end point may not even be a valid target
            rrd, band = self.variables.targets(x0[: self.n_w])
            viol = max(viol, 1.0)
        vals = self.variables.values(w)
        stats = {
            k: st.get(k)
            for k in (
                "n_call_nlp_f",
                "n_call_nlp_g",
                "n_call_nlp_grad_f",
                "n_call_nlp_jac_g",
                "t_wall_nlp_f",
                "t_wall_nlp_g",
                "t_wall_nlp_grad_f",
                "t_wall_nlp_jac_g",
                "t_wall_total",
            )
            if k in st
        }
        stats["attempts"] = attempts
        # the constraint blocks violated at the end point, worst first (scaled rows, as Ipopt sees them)
        short = np.maximum(lbg - g, g - self.ubg)
        bad = [(self.row_blocks[i], float(short[i])) for i in np.argsort(-short) if short[i] > 1e-6]
        stats["violated_blocks"] = {}
        for name, v in bad:
            stats["violated_blocks"].setdefault(name, v)
        if self._trace is not None:
            sec = np.array(self._trace.jacobian_seconds[n_jac:])
            stats["trace_jacobian"] = {
                "evaluations": int(sec.size),
                "total_s": float(sec.sum()),
                "max_s": float(sec.max(initial=0.0)),
                "median_s": float(np.median(sec)) if sec.size else 0.0,
            }
        # what IDAS/CasADi printed while Ipopt ran (failed trial points of the line search); kept, not printed
        stats["solver_messages"] = messages[-6:]
        ok = bool(st.get("success", False)) or st.get("return_status") in SUCCESS_STATUSES
        return NLPResult(
            w=w,
            values={k: float(v) for k, v in vals.items()},
            start={k: float(v) for k, v in self.variables.values(self.variables.start()).items()},
            rrd=rrd,
            band=band,
            roll0=float(vals.get("roll0", self.roll_fixed)),
            z_w0=float(vals["z_w0"]),
            terms=self.evaluate_terms(x),
            terms_start=start_terms,
            status=str(st.get("return_status")),
            success=ok and viol < 1e-4,
            iterations=sum(a["iterations"] for a in attempts),
            wall_time_s=wall,
            stats=stats,
            max_violation=viol,
            lam_g=np.array(sol["lam_g"]).ravel(),
            lam_x=np.array(sol["lam_x"]).ravel(),
            x_full=x,
            screening=screening,
        )

    def _box(self, x0: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds intersected with ``x0 ± radius × (bound range)`` (design variables only)."""
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        n = self.n_w
        half = radius * (self.ubx[:n] - self.lbx[:n])
        lbx[:n] = np.maximum(self.lbx[:n], np.minimum(x0[:n], self.ubx[:n]) - half)
        ubx[:n] = np.minimum(self.ubx[:n], np.maximum(x0[:n], self.lbx[:n]) + half)
        return lbx, ubx
