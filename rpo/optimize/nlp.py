"""The design NLP: variables, transcription, objective terms, grinding constraints, Ipopt.

``DesignNLP`` builds one Ipopt solver per design structure; the objective
weights and the ε bounds are NLP *parameters*, so a Pareto sweep re-solves the
same solver with other weights and a warm start.

Constraints (all scaled to order 1; ``j`` runs over the traced points of a rail,
``k`` over wheel poses in the design range, both branches):

* removal ``0 <= z_stock(u_j) - z_j <= max_removal`` (vertical, in the rail frame)
  — the stock rail is the CasADi spline of the worn profile;
* the splice's cut beyond the band within ``max_removal`` (normal depth): no wheel
  pose the splice keeps clear, lowered by the clearance, passes below the stock moved
  ``max_removal`` inward along its normal (:meth:`DesignNLP._cut_rows`);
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
  wide and the loaded ΔR on the rigid one (issue "Contact under load") — an objective term
  (``f_conformity``), not a row;
* no conformal patch (``NLPSettings.no_conformal_patch``, from ``goals.no_conformal_patch``): every
  design-range pose's loaded patch width, from its gaps to the traced rail and to the splice's rail
  beyond the band, within the verification's conformal limit (:mod:`rpo.optimize.conformity`,
  :meth:`DesignNLP._patch_rows`).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.stats import qmc

from rpo.contact.loaded import CONFORMAL_FACTOR
from rpo.contact.pair import WheelRailPair
from rpo.design.dae import DesignDAE
from rpo.design.integrate import WheelRange, default_wheel_range, trace_design
from rpo.design.kinematics import DesignGeometry, profile_spline
from rpo.design.pipeline import least_removal_trace
from rpo.design.splice import BLEND, TRANSITIONS, cleared_range
from rpo.design.targets import BandTarget, RRDTarget
from rpo.errors import SolveError
from rpo.optimize.conformity import EXTENT_FACTOR, patch_width_function, splice_drop, threshold_contact
from rpo.optimize.contact_state import CONTACT_STATE_OUTPUTS, contact_state, smooth_pos
from rpo.optimize.objectives import (
    SCALES,
    TERMS,
    conicity_window_term,
    harmonic_conicity,
    rrd_error_term,
    rrd_error_weights,
)
from rpo.optimize.transcription import (
    Method,
    SharedJacobian,
    collocation_trace,
    idas_nodes,
    one_sided,
    output_grid,
    shooting_trace,
)
from rpo.optimize.variables import DesignVariables, design_variables, tread_centre_range
from rpo.track import SIDES, gauge_point

__all__ = ["NLPSettings", "NLPResult", "WarmStart", "DesignNLP"]

#: trust-region radii tried in turn (fraction of each variable's bound range) while Ipopt ends infeasible
TRUST_RADII = (1.0, 0.25, 0.0625)
#: Ipopt options of each Hessian choice (``NLPSettings.hessian``): "gauss-newton" is, for shooting, exact on the
#: explicit functions of the trace (objective terms, KS aggregates) and drops the trace's own second derivatives
#: (:class:`rpo.optimize.transcription.SharedJacobian`), for collocation the exact reduced Hessian
#: (:meth:`DesignNLP._reduced_hessian`); L-BFGS as before
HESSIAN_OPTIONS = {
    "gauss-newton": {"ipopt.hessian_approximation": "exact"},
    "limited-memory": {
        "ipopt.hessian_approximation": "limited-memory",
        "ipopt.limited_memory_initialization": "constant",
        "ipopt.limited_memory_init_val": 100.0,
    },
}
#: the gauge-widening rows keep the flange this much inside the limit: the splice's convex join and clearance
#: ramp cut a little more than the flange envelope (measured on the flagship: 2.003 mm at an NLP limit of 2.0)
GAUGE_MARGIN = 0.01
#: spacing of the stock rail points of the cut-depth rows (:meth:`DesignNLP._cut_rows`) [mm]
CUT_POINT_STEP = 0.25
#: the cut-depth rows keep the splice's cut this much inside the limit [mm]: their points are CUT_POINT_STEP apart
#: (the deepest point between two: 2-3 µm on the flagship), the KS aggregate lets a row be 1 µm over, and the
#: written design is the load-compensated one (at an NLP limit of exactly 2.82 mm its splice cut 2.822)
CUT_MARGIN = 0.005
#: unit of f_rrd's epigraph variables τ_i, bounds on |ΔR* - ΔR_req| at the design-range nodes [mm] (order 1 where
#: the requirement is traded: the flagship's ε bound on f_rrd, 0.14 % of Eq. 13, is ~0.003 mm on average)
RRD_TAU_UNIT = 0.01
#: damping added to the objective's Gauss-Newton Hessian (scaled variables, objective of order 0.1) [-]
HESSIAN_DAMPING = 1e-2
#: seed of the scrambled Sobol sequence of the screening stage (:meth:`DesignNLP.screen`): runs are repeatable
SCREEN_SEED = 20261215
#: spacing of the rail samples on the extreme wheels beyond the traced ends (:meth:`DesignNLP._patch_rows`) [mm]
PATCH_SAMPLE_STEP = 0.4
#: every this many traced grid points are rail samples of the conformal-patch rows (0.2 mm of y_w)
PATCH_TRACE_STRIDE = 2
#: sharpness of the Kreisselmeier-Steinhauser aggregates of the pointwise constraints (rows of order 1)
KS_RHO = 50.0


@contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Collect what is written to file descriptor 2 (SUNDIALS, CasADi warnings) inside the block.

    Inside an Ipopt run, IDAS failing at a trial point is part of the line search (Ipopt shortens the step):
    its dumps are detail for a failure message (:attr:`NLPResult.stats` ``solver_messages``), not output.
    """
    lines: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as f:
        os.dup2(f.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            f.seek(0)
            lines += [x.strip() for x in f.read().decode(errors="replace").splitlines() if x.strip()]


def ks_block(rows: list[ca.MX]) -> tuple[ca.MX, np.ndarray, float]:
    """``KS_min(rows_i) >= -log(n_i)/ρ`` for each block ``i``: every row >= about 0 (within the KS bias)."""
    expr = ca.vertcat(*[ks_min(r, KS_RHO) for r in rows])
    lower = np.array([-np.log(r.numel()) / KS_RHO for r in rows])
    return expr, lower, np.inf


class TraceSymbols:
    """Symbols standing for the trace outputs ``o`` and the least-removal ``shift``: a block of rows built on them
    becomes one Function of the trace, called on the real outputs (:meth:`call`).

    A block of thousands of gap evaluations aggregated into a few KS rows, inline in the NLP graph, is
    differentiated by CasADi's forward mode: one sweep through every gap per design variable (11 on the flagship).
    As a Function with ``jac_penalty`` 0 its Jacobian is formed whole, in reverse mode (one sweep per KS row), and
    multiplied by the trace's: the same Jacobian (measured within 1.3e-13 of 146 on the flagship's constraint
    Jacobian) at a fraction of the cost (flagship ``jac_g`` 0.50-0.75 s -> 0.22-0.24 s measured, docs §7).
    """

    def __init__(self, o: dict[str, ca.MX], shift: ca.MX) -> None:
        self._values = [*o.values(), shift]
        self.o = {k: ca.MX.sym(k, v.sparsity()) for k, v in o.items()}
        self.shift = ca.MX.sym("shift", shift.sparsity())

    def call(self, name: str, expr: ca.MX) -> ca.MX:
        """``expr`` (of :attr:`o` and :attr:`shift`) at the real trace outputs, through one Function ``name``."""
        fun = ca.Function(name, [*self.o.values(), self.shift], [expr], {"jac_penalty": 0})
        return fun(*self._values)

    def ks_block(self, name: str, rows: list[ca.MX]) -> tuple[ca.MX, np.ndarray, float]:
        """:func:`ks_block` of rows built on the symbols, through one Function ``name``."""
        expr, lower, upper = ks_block(rows)
        return self.call(name, expr), lower, upper


def ks_min(v: ca.MX, rho: float) -> ca.MX:
    """Smooth minimum ``m - log(Σ exp(-ρ (v - m))) / ρ`` (``m = min v``; ``<= min v``, within ``log(n)/ρ``)."""
    m = ca.mmin(v)
    return m - ca.log(ca.sum1(ca.exp(-rho * (v - m)))) / rho


class BestIterate(ca.Callback):
    """Ipopt's iteration callback keeping its best feasible iterate (least objective, constraints met).

    An interior-point line search that fails in IDAS's noise sends Ipopt into its restoration phase, which
    ignores the objective: from a feasible point it can end far uphill (measured on the flagship: objective
    0.11 -> 9). The best feasible iterate is then the answer (``NLPResult.stats["best_iterate"]``).
    """

    def __init__(self, name: str, nx: int, ng: int, np_: int, feasible) -> None:
        ca.Callback.__init__(self)
        self._sizes = {"x": nx, "f": 1, "g": ng, "lam_x": nx, "lam_g": ng, "lam_p": np_}
        self._feasible = feasible
        self.reset()
        self.construct(name, {})

    def reset(self) -> None:
        """Forget the previous solve."""
        self.best: tuple[float, np.ndarray, int] | None = None
        self.iteration = 0

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self._sizes[ca.nlpsol_out(i)], 1)

    def eval(self, args: list) -> list:
        f = float(args[1])
        if np.isfinite(f) and (self.best is None or f < self.best[0]):
            x = np.array(args[0]).ravel()
            if self._feasible(x):
                self.best = (f, x.copy(), self.iteration)
        self.iteration += 1
        return [0]


@dataclass(frozen=True)
class NLPSettings:
    """Numerical settings of the design NLP (the ``optimize:`` block of a problem, resolved).

    Attributes
    ----------
    weights : dict
        Weight of each objective term (:data:`rpo.optimize.objectives.TERMS`) [-].
    method : {"shooting", "collocation"}
    step : float
        Output / collocation grid in ``|y_w|`` [mm].
    idas_tol : float
        IDAS absolute and relative tolerance (shooting).
    ipopt_tol : float
        Ipopt ``tol``.
    max_iter : int
    conformity_distance, conformity_gap : float
        ``d`` [mm] and ``δ`` [mm] of the clearance/conformity constraint.
    pose_step, point_step : float
        Spacing of the wheel poses and of the rail points of that constraint [mm].
    amplitudes : tuple of float
        Amplitudes of the conicity term [mm].
    bounds : dict
        ``name -> (lower, upper)`` of the variables.
    free_roll : bool
        Centre roll as a variable.
    form : {"parametric", "bspline"}
        ΔR* as the problem's parametric form, or as a B-spline (:func:`rpo.optimize.variables.bspline_start`).
    spline_per_side : int
        B-spline coefficients per side of the centre (``2 n + 1`` in all) for ``form="bspline"``.
    print_level : int
        Ipopt ``print_level``.
    hessian : {"gauss-newton", "limited-memory"}
        Hessian of the Lagrangian (:data:`HESSIAN_OPTIONS`).
    acceptable_iter : int
        Ipopt ``acceptable_iter``: iterations at its acceptable level (``acceptable_tol`` 1e-3) that end the
        solve; 0 turns that exit off (only ``ipopt_tol`` ends it).
    screening : int
        Candidates of the screening stage before a cold-started Ipopt (:meth:`DesignNLP.screen`; a power
        of 2; 0: none, Ipopt starts from the problem's targets).
    no_conformal_patch : bool
        Constrain every design-range pose's loaded patch width (:mod:`rpo.optimize.conformity`) to the
        verification's conformal limit at ``conformal_loads`` and the NLP's load (``goals.no_conformal_patch``).
    conformal_loads : tuple of float
        Wheel loads of that constraint besides the NLP's load [N] (default: the 10 kN of the loaded check).
    conformal_pose_step : float
        Spacing of the wheel poses of that constraint [mm].
    """

    weights: dict[str, float] = field(
        default_factory=lambda: {
            "f_rrd": 10.0,
            "f_conicity": 10.0,
            "f_stress": 0.1,
            "f_removal": 0.1,
            "f_conformity": 1.0,
        }
    )
    method: Method = "shooting"
    step: float = 0.1
    idas_tol: float = 1e-8
    ipopt_tol: float = 1e-6
    max_iter: int = 150
    conformity_distance: float = 5.0
    conformity_gap: float = 0.03
    pose_step: float = 0.5
    point_step: float = 0.3
    amplitudes: tuple[float, ...] = (1.0, 1.5, 2.0, 2.5, 3.0)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    free_roll: bool = False
    form: str = "parametric"
    spline_per_side: int = 8
    print_level: int = 0
    hessian: str = "gauss-newton"
    acceptable_iter: int = 3
    screening: int = 128
    no_conformal_patch: bool = False
    conformal_loads: tuple[float, ...] = (10000.0,)
    conformal_pose_step: float = 0.5


@dataclass(frozen=True)
class WarmStart:
    """Primal point and multipliers of a solved NLP (``x``, ``lam_g``, ``lam_x``) for a neighbour's start."""

    x: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray


@dataclass(frozen=True)
class NLPResult:
    """Outcome of one Ipopt solve.

    Attributes
    ----------
    w : ndarray
        Scaled optimal variables.
    values : dict
        Unscaled variables by name.
    start : dict
        Unscaled start values by name.
    rrd, band : optimal targets
    roll0, z_w0 : float
        Centre roll [rad] and wheelset height [mm] at the optimum.
    terms, terms_start : dict
        Objective terms (unscaled, with the units of :data:`rpo.optimize.objectives.UNITS`).
    status : str
        Ipopt ``return_status``.
    success : bool
    iterations : int
    wall_time_s : float
    stats : dict
        Evaluation counts and times from ``solver.stats()``.
    max_violation : float
        Largest scaled constraint violation at the optimum.
    lam_g, lam_x : ndarray
        Multipliers (for warm starts).
    x_full : ndarray
        Full NLP vector (variables and transcription states).
    """

    w: np.ndarray
    values: dict[str, float]
    start: dict[str, float]
    rrd: RRDTarget
    band: BandTarget
    roll0: float
    z_w0: float
    terms: dict[str, float]
    terms_start: dict[str, float]
    status: str
    success: bool
    iterations: int
    wall_time_s: float
    stats: dict
    max_violation: float
    lam_g: np.ndarray = field(repr=False)
    lam_x: np.ndarray = field(repr=False)
    x_full: np.ndarray = field(repr=False)
    screening: dict = field(default_factory=dict)

    @property
    def warm_start(self) -> WarmStart:
        """The primal and dual point, to warm-start a neighbouring solve (picklable)."""
        return WarmStart(self.x_full, self.lam_g, self.lam_x)

    def to_dict(self) -> dict:
        """JSON-ready record (``nlp.json``)."""
        return {
            "status": self.status,
            "success": self.success,
            "iterations": self.iterations,
            "wall_time_s": self.wall_time_s,
            "start": self.start,
            "optimum": self.values,
            "objective_terms_start": self.terms_start,
            "objective_terms": self.terms,
            "max_constraint_violation": self.max_violation,
            "screening": self.screening,
            "ipopt_stats": self.stats,
        }


def _full(minus: ca.MX, plus: ca.MX) -> ca.MX:
    """Row over the whole grid, ``y_w`` increasing: the minus branch reversed (without its centre), then plus."""
    n = minus.shape[1]
    return ca.horzcat(minus[:, list(range(n - 1, 0, -1))], plus)


def flange_side_poses(t: np.ndarray, edge: float) -> tuple[list[int], int | None, float]:
    """The grid poses ``0 <= t <= edge`` (``t = ±y_w`` towards one rail's flange) and the edge pose between them.

    Returns ``(k, outer, a)``: the indices ``k`` of those poses, ordered by ``t`` (last the largest), and, when
    ``edge`` [mm] falls strictly between the grid poses ``k[-1]`` and the next one, that one's index ``outer``
    and the interpolation weight ``a = (edge - t[k[-1]]) / (t[outer] - t[k[-1]])`` (else ``None``, 0). The
    splice traces on a finer grid than the NLP's and keeps the wheels of ``|y_w| <= edge`` clear exactly
    (:func:`rpo.design.splice.cleared_range`); the gap of its edge pose is, to second order in the grid step,
    the linear interpolation of the gaps of the two grid poses around it.
    """
    inside = np.flatnonzero((t >= 0.0) & (t <= edge + 1e-9))
    k = inside[np.argsort(t[inside])].tolist()
    beyond = np.flatnonzero(t > edge + 1e-9)
    if not beyond.size or abs(t[k[-1]] - edge) <= 1e-9:
        return k, None, 0.0
    outer = int(beyond[np.argmin(t[beyond])])
    return k, outer, float((edge - t[k[-1]]) / (t[outer] - t[k[-1]]))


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
        band (:meth:`_cut_rows`).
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
        gauge face at that widening (:meth:`_gauge_rows`).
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
        #: the start band's middle on each rail (rail frame) [mm]: the cut-depth rows' stock points gauge-ward
        #: of it count the flange-side poses, the others the field-side ones (:meth:`_cut_rows`)
        self._band_middle = {
            side: 0.5 * float(np.min(start.data[f"y_rail_{side}"]) + np.max(start.data[f"y_rail_{side}"]))
            for side in SIDES
        }
        self._normal_gaps: dict[str, ca.Function] = {}
        self._start = start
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
        terms, cons = self._terms_and_constraints(outs, w, tau, load, p_ref, max_removal, conicity_window)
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
        #: the lower bounds of the current solve (:meth:`solve` relaxes f_rrd's epigraph rows where it is idle)
        self._lbg_now = lbg
        #: f_rrd's epigraph: its rows and its variables (after the design variables and node states)
        self._epigraph_rows = np.array([i for i, b in enumerate(self.row_blocks) if b == "rrd_epigraph"])
        self._tau_slice = slice(self.n_w + self.n_nodes, self.n_w + self.n_nodes + tau.numel())
        lbw, ubw = dv.bounds()
        self.lbx = np.concatenate([lbw, lbx_extra, np.zeros(tau.numel())])
        self.ubx = np.concatenate([ubw, ubx_extra, np.full(tau.numel(), np.inf)])
        self.x_extra_start = x0_extra
        self.terms_f = ca.Function("objective_terms", [x_all], [scaled])
        #: Eq. 13 of ΔR* itself (smooth |·|), the reported f_rrd (the NLP's epigraph sum only bounds it)
        self.rrd_error_f = ca.Function("rrd_error", [x_all], [self._rrd_error])
        #: the tightest epigraph of the design variables (τ_i = |ΔR*_i - ΔR_req,i| / RRD_TAU_UNIT)
        self._tau_f = ca.Function("rrd_epigraph_of", [w], [ca.fabs(self._rrd_deviation) / RRD_TAU_UNIT])
        # objective and constraints in one Function (one trace, no derivatives) for the screening
        self.fg_f = ca.Function("objective_constraints", [x_all, ca.vertcat(weights, eps)], [f, g])
        self.g_f = ca.Function("constraints", [x_all, ca.vertcat(weights, eps)], [g])
        self.stress_f = ca.Function("stress_rows", [x_all], [self._stress_rows])
        #: CONFORMAL_FACTOR x the patch width over its limit per (side, load) row and pose (no_conformal_patch)
        self.patch_ratio_f = (
            ca.Function("patch_ratios", [x_all], [self._patch_ratios]) if settings.no_conformal_patch else None
        )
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
        self._p_now = np.zeros(2 * len(TERMS))
        self._best = BestIterate("best_iterate", self.lbx.size, lbg.size, 2 * len(TERMS), self._is_feasible)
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
                conformity = (self._conformity_residuals, weights[ic], self.row_blocks.index("epsilon") + ic)
                opts["hess_lag"] = self._hessian(
                    x_all, pw, ca.dot(weights, rest), g_rest, curved, g.numel(), conformity
                )
            else:
                g_curved = ca.vertcat(*[v for _, v in kept])
                opts["hess_lag"] = self._reduced_hessian(x_all, pw, f, g_curved, curved, g.numel(), eq)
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

    def _is_feasible(self, x: np.ndarray) -> bool:
        """Constraints met at ``x`` within 1e-6 (scaled rows; the NLP parameters of the current solve)."""
        g = np.array(self.g_f(x, self._p_now)).ravel()
        return bool(np.all(np.isfinite(g)) and np.all(g >= self._lbg_now - 1e-6) and np.all(g <= self.ubg + 1e-6))

    def _hessian(
        self,
        x: ca.MX,
        p: ca.MX,
        f: ca.MX,
        g: ca.MX,
        curved: list[int],
        ng: int,
        conformity: tuple[ca.MX, ca.MX, int],
    ) -> ca.Function:
        """Generalised Gauss-Newton Hessian of the Lagrangian, damped: ``σ (∇²f + d I) + Σ λ_i ∇²g_i + c 2 JᵣᵀJᵣ``.

        The trace's second derivatives are zero (:class:`rpo.optimize.transcription.SharedJacobian`), so
        ``∇²`` is exact on the explicit functions of the trace only. Directions that no term curves (a band
        parameter the objective hardly sees) would give Ipopt steps of 10^3-10^4 cut by the fraction-to-the-
        boundary rule and line searches lost in IDAS's noise (measured on the flagship): the damping bounds
        them (``d`` = :data:`HESSIAN_DAMPING`); it changes the steps, not the KKT point. ``g`` holds the rows
        ``curved`` of the ``ng`` constraints; the others enter Ipopt by their Jacobian alone.

        ``f`` and ``g`` leave out ``f_conformity = |r|²``: it enters by its Gauss-Newton form ``2 JᵣᵀJᵣ`` (``Jᵣ``
        the residuals' Jacobian, exact where ``r = 0``, i.e. wherever the clearance holds) with the coefficient
        ``c = σ w + λ_ε`` (``conformity``: the residuals ``r``, its weight in ``p`` and the row of its ε bound).
        Its exact second derivatives, forward-over-reverse sweeps through every pose-point gap, took half of the
        Hessian's time (0.19 of 0.38 s on the flagship; 2 JᵣᵀJᵣ: forward sweeps only, docs §7).
        """
        sigma = ca.MX.sym("lam_f")
        lam = ca.MX.sym("lam_g", ng)
        lag = sigma * f + ca.dot(lam[curved], g)
        residuals, weight, eps_row = conformity
        jr = ca.jacobian(residuals, x)
        gn = 2.0 * (sigma * weight + lam[eps_row]) / SCALES["f_conformity"] * ca.mtimes(jr.T, jr)
        h = ca.hessian(lag, x)[0] + gn + sigma * HESSIAN_DAMPING * ca.MX.eye(x.numel())
        return ca.Function(
            "nlp_hess_l", [x, p, sigma, lam], [ca.triu(h)], ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"]
        )

    def _reduced_hessian(
        self, x: ca.MX, p: ca.MX, f: ca.MX, g: ca.MX, curved: list[int], ng: int, eq: ca.MX
    ) -> ca.Function:
        """Collocation: the exact Hessian of the Lagrangian on the transcription's null space, in the design block.

        With ``E(w, X) = 0`` the transcription (node states ``X``), the directions that keep it are
        ``T = [I; −E_X⁻¹ E_w]`` (the node states' sensitivities to the design variables ``w``, one sparse solve).
        The ``n_w × n_w`` matrix ``Tᵀ ∇²L T`` (``L = σ f + λᵀ g`` with the transcription's multipliers: the exact
        reduced Hessian, ``n_w`` Hessian-vector products) is put in the ``w`` block and zeros elsewhere:
        ``M = [I 0]`` satisfies ``M T = I``, so on every direction ``T δw`` Ipopt's model has the exact curvature
        ``δwᵀ Tᵀ∇²L T δw``. The full Hessian of the node states is dense (KS aggregates and the conformity pairs
        couple every node): formed by CasADi it took 6.4 s per evaluation on ``lma_cn60_worn_tread`` at 0.25 mm
        against 0.5 s for this one (docs/optimization.md §5). Not damped: the shooting Hessian's damping is for
        line searches lost in IDAS's noise, which collocation has not (with the damping, the same solve converged
        linearly, 3.5 % per iteration; measured). As in :meth:`_hessian`, ``g`` holds the rows ``curved`` of the
        ``ng`` constraints (the transcription among them).
        """
        sigma = ca.MX.sym("lam_f")
        lam = ca.MX.sym("lam_g", ng)
        lag = sigma * f + ca.dot(lam[curved], g)
        n_w, n_x = self.n_w, self.n_w + self.n_nodes
        a = ca.jacobian(eq, x)
        # f_rrd's epigraph variables (after the node states) enter f and g linearly: no curvature, T leaves them
        t = ca.vertcat(ca.MX.eye(n_w), -ca.solve(a[:, n_w:n_x], a[:, :n_w], "csparse"), ca.MX(x.numel() - n_x, n_w))
        h = ca.mtimes(t.T, ca.jtimes(ca.gradient(lag, x), x, t))
        h = 0.5 * (h + h.T)
        full = ca.diagcat(h, ca.MX(x.numel() - n_w, x.numel() - n_w))
        return ca.Function(
            "nlp_hess_l", [x, p, sigma, lam], [ca.triu(full)], ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"]
        )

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

    def _terms_and_constraints(self, o, w, tau, load, p_ref, max_removal, window):
        dv, y = self.variables, self.y_full
        inside = np.abs(y) <= self.y_end + 1e-9
        ins = np.flatnonzero(inside).tolist()
        lay = self.dae.layout
        # the ΔR* parameters of the DAE (the rrd group of both branches' p) are explicit in w
        p_rrd = dv.rrd_params(w)
        ys, ps = ca.SX.sym("y"), ca.SX.sym("p", lay.groups["rrd"].stop - lay.groups["rrd"].start)
        rrd_fun = ca.Function("rrd_target", [ys, ps], [dv.rrd.expression(ys, ps)])
        dr = rrd_fun.map(len(ins))(ca.DM(y[ins]).T, ca.repmat(p_rrd, 1, len(ins)))
        required = self.required.evaluate(y[ins])
        # f_rrd by its epigraph (rpo.optimize.objectives.rrd_error_weights): |ΔR* - ΔR_req| <= τ RRD_TAU_UNIT
        self._rrd_deviation = (dr - ca.DM(required).T).T
        self._rrd_error = rrd_error_term(dr, required, y[ins])
        terms = {"f_rrd": RRD_TAU_UNIT * ca.dot(ca.DM(rrd_error_weights(required, y[ins])), tau)}
        dev = self._rrd_deviation / RRD_TAU_UNIT
        cons: dict[str, tuple[ca.MX, float, float]] = {"rrd_epigraph": (ca.vertcat(tau - dev, tau + dev), 0.0, np.inf)}
        lam = harmonic_conicity(rrd_fun, p_rrd, np.asarray(self.settings.amplitudes))
        terms["f_conicity"] = conicity_window_term(lam, window)
        # stress rows: Hertz p0 at the load (p0 ∝ Q^(1/3): the unit-load rows times Q^(1/3))
        rows = ca.vertcat(o["p_hertz_left"][:, ins].T, o["p_hertz_right"][:, ins].T) * load ** (1 / 3) / p_ref
        self._stress_rows = rows
        # smooth maximum (KS, over-estimates the largest by at most log(n)/ρ = 6 % for ρ = 100)
        terms["f_stress"] = -ks_min(-rows, 100.0)
        # removal after the least-removal translation (what design_rails does: the design is lowered
        # until it touches the stock): g_j - min g, the min smoothed (KS, ρ = 1000/mm, bias <= 7 µm);
        # a vertical translation of the design is exact in mode "both" (its 1:40 lateral part is
        # below 0.025 x slope x shift), so z_w0 needs no variable
        raw = {}
        for side in SIDES:
            stock = profile_spline(self.pair.rail(side), f"stock_{side}")
            raw[side] = stock.map(y.size)(o[f"y_rail_{side}"]) - o[f"z_rail_{side}"]
        shift = ks_min(ca.vertcat(raw["left"].T, raw["right"].T), 1000.0)
        area = 0
        removal_rows = []
        for side in SIDES:
            g = raw[side] - shift
            u = o[f"y_rail_{side}"]
            removal_rows.append(g.T)
            gi, ui = g[:, ins], u[:, ins]
            du = ui[:, 1:] - ui[:, :-1]
            area = area + ca.fabs(ca.mtimes(0.5 * (gi[:, 1:] + gi[:, :-1]), du.T))
        terms["f_removal"] = area
        ts = TraceSymbols(o, shift)
        if self.max_gauge_widening is not None:
            cons["gauge_widening"] = ts.ks_block("gauge_rows", self._gauge_rows(ts.o, y, ts.shift))
        cons["cut_depth"] = ts.ks_block("cut_rows", self._cut_rows(ts.o, y, ts.shift, max_removal))
        rem = ca.vertcat(*removal_rows)
        # the pointwise conditions enter as one Kreisselmeier-Steinhauser minimum per block and side
        # (KS <= min, so the aggregate is conservative by at most log(n) / ρ): a few rows instead of
        # thousands keep Ipopt's interior point (L-BFGS) from being held by their barrier terms
        cons["removal_max"] = ks_block([(max_removal - rem) / 0.01])
        convex = ca.vertcat(-o["dtheta_left"][:, ins].T, o["dtheta_right"][:, ins].T)
        # monotone travel over the whole traced range: a fold in the margin breaks the splice (monotone_check)
        travel = ca.vertcat(o["du_left"].T, -o["du_right"].T)
        m = len(ins)
        mt = y.size
        # convexity inside the design range (the margin only feeds the splice)
        cons["convex"] = ks_block([convex[:m] / 1e-3 + 1.0, convex[m:] / 1e-3 + 1.0])
        cons["travel"] = ks_block([travel[:mt] / 0.1, travel[mt:] / 0.1])
        for side in SIDES:
            lo, hi = self.wheel_range.of(side)
            q = o[f"y_wheel_{side}"].T
            cons[f"wheel_range_{side}"] = ks_block([q - lo, hi - q])
        if hasattr(dv.rrd, "conicity"):
            vals = dv.values(w)
            ye = float(dv.rrd.y_end)
            cons["rrd_monotone"] = (
                ca.vertcat(vals["rrd.delta_r_end"], vals["rrd.delta_r_end_negative"]) - 2 * vals["rrd.conicity"] * ye,
                1e-3,
                np.inf,
            )
        if dv.spline_map is not None:
            # B-spline ΔR*: non-decreasing coefficients (then ΔR* is non-decreasing), rows in 0.01 mm
            c = dv.rrd_params(w)
            cons["rrd_monotone"] = ((c[1:] - c[:-1]) / 0.01, 0.0, np.inf)
        vals = dv.values(w)
        if "band.rate" in vals and "band.travel" in vals:
            # the follow band's travel is monotone only up to 2 rate y_end (rpo.design.targets.FollowBand)
            ye = float(dv.band.y_end)
            cons["band_monotone"] = (2 * vals["band.rate"] * ye - vals["band.travel"], 1e-3, np.inf)
        if self.settings.no_conformal_patch:
            rows, ratios = self._patch_rows(ts.o, y, load, ts.shift)
            cons["conformal_patch"] = ts.ks_block("patch_rows", rows)
            self._patch_ratios = ts.call("patch_ratio_rows", ratios)
        clearance = self._clearance(o, y)
        # clearance/conformity as a smooth objective term: (1/K) Σ_kj max(-h_kj, 0)², h in units of δ
        n_poses = len([k for k in range(0, y.size) if abs(y[k]) <= self.y_end + 1e-9])
        #: f_conformity = |r|² (the shooting Hessian takes its Gauss-Newton form 2 JᵣᵀJᵣ, :meth:`_hessian`)
        self._conformity_residuals = smooth_pos(-clearance, 1e-3) / np.sqrt(max(n_poses, 1))
        terms["f_conformity"] = ca.sumsqr(self._conformity_residuals)
        return terms, cons

    def _gauge_rows(self, o, y, shift) -> list[ca.MX]:
        """Gauge widening within its limit: the wheels the splice keeps clear clear the stock's gauge face there.

        ``rpo.design.pipeline.gauge_widening`` measures the new gauge point at the track's gauge depth below the
        stock's top (canted frame). The splice cuts the gauge face back where a wheel of the design range or of
        ``RESERVE`` beyond it (:func:`rpo.design.splice.cleared_range`; not the rest of the tracing margin)
        would come within ``clearance`` of it, so the widening stays within ``W`` only if every such
        flange-side pose (``0 <= y_w`` for the left rail, ``y_w <= 0`` for the right) keeps ``clearance`` above
        the point ``W`` field-ward of the stock's gauge point, the design lifted by the least-removal ``shift``
        as in the removal rows. A necessary condition (the splice's convex join may cut a little more); rows in
        0.01 mm.
        """
        cs = contact_state(self.dae, self.geometry)
        track = self.pair.track
        cant = 0.0 if self.pair.placement == "assembled" else track.cant
        c, sn = np.cos(cant), np.sin(cant)
        lo, hi = cleared_range((-self.y_end, self.y_end))
        rows = []
        for side, sigma, edge in zip(SIDES, (1.0, -1.0), (hi, -lo), strict=True):
            yg, top = gauge_point(self.pair.rail(side), cant, track.gauge_depth)
            yc, zc = yg - self.max_gauge_widening + GAUGE_MARGIN, top - track.gauge_depth
            pu, pz = yc * c - zc * sn, yc * sn + zc * c
            k, outer, a = flange_side_poses(sigma * y, edge)
            poses = k + ([outer] if outer is not None else [])
            n = len(poses)
            gap = cs.gap[side].map(n)(
                ca.DM.ones(1, n) * pu,
                ca.DM.ones(1, n) * pz,
                ca.DM(y[poses]).T,
                o["roll"][:, poses],
                o["z_w"][:, poses] + shift,
                ca.repmat(o["p_plus"], 1, n),
            )
            if outer is not None:
                # the pose at the edge itself, between the grid poses k[-1] and outer: the gap interpolated
                gap = ca.horzcat(gap[:, : len(k)], (1.0 - a) * gap[:, len(k) - 1] + a * gap[:, len(k)])
            rows.append(((gap - self.clearance) / 0.01).T)
        return rows

    def _cut_rows(self, o, y, shift, max_removal: float) -> list[ca.MX]:
        """Removal beyond the band within its limit: no cleared wheel dips deeper than ``max_removal`` into the stock.

        Beyond the band the splice follows the lowest wheel surface of the poses it keeps clear (the design range and
        ``RESERVE`` beyond it, :func:`rpo.design.splice.cleared_range`) lowered by the clearance ``c`` (ramped in from 0
        at the band end); its rope, smooth join and rounding only cut more. So the new rail lies under every such wheel
        lowered by ``c``, and the goal ``grinding.max_removal`` (the depth along the new surface's normal,
        ``normal_removal``) is broken if one of them passes below a point ``Q_j = P_j - M n_j`` (a stock point ``P_j``
        moved ``M = max_removal`` inward along the stock's normal): the disk of radius ``M`` around ``Q_j`` lies in the
        stock where its convex radius is ``>= M`` (worn CN60: >= 12 mm), and so does every disk of radius ``M`` below
        it, so the new rail there is more than ``M`` deep along any direction. A necessary condition; the vertical depth
        is not (7.6 mm vertically on the flagship's gauge face for 2.8 mm normal). Rows ``(gap_kj - c_j) / |∇gap_kj|``
        in 0.01 mm: ``cs.gap`` of pose ``k`` at ``Q_j``, the design translated as the splice does (the least-removal
        ``shift``, then ``BLEND`` under the stock), divided by its gradient in the rail point (the normal distance to
        the lowered wheel to first order, sign exact). ``c_j = c S(d_j / L)``: ``S`` the splice's cubic smoothstep,
        ``d_j`` the distance of ``P_j`` beyond the traced band's end, ``L`` the shortest ramp of ``TRANSITIONS``
        (continuous as the band end moves; where the splice chose a longer ramp, the rows ask up to ``c`` more within
        it). ``M`` is taken :data:`CUT_MARGIN` inside the limit. The gauge face is cut for the flange-side poses (``σ
        y_w >= 0``), the field shoulder for the others: the stock points gauge-ward of the start band's middle count the
        flange-side poses, the others the field-side ones; each point the pose closest to it at the start (the edge pose
        interpolated on the grid as in :meth:`_gauge_rows`) and the poses ``pose_step`` either side of it.
        """
        s = self.settings
        stride = max(int(round(s.pose_step / s.step)), 1)
        lo, hi = cleared_range((-self.y_end, self.y_end))
        start = self._start
        # the splice's wheels: the design translated by least_removal_shift, BLEND under the stock
        lift = shift - BLEND / np.cos(max(abs(self.geometry.rail_placement(sd).cant) for sd in SIDES))
        rows = []
        for side, sigma in zip(SIDES, (1.0, -1.0), strict=True):
            stock = self.pair.rail(side)
            u = np.arange(stock.y_min + CUT_POINT_STEP, stock.y_max, CUT_POINT_STEP)
            f, slope = stock.height(u), stock.slope(u)
            k = 1.0 / np.sqrt(1.0 + slope * slope)
            depth = max_removal - CUT_MARGIN
            qu, qz = u + depth * slope * k, f - depth * k  # P - M n, n = (-z', 1) k
            keep = (qu > stock.y_min) & (qu < stock.y_max)
            u, qu, qz = u[keep], qu[keep], qz[keep]
            ur = o[f"y_rail_{side}"]
            # the traced band's ends: the gauge end at the flange-side extreme pose, the field end at the other
            u_gauge, u_field = (ur[:, -1], ur[:, 0]) if sigma > 0 else (ur[:, 0], ur[:, -1])
            d = ca.fmax(ca.DM(u) - u_gauge, u_field - ca.DM(u))
            tt = ca.fmin(ca.fmax(d / TRANSITIONS[0], 0.0), 1.0)
            clear = self.clearance * tt * tt * (3.0 - 2.0 * tt)  # the splice's ramp (smoothstep), per point
            distance = self._normal_gap(side)
            middle = self._band_middle[side]
            for t, edge, pts in ((sigma * y, hi, u >= middle), (-sigma * y, -lo, u < middle)):
                pts = np.flatnonzero(pts)
                k_in, outer, a = flange_side_poses(t, edge)
                poses = k_in + ([outer] if outer is not None else [])
                # the start design's distances: each point takes the pose whose wheel is closest to it there,
                # and the poses pose_step either side (the lowest wheel moves with the design)
                jj, kk = np.repeat(pts, len(poses)), np.tile(poses, pts.size)
                near, norm = distance.map(kk.size)(
                    qu[jj][None, :],
                    qz[jj][None, :],
                    y[kk][None, :],
                    np.interp(y[kk], start.y_w, start.roll)[None, :],
                    np.interp(y[kk], start.y_w, start.z_w)[None, :],
                    ca.repmat(ca.DM(start.p_plus), 1, kk.size),
                )
                near = (np.array(near) / np.array(norm)).reshape(pts.size, len(poses))
                if outer is not None:  # column len(k_in): the edge pose between the grid poses k_in[-1], outer
                    near[:, -1] = (1.0 - a) * near[:, -2] + a * near[:, -1]
                last = near.shape[1] - 1
                best = np.argmin(near, axis=1)
                around = np.clip(np.add.outer(best, (-stride, 0, stride)), 0, last)
                pick = np.unique(np.stack([np.repeat(np.arange(pts.size), 3), around.ravel()]), axis=1)
                pj, pi = pts[pick[0]], pick[1]
                edge_pick = (pi == last) & (outer is not None)
                # grid poses directly; the interpolated edge pose from its two grid poses (k_in[-1], outer)
                grid = np.array(poses)[np.minimum(pi, len(k_in) - 1)]
                kk = np.concatenate([grid, np.full(edge_pick.sum(), outer or 0, dtype=int)])
                jj = np.concatenate([pj, pj[edge_pick]])
                gap, norm = distance.map(kk.size)(
                    ca.DM(qu[jj]).T,
                    ca.DM(qz[jj]).T,
                    ca.DM(y[kk]).T,
                    o["roll"][:, kk.tolist()],
                    o["z_w"][:, kk.tolist()] + lift,
                    ca.repmat(o["p_plus"], 1, kk.size),
                )
                n = pj.size
                dist = (gap - clear[jj.tolist()].T) / norm
                w_edge = np.where(edge_pick, 1.0 - a, 1.0)
                pick_dist = dist[:, :n] * ca.DM(w_edge).T
                if edge_pick.any():
                    at = np.flatnonzero(edge_pick).tolist()
                    pick_dist[:, at] = pick_dist[:, at] + a * dist[:, n:]
                rows.append(pick_dist.T / 0.01)
        return rows

    def _normal_gap(self, side: str) -> ca.Function:
        """``cs.gap`` and the norm of its gradient in the rail point ``(u, z_rail)`` [mm, -].

        ``(gap - c) / norm`` is, to first order in ``gap - c``, the distance from the rail point to the wheel
        surface lowered by ``c`` (vertically), along its normal (the vertical gap on a steep gauge face is
        ``sqrt(1 + slope²)`` times larger); its sign is that of ``gap - c``.
        """
        if side not in self._normal_gaps:
            gap = contact_state(self.dae, self.geometry).gap[side]
            args = [ca.SX.sym(n, *gap.size_in(i)) for i, n in enumerate(gap.name_in())]
            g = gap(*args)
            norm = ca.norm_2(ca.jacobian(g, ca.vertcat(args[0], args[1])))
            self._normal_gaps[side] = ca.Function(
                f"normal_gap_{side}", args, [g, norm], gap.name_in(), ["gap", "gradient_norm"]
            )
        return self._normal_gaps[side]

    def _patch_rows(self, o, y, load: float, shift: ca.MX) -> tuple[list[ca.MX], ca.MX]:
        """Loaded patch width within the conformal limit at every design-range pose, side and load.

        :mod:`rpo.optimize.conformity`: the rail is sampled at every :data:`PATCH_TRACE_STRIDE`-th traced point
        and, beyond the traced ends, on the splice's rail (:data:`EXTENT_FACTOR` threshold half-widths, every
        :data:`PATCH_SAMPLE_STEP`): the smaller of the band end's tangent and the last cleared pose's wheel
        (:meth:`_cleared_pose`) lowered by the ramp (:func:`splice_drop`), under the stock; each pose's gap to the
        samples gives its patch width ``W`` at the normal force ``Q / cos γ``. Rows ``(W_t - W) / (0.05 W_t)``
        (one unit: 5 % of the limit), one KS block per side and load; and ``CONFORMAL_FACTOR × W / W_t`` (the
        verification's ``patch_width / hertz_width``) per (side, load) row and pose (``self.patch_ratio_f``).
        """
        s = self.settings
        cs = contact_state(self.dae, self.geometry)
        loads = sorted({float(load), *(float(q) for q in s.conformal_loads)})
        poses = [k for k in range(y.size) if abs(y[k]) <= self.y_end + 1e-9]
        poses = poses[:: max(int(round(s.conformal_pose_step / s.step)), 1)]
        K = len(poses)
        p = o["p_plus"]
        rows, ratios = [], []
        for side in SIDES:
            wheel = self.geometry.wheel(side)
            radius = self.geometry.wheel_placement(side).radius
            thr = {q: threshold_contact(q, radius) for q in loads}
            # 1.15: the normal force of a flange-root contact (cos 0.5 rad)
            extent = EXTENT_FACTOR * 0.5 * thr[loads[-1]].width * 1.15
            m = int(np.ceil(extent / PATCH_SAMPLE_STEP))
            probe = np.linspace(wheel.y_min, wheel.y_max, 4001)
            tip = float(probe[int(np.argmax(wheel.height(probe)))])
            u, zr = o[f"y_rail_{side}"], o[f"z_rail_{side}"]
            stock = profile_spline(self.pair.rail(side), f"stock_{side}")
            # traced in y_w order (the right rail's u decreases with y_w); both ends kept
            keep = sorted({*range(0, y.size, PATCH_TRACE_STRIDE), y.size - 1}, reverse=side == "right")
            u, zr = u[:, keep], zr[:, keep]
            ends = (0, y.size - 1) if side == "left" else (y.size - 1, 0)  # (low-u end, high-u end) poses
            u_end = {e: o[f"y_rail_{side}"][:, e] for e in ends}
            edge = {e: self._cleared_pose(o, y, side, float(np.sign(y[e]))) for e in ends}
            parts_u, parts_z = [], []
            for e, sign in zip(ends, (-1.0, 1.0), strict=True):
                steps = np.arange(1, m + 1) * PATCH_SAMPLE_STEP
                steps = steps[::-1] if sign < 0 else steps
                q = o[f"y_wheel_{side}"][:, e] + sign * ca.DM(steps).T
                q = ca.fmin(ca.fmax(q, wheel.y_min), tip)
                point = cs.wheel_point[side]
                vu, _ = point.map(m)(q, y[e], o["roll"][:, e], o["z_w"][:, e], ca.repmat(p, 1, m))
                # the rope starts at the band end along its tangent (the extreme traced wheel's at its contact)
                qe = o[f"y_wheel_{side}"][:, e]
                ua, za = point(qe - 0.05, y[e], o["roll"][:, e], o["z_w"][:, e], p)
                ub, zb = point(qe + 0.05, y[e], o["roll"][:, e], o["z_w"][:, e], p)
                tangent = o[f"z_rail_{side}"][:, e] + (zb - za) / (ub - ua) * (vu - u_end[e])
                # ... under the ceiling: the wheel of the last cleared pose (|y_w| = y_end + RESERVE, interpolated
                # between grid poses) lowered by the ramp, taken along the ramp's concave hull (splice_drop)
                cy, cstate, cq = edge[e]
                qc = q + (cq - qe)
                for _ in range(2):  # the wheel point of that pose above each sample (du/dq = 1 to 3e-2)
                    uc, zc = point.map(m)(qc, cy, cstate[0], cstate[1], ca.repmat(p, 1, m))
                    qc = qc - (uc - vu)
                uc, zc = point.map(m)(qc, cy, cstate[0], cstate[1], ca.repmat(p, 1, m))
                ceiling = zc - splice_drop(sign * (vu - u_end[e]), 2.0 * o[f"B_{side}"][:, e], self.clearance)
                vz = tangent - smooth_pos(tangent - ceiling, 1e-3)
                # the splice leaves the rail under the stock too (removal only): min(rope, stock), smooth
                above = vz - (stock.map(m)(vu) - shift)
                parts_u.append(vu)
                parts_z.append(vz - smooth_pos(above, 1e-3))
            U = ca.horzcat(parts_u[0], u, parts_u[1])
            Z = ca.horzcat(parts_z[0], zr, parts_z[1])
            J = U.shape[1]
            du = U[:, 1:] - U[:, :-1]
            length = ca.fmax(0.5 * (ca.horzcat(du, 0) + ca.horzcat(0, du)), 0.0)
            pk = [k for k in poses for _ in range(J)]
            gap = cs.gap[side].map(K * J)(
                ca.repmat(U, 1, K),
                ca.repmat(Z, 1, K),
                ca.DM(y[pk]).T,
                o["roll"][:, pk],
                o["z_w"][:, pk],
                ca.repmat(p, 1, K * J),
            )
            cg = ca.cos(o[f"gamma_{side}"][:, poses])
            gap_n = smooth_pos(gap, 1e-4) * ca.kron(cg, ca.DM.ones(1, J))
            len_n = ca.repmat(length, 1, K) / ca.kron(cg, ca.DM.ones(1, J))
            width_f = patch_width_function(J).map(K)
            for q in loads:
                wt, d0, area = thr[q].scaled(q / cg)
                W = width_f(gap_n, len_n, d0, area)
                rows.append(((wt - W) / (0.05 * wt)).T)
                ratios.append(CONFORMAL_FACTOR * W / wt)
        self.patch_loads = loads
        self.patch_poses = y[poses]
        return rows, ca.vertcat(*ratios)

    def _cleared_pose(self, o, y, side: str, sigma: float) -> tuple:
        """The last pose the splice keeps clear on the ``sigma`` side, ``y_w = sigma (y_end + RESERVE)``:
        ``(y_w, (roll, z_w), y_wheel)``, interpolated linearly between the grid poses around it."""
        edge = cleared_range((-self.y_end, self.y_end))[1]
        k, outer, a = flange_side_poses(sigma * y, edge)
        i = k[-1]
        if outer is None:
            return float(y[i]), (o["roll"][:, i], o["z_w"][:, i]), o[f"y_wheel_{side}"][:, i]

        def at(v):
            return (1 - a) * v[:, i] + a * v[:, outer]

        return sigma * edge, (at(o["roll"]), at(o["z_w"])), at(o[f"y_wheel_{side}"])

    def _clearance(self, o, y) -> ca.MX:
        s = self.settings
        d, delta = s.conformity_distance, s.conformity_gap
        cs = contact_state(self.dae, self.geometry)
        poses = [k for k in range(y.size) if abs(y[k]) <= self.y_end + 1e-9]
        poses = poses[:: max(int(round(s.pose_step / s.step)), 1)]
        points = [j for j in range(0, y.size, max(int(round(s.point_step / s.step)), 1)) if abs(y[j]) <= self.y_end]
        rows = []
        pk, pj = [], []
        for k in poses:
            for j in points:
                if j != k:
                    pk.append(k)
                    pj.append(j)
        n = len(pk)
        p = o["p_plus"]
        for side in SIDES:
            u, zr = o[f"y_rail_{side}"], o[f"z_rail_{side}"]
            gap = cs.gap[side].map(n)(
                u[:, pj], zr[:, pj], ca.DM(y[pk]).T, o["roll"][:, pk], o["z_w"][:, pk], ca.repmat(p, 1, n)
            )
            du = u[:, pj] - u[:, pk]
            need = delta * (1 - ca.exp(-((du / d) ** 2)))
            rows.append(((gap - need) / delta).T)
        return ca.vertcat(*rows)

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
        reached from the neighbour's optimum is recorded as infeasible rather than re-solved twice).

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
        self._lbg_now = lbg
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
            self._p_now = args["p"]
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
            if closest is None or viol < closest[0]:
                closest = (viol, x, g, sol, st, messages)
            if viol <= 1e-4:
                break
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
        ok = bool(st.get("success", False)) or st.get("return_status") in (
            "Solve_Succeeded",
            "Solved_To_Acceptable_Level",
        )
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
