"""The equations of motion of :class:`~rpo.dynamics.model.DynamicsModel` as a CasADi expression, integrated by
CVODES (BDF, Newton iterations on the exact Jacobian).

:class:`~rpo.dynamics.model.DynamicsModel` evaluates the model with numpy: about 300 array operations a call,
whose per-call overhead, not their arithmetic, is the cost (``docs/dynamics.md``, section 6).  Here the same
equations are one CasADi SX expression of the state and time: the track's design alignment and its quintic
irregularity polynomials, the contact field's tables (:class:`~rpo.dynamics.tables.ContactField`: the interval
along ``x`` found as the numpy lookup finds it, linear in ``y_w`` by CasADi's interpolant, the same to rounding),
the two passes of load transfer and the saturated creep forces.  CasADi's virtual machine evaluates it, CVODES
integrates it with its exact Jacobian (reverse-mode differentiation), and the numpy model stays the reference and
gives the outputs (:func:`rpo.dynamics.simulate._histories`); ``tests/test_dynamics_compiled.py`` holds the two
to 1e-9.  The equations are written twice on purpose: a change to one is a change to the other, and that test
fails until both agree.

Two guards differ from the numpy model by less than 1e-100 in value, so that the Jacobian stays finite where
a patch carries no load (``N^(1/3)`` at 0) or has no creepage (``|F|`` at 0).  Beyond the tabulated ``y_w``
the tables extrapolate linearly: a wheelset outside them is caught at the output samples after each
integration interval (the numpy model then raises its own message), not between two samples.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from rpo.contact.materials import GRAVITY
from rpo.dynamics.model import DynamicsModel
from rpo.dynamics.tables import COMMON_FIELDS, N_PATCHES, ContactField
from rpo.dynamics.track import TrackLayout
from rpo.dynamics.vehicle import Vehicle
from rpo.errors import SolveError

__all__ = ["CompiledField", "compiled_field", "compiled_rhs", "cvodes_passage"]

#: below every physical value: N^(1/3) and |F| are taken of the value plus this [N, N^2]
_TINY = 1e-300
_NQ0 = len(COMMON_FIELDS)  # the wheelset quantities precede the patch quantities in ContactField rows


def _interpolant(name: str, grid: list[np.ndarray], values: np.ndarray) -> ca.Function:
    """A CasADi linear interpolant on ``grid`` of ``values`` (..., m): CasADi's layout is the output index
    fastest, then the grid dimensions in their order, so ``values`` is in C order with the grid dimensions
    reversed.  A memoryview of the array crosses into CasADi without a copy in Python, 2.5 times faster than the
    array (measured: 10 million values in 0.7 s); a CasADi whose binding refuses it takes a list."""
    flat = np.ascontiguousarray(values, dtype=float).reshape(-1)
    grid = [np.asarray(g, dtype=float) for g in grid]
    try:
        return ca.interpolant(name, "linear", grid, memoryview(flat))
    except NotImplementedError:  # SWIG's "wrong number or type of arguments"
        return ca.interpolant(name, "linear", grid, flat.tolist())


def _linear(name: str, grid: np.ndarray, values: np.ndarray) -> ca.Function:
    """A CasADi linear interpolant on a 1-D ``grid`` of ``values`` (len(grid), m)."""
    return _interpolant(name, [grid], np.asarray(values, dtype=float).reshape(len(grid), -1))


def _integer_grid(name: str, values: np.ndarray) -> ca.Function:
    """Rows of ``values`` (n, m) by their index: evaluated at an integer ``i`` it returns row ``i`` exactly."""
    return _linear(name, np.arange(values.shape[0], dtype=float), values)


@dataclass(frozen=True)
class CompiledField:
    """A :class:`~rpo.dynamics.tables.ContactField` as CasADi interpolants (built once, shared by the passages
    over it): ``index`` maps ``x`` to the fractional node index, ``table`` gives both interval ends of every
    quantity at (``y_w``, interval), linear in ``y_w`` between the grid nodes."""

    field: ContactField
    index: ca.Function | None
    table: ca.Function
    nq: int

    def at(self, x: ca.SX, y: ca.SX) -> ca.SX:
        """All tabulated quantities at track position ``x`` and displacement ``y`` [mm] (an nq-vector), as
        :meth:`ContactField.at` (beyond the tabulated ``y_w`` the end intervals extrapolate)."""
        f = self.field
        if self.index is None:
            return self.table(y)
        idx = self.index(ca.fmin(ca.fmax(x, f.nodes[0]), f.nodes[-1]))
        k = ca.fmin(ca.floor(idx), f.data.shape[0] - 1)
        s = idx - k
        both = self.table(ca.vertcat(y, k) if f.data.shape[0] > 1 else y)
        return (1.0 - s) * both[: self.nq] + s * both[self.nq :]


def compiled_field(contact: ContactField) -> CompiledField:
    """Build the interpolants of a contact field (about 1 s for the 300 intervals of a switch panel)."""
    data = contact.data  # (intervals, y_w nodes, 2 ends, nq)
    K, n, _, nq = data.shape
    y = contact.y0 + contact.step * np.arange(n)
    if len(contact.sections) == 1:
        return CompiledField(contact, None, _linear("contact_plain", y, data[0, :, 0, :]), nq)
    values = data.reshape(K, n, 2 * nq)  # end-major: end 0's quantities, then end 1's
    if K == 1:  # two stations, one interval: a lookup in y_w alone (an interpolant needs two grid points)
        table = _linear("contact_table", y, values[0])
    else:  # on (y_w, interval): the field's own layout, (interval, y_w, quantity) in C order
        table = _interpolant("contact_table", [y, np.arange(K, dtype=float)], values)
    index = _linear("contact_nodes", contact.nodes, np.arange(contact.nodes.size, dtype=float))
    return CompiledField(contact, index, table, nq)


class _Track:
    """A :class:`~rpo.dynamics.track.TrackLayout` in CasADi: the quantities of
    :class:`~rpo.dynamics.track.TrackState` at a symbolic position, as :func:`rpo.dynamics.track._state` gives
    them.  The design alignment's few segments are chosen by comparisons (no lookup: a lookup costs the
    Jacobian a call per direction), the irregularity polynomials by an integer-indexed lookup."""

    def __init__(self, layout: TrackLayout) -> None:
        d = layout._d
        self.xn = layout.x_nodes
        dth = np.diff(layout.theta_nodes) / np.diff(self.xn)
        # per segment: start, curvature, its slope, heading, offset, cant, cant slope (constant past the end)
        self.design = np.stack(
            [self.xn, layout.kappa_nodes, d["dk"], d["h"], d["Y"], layout.theta_nodes, np.append(dth, 0.0)], axis=1
        )
        poly = d["poly"]  # (intervals, 6 powers, 2 quantities)
        self.npoly = poly.shape[0]
        self.poly = _integer_grid("track_irregularities", poly.reshape(self.npoly, -1))
        self.x0, self.step = d["x0"], d["step"]

    def _segment(self, x: ca.SX) -> list[ca.SX]:
        """The design rows of the segment holding ``x`` (the first before it, the last beyond)."""
        row = [ca.SX(v) for v in self.design[0]]
        for j in range(1, self.xn.size):
            after = x >= float(self.xn[j])
            row = [ca.if_else(after, float(v), r) for v, r in zip(self.design[j], row, strict=True)]
        return row

    def at(self, x: ca.SX) -> dict[str, ca.SX]:
        """Track quantities at ``x`` [mm]: the fields of :class:`~rpo.dynamics.track.TrackState`."""
        xs, k, dk, h, Y, th, dth = self._segment(x)
        s = x - xs
        slope = dk * (x >= float(self.xn[0]))
        u = ca.fmin(ca.fmax((x - self.x0) / self.step, 0.0), self.npoly - 1e-9)
        i = ca.floor(u)
        t = u - i
        c = self.poly(i)  # powers p = 0..5 of quantity q at 2 p + q
        val, der = [], []
        for q in range(2):
            c0, c1, c2, c3, c4, c5 = (c[2 * p + q] for p in range(6))
            val.append(((((c5 * t + c4) * t + c3) * t + c2) * t + c1) * t + c0)
            der.append(((((5 * c5 * t + 4 * c4) * t + 3 * c3) * t + 2 * c2) * t + c1) / self.step)
        return {
            "kappa": k + slope * s,
            "dkappa": slope * (x < float(self.xn[-1])),
            "theta": th + dth * (ca.fmin(ca.fmax(x, float(self.xn[0])), float(self.xn[-1])) - xs),
            "alignment": val[0],
            "dalignment": der[0],
            "cross_level": val[1],
            "dcross_level": der[1],
            "heading": h + k * s + 0.5 * slope * s**2,
            "offset": Y + h * s + 0.5 * k * s**2 + slope * s**3 / 6.0,
        }


def _chord(near: dict, far: dict, ell: float, V: float) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """:func:`rpo.dynamics.track.chord`: heading, offset and their rates of ``far`` seen from ``near``."""
    heading = far["heading"] - near["heading"]
    return (
        heading,
        far["offset"] - near["offset"] - ell * near["heading"],
        V * (far["kappa"] - near["kappa"]),
        V * (heading - ell * near["kappa"]),
    )


def _bump_stop(v: Vehicle, d: ca.SX) -> ca.SX:
    """:meth:`Vehicle.bump_stop_force` at the deflection ``d`` [mm]."""
    if v.bump_stiffness <= 0.0 and v.bump_stiffness_cubic <= 0.0:
        return ca.SX(0.0)
    c = ca.fmax(ca.fabs(d) - v.bump_clearance, 0.0)
    return ca.sign(d) * c * (v.bump_stiffness + v.bump_stiffness_cubic * c * c)


def _damper_velocity(v: Vehicle, f: ca.SX) -> ca.SX:
    """:meth:`Vehicle.yaw_damper_velocity` at the force ``f`` [N]."""
    c1, fb, c2 = v.yaw_damper_damping, v.yaw_damper_blowoff, v.yaw_damper_damping_blown
    if not np.isfinite(fb):
        return f / c1
    a = ca.fabs(f)
    return ca.sign(f) * ca.if_else(a <= fb, a / c1, fb / c1 + (a - fb) / c2)


def _damper_force(v: Vehicle, vel: ca.SX) -> ca.SX:
    """:meth:`Vehicle.yaw_damper_force` at the stroke rate ``vel`` [mm/s]."""
    c1, fb, c2 = v.yaw_damper_damping, v.yaw_damper_blowoff, v.yaw_damper_damping_blown
    if not np.isfinite(fb):
        return c1 * vel
    vb = fb / c1
    a = ca.fabs(vel)
    return ca.sign(vel) * ca.if_else(a <= vb, c1 * a, fb + c2 * (a - vb))


def compiled_rhs(model: DynamicsModel, field: CompiledField | None = None) -> ca.Function:
    """``f(t, s) -> ds/dt`` of ``model`` (one passage: a :class:`ContactField` and a :class:`TrackLayout`,
    no vertical track) as a CasADi SX function; ``field``: the contact field's interpolants if already built.

    Raises
    ------
    ValueError
        The model is a batched stack or has a vertical track.
    """
    if not isinstance(model.contact, ContactField) or not isinstance(model.track, TrackLayout):
        raise ValueError("a compiled model integrates one passage (one contact field, one track layout)")
    if model.vertical is not None:
        raise ValueError("the compiled model has no vertical track; integrate it with RK45")
    cf = field if field is not None else compiled_field(model.contact)
    if cf.field is not model.contact:
        raise ValueError("the compiled contact field is not the model's")
    track = _Track(model.track)
    c, v = model._c, model.vehicle
    n, nw, nb, nz, nl = c["n"], c["nw"], c["nb"], c["nz"], c["nl"]
    V, g, mu, G = model.speed, GRAVITY, model.friction, model.shear_modulus
    t = ca.SX.sym("t")
    s = ca.SX.sym("s", model.n_state)
    q, qd, zs = s[:n], s[n : 2 * n], s[2 * n : 2 * n + nz]
    yt, vt = s[2 * n + nz : 2 * n + nz + nl], s[2 * n + nz + nl :]
    xc = model.x0 + V * t
    tr = [track.at(xc + float(xo)) for xo in c["x_all"][:, 0]]
    F = [ca.SX(0.0) for _ in range(n)]
    dz = [ca.SX(0.0) for _ in range(nz)]
    sign = ca.DM([[1.0] * N_PATCHES, [-1.0] * N_PATCHES])  # (side, slot)
    side = ca.DM([1.0, -1.0])

    def patches(C: ca.SX, f: int) -> ca.SX:
        """Patch quantity ``f`` as a (side, slot) matrix."""
        return ca.reshape(C[_NQ0 + 2 * N_PATCHES * f : _NQ0 + 2 * N_PATCHES * (f + 1)], N_PATCHES, 2).T

    # -- wheelsets' contact geometry and creepages (DynamicsModel._contact)
    geo = []
    for i in range(nw):
        tw = tr[i]
        y, psi = q[2 * i], q[2 * i + 1]
        vy, dpsi = qd[2 * i], qd[2 * i + 1]
        if nl:
            y, vy = y - yt[i], vy - vt[i]
        yr = y - tw["alignment"]
        vyr = vy - V * tw["dalignment"]
        psr = psi - tw["dalignment"]
        C = cf.at(xc + float(c["xw"][i]), yr)
        roll_t, droll, ddz = C[0], C[2], C[3]
        w, gam, r, lat, a1, b1 = (patches(C, f) for f in range(6))
        phi_w = roll_t + tw["cross_level"]
        dphi = droll * vyr + V * tw["dcross_level"]
        dpsi_abs = dpsi + V * tw["kappa"]
        cg, sg = ca.cos(gam), ca.sin(gam)
        r0 = 0.5 * ca.sum1(ca.sum2(w * r))
        rr = r / r0
        xi_x = 1.0 - rr - lat * dpsi_abs / V
        vy_c = vyr + r * dphi
        vz_c = ddz * vyr + dphi * lat
        xi_y = (vy_c * cg + sign * vz_c * sg) / V - rr * psr / cg
        spin = (-sign * sg + roll_t * cg) / r0 + dpsi_abs * cg / V
        coef = tuple(patches(C, f) for f in range(7, 11))
        geo.append((w, gam, cg, sg, r, lat, a1, b1, xi_x, xi_y, spin, coef, phi_w, dphi))
    # -- primary suspension
    Mp_w = [ca.SX(0.0) for _ in range(nw)]
    if nb:
        arm = model.radius - v.h_bogie
        Wp = c["Wp"]
        for i in range(nw):
            p = int(c["parent"][i])
            ib = 2 * nw + 3 * p
            ell = float(c["ell_p"][i, 0])
            ch_h, ch_o, _, ch_do = _chord(tr[nw + p], tr[i], ell, V)
            yb, pb, fb = q[ib], q[ib + 1], q[ib + 2]
            vyb, vpb, vfb = qd[ib], qd[ib + 1], qd[ib + 2]
            phi_w, dphi = geo[i][12], geo[i][13]
            dy = yb + ell * pb - arm * fb - ch_o - q[2 * i]
            ddy = vyb + ell * vpb - arm * vfb - ch_do - qd[2 * i]
            dps = pb - ch_h - q[2 * i + 1]
            Fp = 2.0 * (v.k_py * dy + v.c_py * ddy)
            Mp = 2.0 * v.k_px * v.primary_semi_span**2 * dps
            Mp_el = 2.0 * v.primary_semi_span**2 * (v.k_pz * (fb - phi_w) + v.c_pz * (vfb - dphi))
            Mp_w[i] = Mp_el - Wp * dy
            F[2 * i] += Fp
            F[2 * i + 1] += Mp
            F[ib] += -Fp
            F[ib + 1] += -Mp - ell * Fp
            F[ib + 2] += -Mp_el + arm * Fp - Wp * arm * fb
    # -- secondary suspension
    if nb:
        hs, Ws, d2 = v.h_secondary, c["Ws"], v.secondary_semi_span**2
        kc = n - 3
        if c["body"]:
            ycb, pcb, fcb = q[kc], q[kc + 1], q[kc + 2]
            vyc, vpc, vfc = qd[kc], qd[kc + 1], qd[kc + 2]
        else:
            ycb = pcb = fcb = vyc = vpc = vfc = 0.0
        tc = tr[nw + nb]
        for j in range(nb):
            ib = 2 * nw + 3 * j
            tb = tr[nw + j]
            ell = float(c["ell_s"][j, 0])
            ch_h, ch_o, ch_dh, ch_do = _chord(tc, tb, ell, V)
            yb, pb, fb = q[ib], q[ib + 1], q[ib + 2]
            vyb, vpb, vfb = qd[ib], qd[ib + 1], qd[ib + 2]
            dy = (ycb + ell * pcb - (hs - v.h_carbody) * fcb - ch_o) - (yb - (hs - v.h_bogie) * fb)
            ddy = (vyc + ell * vpc - (hs - v.h_carbody) * vfc - ch_do) - (vyb - (hs - v.h_bogie) * vfb)
            dps = pcb - ch_h - pb
            ddps = vpc - ch_dh - vpb
            Fs = 2.0 * (v.k_sy * dy + v.c_sy * ddy) + _bump_stop(v, dy)
            Ms = 2.0 * d2 * (v.k_sx * dps + v.c_yaw * ddps)
            if v.has_yaw_dampers:
                dd = v.yaw_damper_semi_span
                if nz:  # series stiffness: the stroke of the left damper is a state
                    Fd = v.yaw_damper_stiffness * (dd * dps - zs[j])
                    dz[j] = _damper_velocity(v, Fd)
                else:
                    Fd = _damper_force(v, dd * ddps)
                Ms = Ms + 2.0 * dd * Fd
            Mr = 2.0 * d2 * (v.k_sz * (fcb - fb) + v.c_sz * (vfc - vfb)) + v.anti_roll_stiffness * (fcb - fb)
            F[ib] += Fs - v.m_bogie * (V**2 * tb["kappa"] - g * tb["theta"])
            F[ib + 1] += Ms - v.iz_bogie * V**2 * tb["dkappa"]
            F[ib + 2] += Mr - (hs - v.h_bogie) * Fs - Ws * (dy - (hs - v.h_bogie) * fb)
            if c["body"]:
                F[kc] += -Fs
                F[kc + 1] += -Ms - ell * Fs
                F[kc + 2] += -Mr + (hs - v.h_carbody) * Fs + Ws * (v.h_carbody - hs) * fcb
        if c["body"]:
            F[kc] += -v.m_carbody * (V**2 * tc["kappa"] - g * tc["theta"])
            F[kc + 1] += -v.iz_carbody * V**2 * tc["dkappa"]
    # -- wheel-rail contact: loads, normal and creep forces, two passes
    Q0 = c["Q0"]
    dl_v = []
    for i in range(nw):
        w, gam, cg, sg, r, lat, a1, b1, xi_x, xi_y, spin, coef, _, _ = geo[i]
        tw = tr[i]
        arms = ca.sum2(w * lat)  # (2 sides)
        spacing = arms[0] - arms[1]
        offset = Q0 * (arms[0] + arms[1])
        mom = ca.SX(0.0)
        Ft = ca.SX.zeros(2, N_PATCHES)
        for _ in range(2):
            dQ = -(mom + Mp_w[i] + offset) / spacing
            Q = ca.fmax(Q0 + side * dQ, 0.0)
            N = ca.fmax((w * ca.repmat(Q, 1, N_PATCHES) - sign * Ft * sg) / cg, 0.0)
            cube = (N + _TINY) ** (1.0 / 3.0)
            fx, fy, mz = _creep(xi_x, xi_y, spin, N, a1 * cube, b1 * cube, mu, G, coef)
            Ft = fy
            FY = -sign * N * sg + fy * cg
            fy_sum = ca.sum1(ca.sum2(FY))
            mom = ca.sum1(ca.sum2(r * FY))
        mz_tot = ca.sum1(ca.sum2(-lat * fx + mz * cg))
        fy_tot = fy_sum - tw["cross_level"] * ca.sum1(Q)
        F[2 * i] += fy_tot - v.m_wheelset * (V**2 * tw["kappa"] - g * tw["theta"])
        F[2 * i + 1] += mz_tot - v.iz_wheelset * V**2 * tw["dkappa"]
        if nl:
            lt = model.lateral
            dl_v.append((-fy_tot - lt.stiffness * yt[i] - lt.damping * vt[i]) / lt.mass)
    mass = c["mass"]
    rate = ca.vertcat(qd, ca.vertcat(*[F[k] / mass[k] for k in range(n)]), *dz, vt if nl else ca.SX(0, 1), *dl_v)
    return ca.Function("rhs", [t, s], [rate], ["t", "s"], ["ds"])


def _creep(xi_x, xi_y, spin, N, a, b, mu: float, G: float, coef):
    """:func:`rpo.dynamics.creep.creep_forces` with Kalker's coefficients given, elementwise on SX."""
    c11, c22, c23, c33 = coef
    ab = a * b
    c3 = ab * ca.sqrt(ab)
    fx = -G * ab * c11 * xi_x
    fy = -G * ab * c22 * xi_y - G * c3 * c23 * spin
    mz = G * c3 * c23 * xi_y - G * ab * ab * c33 * spin
    lin = ca.sqrt(fx * fx + fy * fy + _TINY)
    beta = lin / ca.fmax(mu * N, 1e-30)
    eps = ca.if_else(beta <= 3.0, 1.0 - beta / 3.0 + beta * beta / 27.0, 1.0 / ca.fmax(beta, 3.0))
    return fx * eps, fy * eps, mz * eps


def cvodes_passage(
    model: DynamicsModel,
    t_out: np.ndarray,
    rtol: float,
    atol: float,
    max_step: float,
    field: CompiledField | None = None,
    initial: np.ndarray | None = None,
    chunk: float = 1.0,
    progress: Callable[[float], None] | None = None,
) -> tuple[np.ndarray, int]:
    """States of ``model`` from ``initial`` (default rest) at the uniform output times ``t_out`` [s] (from 0),
    integrated by CVODES (variable-order BDF, Newton iterations on the exact Jacobian by reverse-mode
    differentiation; ``rtol``, ``atol`` and ``max_step`` [s] as in :func:`rpo.dynamics.simulate.simulate`).

    The passage is integrated in equal intervals of about ``chunk`` [s] (CVODES restarts at each; the last one
    may run a few output steps past the end), ``progress`` told the completed fraction after each.  Returns
    the states (len(t_out), n_state) and the number of right-hand-side evaluations.

    Raises
    ------
    SolveError
        CVODES failed, or a wheelset left the contact tables.
    """
    f = compiled_rhs(model, field)
    n_steps = t_out.size - 1
    dt = float(t_out[1] - t_out[0]) if n_steps else 0.0
    parts = max(1, int(np.ceil(n_steps * dt / chunk))) if n_steps else 0
    per = -(-n_steps // parts) if parts else 0
    # the DAE as a function (time within the interval, state, the interval's start): its Jacobian by reverse
    # mode, 15 sweeps of the graph for 20 forward ones, and 30 000 operations for 130 000 (measured)
    s = ca.SX.sym("s", model.n_state)
    tau, t0, none = ca.SX.sym("tau"), ca.SX.sym("t0"), ca.SX.sym("none", 0)
    empty = ca.SX(0, 1)
    dae = ca.Function(
        "dae",
        [tau, s, none, t0, none],
        [f(t0 + tau, s), empty, empty, empty],
        ["t", "x", "z", "p", "u"],
        ["ode", "alg", "quad", "zero"],
        {"ad_weight": 1.0, "ad_weight_sp": 1.0},
    )
    opts = {
        "reltol": rtol,
        "abstol": atol,
        "max_step_size": max_step,
        "max_num_steps": 1_000_000,
        "linear_multistep_method": "bdf",
        "newton_scheme": "direct",
    }
    states = np.zeros((t_out.size, model.n_state))
    if initial is not None:
        states[0] = initial
    if not n_steps:
        return states, 0
    step = ca.integrator("passage", "cvodes", dae, 0.0, dt * np.arange(1, per + 1), opts)
    lo, hi = model.contact.y_limit
    k, n_rhs = 0, 0
    while k < n_steps:
        m = min(per, n_steps - k)
        try:
            out = np.array(step(x0=states[k], p=t_out[k])["xf"]).T[:m]
        except RuntimeError as e:
            _numpy_over(model, t_out[k], t_out[k + m], states[k], rtol, atol)  # raises where a wheelset left
            raise SolveError("dynamics", f"time integration (CVODES) failed after t = {t_out[k]:.3f} s: {e}") from e
        n_rhs += int(step.stats()["nfevals"])
        states[k + 1 : k + m + 1] = out
        y = _relative_y(model, t_out[k + 1 : k + m + 1], out)
        if np.any((y < lo) | (y > hi)) or not np.all(np.isfinite(out)):
            _numpy_over(model, t_out[k], t_out[k + m], states[k], rtol, atol)
            raise SolveError("dynamics", f"a wheelset left the contact table after t = {t_out[k]:.3f} s")
        k += m
        if progress is not None:
            progress(t_out[k] / t_out[-1])
    return states, n_rhs


def _numpy_over(model: DynamicsModel, t0: float, t1: float, s0: np.ndarray, rtol: float, atol: float) -> None:
    """The numpy model from ``s0`` over ``t0 .. t1`` [s] by RK45: raises its SolveError where a wheelset leaves the
    contact tables (flange climb or derailment), naming the displacement and the tables' range."""
    solve_ivp(model.rhs, (t0, t1), s0, rtol=rtol, atol=atol, max_step=0.01)


def _relative_y(model: DynamicsModel, t: np.ndarray, states: np.ndarray) -> np.ndarray:
    """Wheelsets' lateral displacements relative to the rails (k, m) at times ``t`` (k,) [mm]."""
    c = model._c
    nw = c["nw"]
    x = model.x0 + model.speed * t[:, None] + c["xw"][None, :]
    y = states[:, 0 : 2 * nw : 2] - model.track.at(x).alignment
    if c["nl"]:
        y = y - states[:, model.index("y_t", 0) : model.index("y_t", 0) + nw]
    return y
