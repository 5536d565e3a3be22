"""Time integration of a :class:`~rpo.dynamics.model.DynamicsModel` and the per-wheelset time histories.

Two ways (``docs/dynamics.md``, section 6): ``method="CVODES"`` integrates the model compiled by
:mod:`rpo.dynamics.compiled` (variable-order BDF on its exact Jacobian; the passages of ``rpo dynamics``), any
scipy ``solve_ivp`` method the numpy model (``RK45``, the default here: explicit Dormand-Prince 5(4), error-
controlled; the reference, and the integrator of a model with a vertical track), and :func:`simulate_batch`
several passages of the numpy model under RK45 at once.  The outputs are the numpy model's either way.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import RK45, solve_ivp

from rpo.dynamics.compiled import CompiledField, cvodes_passage
from rpo.dynamics.model import DynamicsModel, stack_models
from rpo.errors import SolveError
from rpo.track import SIDES

__all__ = ["COLUMNS", "CVODES_RTOL", "Simulation", "simulate", "simulate_batch"]

#: per wheel and patch slot k (the slots of rpo.dynamics.tables, in their order): wear number T gamma [N],
#: normal force [N], contact angle [rad], Hertz semi-axes along the rolling direction and laterally [mm];
#: columns ``<quantity>_<side>_<k>`` follow :data:`COLUMNS` in the table
_PATCH_COLUMNS = ("wear_index", "normal_force", "gamma", "semi_axis_a", "semi_axis_b")
_PATCH_SOURCE = {
    "wear_index": "patch_wear",
    "normal_force": "normal",
    "gamma": "gamma",
    "semi_axis_a": "semi_a",
    "semi_axis_b": "semi_b",
}

#: columns of :meth:`Simulation.to_dataframe` (``dynamics.csv`` adds ``rail``)
COLUMNS = (
    "wheelset",
    "time",
    "x",
    "y_w",
    "psi_w",
    "roll",
    "lateral_force_left",
    "lateral_force_right",
    "vertical_force_left",
    "vertical_force_right",
    "y_q_left",
    "y_q_right",
    "wear_index_left",
    "wear_index_right",
    "acc_lat_bogie",
    "acc_lat_carbody",
    "y_rail_left",
    "y_rail_right",
    "track_shift_force",
    *(f"flange_{q}_{side}" for q in ("angle", "normal_force", "xi_x", "xi_y") for side in SIDES),
    "acc_lat_floor",
    "acc_vert_floor",
)


@dataclass(frozen=True)
class Simulation:
    """Time histories of one run, sampled on a uniform output grid.

    Attributes
    ----------
    model : DynamicsModel
    t : ndarray, shape (k,)
        Output times [s].
    states : ndarray, shape (k, n_state)
        State at the output times (coordinates, velocities, yaw-damper strokes; mm, rad, s).
    table : dict of ndarray
        Per-wheelset outputs of shape (k, m), names as :data:`COLUMNS` (x in m, accelerations in m/s^2).
        Besides the wheelset's position, attitude, wheel forces, Y/Q and wear numbers: ``track_shift_force``
        the axle's lateral force on the track, + toward the left rail [N] (EN 14363 sum Y);
        ``<quantity>_<side>_<patch>`` per wheel and patch (wear_index, normal_force, gamma, semi_axis_a,
        semi_axis_b); ``flange_angle/normal_force/xi_x/xi_y_<side>`` of the loaded patch with the larger
        contact angle (the flange patch, Nadal's quotient); ``acc_lat_bogie`` on the bogie frame and
        ``acc_lat_carbody`` on the car-body floor over the wheelset's bogie centre, in the body's frame.
    wall_time : float
        Wall-clock time of the integration [s].
    n_rhs : int
        Number of right-hand-side evaluations.
    """

    model: DynamicsModel
    t: np.ndarray
    states: np.ndarray
    table: dict
    wall_time: float
    n_rhs: int

    def to_dataframe(self) -> pd.DataFrame:
        """Long format: one row per output time and wheelset (the columns of :attr:`table`, in its order)."""
        k, m = self.table["x"].shape
        cols = {"wheelset": np.tile(np.arange(1, m + 1), k), "time": np.repeat(self.t, m)}
        for c, v in self.table.items():
            cols[c] = v.ravel()
        return pd.DataFrame(cols)

    def coordinate(self, what: str, i: int = 0) -> np.ndarray:
        """Time history of one coordinate (see :meth:`DynamicsModel.index`) [mm or rad]."""
        return self.states[:, self.model.index(what, i)]


def _histories(model: DynamicsModel, t: np.ndarray, states: np.ndarray) -> dict:
    """Per-wheelset outputs at the given instants (all of them in one evaluation of the model)."""
    from rpo.contact.materials import GRAVITY

    v, V = model.vehicle, model.speed
    xw, xb = model.wheelset_offsets, model.bogie_offsets
    m, nb = xw.size, xb.size
    acc, res = model.outputs(t, states.T)  # results (..., m wheelsets, k instants)
    n_patch = res.gamma.shape[1]
    names = list(COLUMNS[2:]) + [f"{q}_{side}_{k}" for q in _PATCH_COLUMNS for side in SIDES for k in range(n_patch)]
    out = {c: np.full((t.size, m), np.nan) for c in names}
    parent = np.array([0] * m) if nb == 1 else np.array([0, 0, 1, 1])[:m]
    iyt = np.array([model.index("y_t", i) for i in range(m)]) if model.lateral is not None else None
    xs = model.x0 + V * t[:, None] + xw  # (k, m)
    tr = model.track.at(xs)
    cols = np.arange(m)[None, :]
    rows = np.arange(t.size)[:, None]
    out["x"][:] = xs * 1e-3
    out["y_w"][:] = states[:, 0 : 2 * m : 2] - tr.alignment - (states[:, iyt] if iyt is not None else 0.0)  # to rails
    out["psi_w"][:] = states[:, 1 : 2 * m : 2]
    out["roll"][:] = res.roll.T
    for si, side in enumerate(SIDES):
        lat, ver = res.lateral[si].T, res.vertical[si].T
        out[f"lateral_force_{side}"][:] = lat
        out[f"vertical_force_{side}"][:] = ver
        out[f"y_q_{side}"][:] = lat / np.maximum(ver, 1.0)
        out[f"wear_index_{side}"][:] = res.wear[si].T
        main = np.argmax(res.weight[si], axis=0).T  # (k, m)
        out[f"y_rail_{side}"][:] = res.y_rail[si].transpose(2, 1, 0)[rows, cols, main]
        for q in _PATCH_COLUMNS:
            vals = getattr(res, _PATCH_SOURCE[q])[si]
            for k in range(n_patch):
                out[f"{q}_{side}_{k}"][:] = vals[k].T
        # the flange patch: the loaded one with the larger contact angle (the only one if one is loaded)
        gam = np.where(res.normal[si] > 0.0, res.gamma[si], -np.inf)
        fl = np.argmax(gam, axis=0).T
        for q, src in (("angle", res.gamma), ("normal_force", res.normal), ("xi_x", res.xi_x), ("xi_y", res.xi_y)):
            out[f"flange_{q}_{side}"][:] = src[si].transpose(2, 1, 0)[rows, cols, fl]
    out["track_shift_force"][:] = (res.lateral[0] - res.lateral[1]).T
    # a point ell ahead on a rigid body accelerates with the body's own track frame (V^2 kappa - g theta
    # at the body's centre) plus ell times the frame's yaw acceleration V^2 kappa'
    if nb:
        tb = model.track.at(model.x0 + V * t[:, None] + xb[parent])
        ib = np.array([model.index("y_b", p) for p in parent])
        ell = xw - xb[parent]
        frame = V**2 * (tb.kappa + ell * tb.dkappa) - GRAVITY * tb.theta
        a_b = acc[ib].T + ell * acc[ib + 1].T + frame + GRAVITY * states[:, ib + 2]
        out["acc_lat_bogie"][:] = a_b * 1e-3
    if model.kind == "vehicle":
        tc = model.track.at(model.x0 + V * t[:, None])
        k = model.index("y_c")
        ell = xb[parent]
        frame = V**2 * (tc.kappa + ell * tc.dkappa) - GRAVITY * tc.theta
        a_c = (acc[k] + ell[:, None] * acc[k + 1] - (v.h_floor - v.h_carbody) * acc[k + 2]).T + frame
        a_c = a_c + GRAVITY * states[:, k + 2 : k + 3]
        out["acc_lat_carbody"][:] = a_c * 1e-3
        out["acc_lat_floor"][:] = a_c * 1e-3
    return out


#: CVODES's relative tolerance on the shipped passages: the EN 14363 metrics of three of them (worn rails
#: through and diverging, designed rails diverging; seed 1) are within 0.04 % of an rtol 1e-7 solution at
#: 3e-5, as at 1e-5 (0.05 %), with 17-20 % fewer right-hand sides; at 1e-4 the difference grows to 0.33 %
#: (docs/dynamics.md, section 6)
CVODES_RTOL = 3e-5


def simulate(
    model: DynamicsModel,
    duration: float,
    initial: np.ndarray | None = None,
    output_step: float = 0.005,
    method: str = "RK45",
    rtol: float | None = None,
    atol: float = 1e-6,
    max_step: float = 0.01,
    progress: Callable[[float], None] | None = None,
    field: CompiledField | None = None,
) -> Simulation:
    """Integrate the model over ``0 <= t <= duration``.

    Parameters
    ----------
    model : DynamicsModel
    duration : float
        Simulated time [s].
    initial : ndarray, optional
        Initial state ``[q, dq/dt, z]`` (mm, rad, mm/s, rad/s, mm; :attr:`DynamicsModel.n_state` values);
        default at rest in the track frame.
    output_step : float
        Spacing of the output times [s] (dense output of the integrator).
    method : str
        ``CVODES`` (the model compiled, :mod:`rpo.dynamics.compiled`: BDF on its exact Jacobian; not with a
        vertical track) or a scipy ``solve_ivp`` method (``RK45``, ``DOP853``, ``LSODA``, ``BDF``, ...) on the
        numpy model.
    rtol, atol : float
        Relative and absolute error tolerances of the integrator (``atol`` in mm, rad and per s); ``rtol``
        defaults to :data:`CVODES_RTOL` for ``CVODES``, 1e-5 otherwise.
    max_step : float
        Largest time step [s], so that track features shorter than ``V max_step`` are not stepped over.
    progress : callable, optional
        Called with the completed fraction (0-1) as the integration advances.
    field : CompiledField, optional
        With ``CVODES``: the model's contact field compiled (:func:`~rpo.dynamics.compiled.compiled_field`),
        shared by the passages over it; default compiled here.

    Returns
    -------
    Simulation

    Raises
    ------
    SolveError
        The integrator failed, or a wheelset left the contact tables (flange climb / derailment).
    """
    s0 = np.zeros(model.n_state) if initial is None else np.asarray(initial, dtype=float)
    if s0.shape != (model.n_state,):
        raise ValueError(f"initial state has {s0.size} values, the model has {model.n_state}")
    t_out = np.arange(0.0, duration + 0.5 * output_step, output_step)
    if rtol is None:
        rtol = CVODES_RTOL if method == "CVODES" else 1e-5
    if method == "CVODES":
        t0 = time.perf_counter()
        states, n_rhs = cvodes_passage(model, t_out, rtol, atol, max_step, field, s0, progress=progress)
        return Simulation(model, t_out, states, _histories(model, t_out, states), time.perf_counter() - t0, n_rhs)
    count = [0, 0.0]

    def f(t, s):
        count[0] += 1
        if progress is not None and t > count[1] + 0.02 * duration:
            count[1] = t
            progress(min(t / duration, 1.0))
        return model.rhs(t, s)

    t0 = time.perf_counter()
    sol = solve_ivp(
        f, (0.0, float(t_out[-1])), s0, method=method, t_eval=t_out, rtol=rtol, atol=atol, max_step=max_step
    )
    wall = time.perf_counter() - t0
    if not sol.success:
        raise SolveError("dynamics", f"time integration ({method}) failed at t = {sol.t[-1]:.3f} s: {sol.message}")
    if progress is not None:
        progress(1.0)
    states = sol.y.T
    return Simulation(model, sol.t, states, _histories(model, sol.t, states), wall, count[0])


# scipy's RK45 step-size control (scipy.integrate._ivp.rk), which simulate_batch reproduces per member
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_EXPONENT = -1.0 / (RK45.error_estimator_order + 1)


def _rms(x: np.ndarray) -> np.ndarray:
    """scipy's error norm, per column: the r.m.s. over the state."""
    return np.sqrt(np.mean(x * x, axis=0))


def simulate_batch(
    models: list[DynamicsModel],
    duration: float,
    output_step: float = 0.005,
    rtol: float = 1e-5,
    atol: float = 1e-6,
    max_step: float = 0.01,
    names: list[str] | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[Simulation]:
    """Integrate several passages together, each exactly as :func:`simulate` does with ``RK45``.

    The models (:func:`~rpo.dynamics.model.stack_models`: one vehicle and speed; their irregularity seeds,
    rails or station spacings differ) become the columns of one state array.  Each column keeps its own
    time, step size, error control and dense output: the Dormand-Prince pair and step-size controller of
    scipy's ``RK45`` (its tableau, safety factor, step-change limits, initial step and quartic dense output),
    so each passage takes the steps it takes alone, and one right-hand-side call evaluates a stage of every
    passage's current step (numpy's per-call cost is paid once for all).  A passage that has reached its end
    waits (its column is evaluated with a zero step) until the last one has.

    Parameters
    ----------
    models : list of DynamicsModel
    duration : float
        Simulated time of every passage [s], from rest in the track frame.
    output_step, rtol, atol, max_step
        As in :func:`simulate`.
    names : list of str, optional
        The passages' names for messages (default their indices).
    progress : callable, optional
        Called with the completed fraction (0-1) of the slowest passage as the integration advances (every
        percent), and with 1 at the end.

    Returns
    -------
    list of Simulation
        One per model, in order (``wall_time`` is the batch's, ``n_rhs`` the passage's own evaluations).

    Raises
    ------
    SolveError
        A passage's step became too small, or a wheelset left the contact tables (naming the passage).
    """
    stack = stack_models(models) if len(models) > 1 else models[0]  # one passage: its own model, any kind
    nb = len(models)
    names = [f"passage {j}" for j in range(nb)] if names is None else list(names)

    def rhs(t: np.ndarray, y: np.ndarray) -> np.ndarray:
        try:
            return stack.rhs(t, y)
        except SolveError:  # which passage: each column alone (only on the way out)
            for j, m in enumerate(models):
                try:
                    m.rhs(float(t[j]), y[:, j])
                except SolveError as e:
                    raise SolveError("dynamics", f"{names[j]}: {e}") from e
            raise

    t_out = np.arange(0.0, duration + 0.5 * output_step, output_step)
    t_end = float(t_out[-1])
    A, B, C, E, P = RK45.A, RK45.B, RK45.C, RK45.E, RK45.P
    w0 = time.perf_counter()
    y = np.zeros((stack.n_state, nb))
    t = np.zeros(nb)
    f = rhs(t, y)
    # scipy's initial step (Hairer, Norsett & Wanner, II.4), per column
    scale = atol + np.abs(y) * rtol
    d0, d1 = _rms(y / scale), _rms(f / scale)
    h0 = np.minimum(np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.maximum(d1, 1e-300)), t_end)
    d2 = _rms((rhs(t + h0, y + h0 * f) - f) / scale) / h0
    small = (d1 <= 1e-15) & (d2 <= 1e-15)
    h1 = np.where(small, np.maximum(1e-6, h0 * 1e-3), (0.01 / np.maximum(np.maximum(d1, d2), 1e-300)) ** (-_EXPONENT))
    h_abs = np.minimum(np.minimum(100 * h0, h1), min(t_end, max_step))
    n_rhs = np.full(nb, 2)
    fresh = np.ones(nb, dtype=bool)  # at the start of a step: the step is clamped to [min_step, max_step]
    rejected = np.zeros(nb, dtype=bool)
    states = np.full((nb, t_out.size, stack.n_state), np.nan)
    next_out = np.zeros(nb, dtype=np.intp)
    K = np.empty((RK45.n_stages + 1, stack.n_state, nb))
    told = 0.0
    while True:
        if progress is not None and t.min() >= (told + 0.01) * t_end:
            told = float(t.min()) / t_end
            progress(told)
        active = t < t_end
        if not active.any():
            break
        min_step = 10 * np.abs(np.nextafter(t, np.inf) - t)
        h_try = np.where(fresh, np.clip(h_abs, min_step, max_step), h_abs)
        if np.any(active & (h_try < min_step)):
            j = int(np.flatnonzero(active & (h_try < min_step))[0])
            raise SolveError(
                "dynamics", f"{names[j]}: time integration (RK45) failed at t = {t[j]:.3f} s: step too small"
            )
        t_new = np.where(active, np.minimum(t + h_try, t_end), t)
        h = t_new - t
        K[0] = f
        for s in range(1, RK45.n_stages):
            K[s] = rhs(t + C[s] * h, y + np.tensordot(A[s, :s], K[:s], axes=1) * h)
        y_new = y + h * np.tensordot(B, K[:-1], axes=1)
        f_new = rhs(t_new, y_new)
        K[-1] = f_new
        n_rhs += 6 * active
        scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
        err = _rms(np.tensordot(E, K, axes=1) * h / scale)
        accept = active & (err < 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):  # a waiting column's zero error
            grow = np.where(err == 0.0, _MAX_FACTOR, np.minimum(_MAX_FACTOR, _SAFETY * err**_EXPONENT))
            shrink = np.maximum(_MIN_FACTOR, _SAFETY * err**_EXPONENT)
            grow = np.where(rejected, np.minimum(1.0, grow), grow)
            h_abs = np.where(active, np.abs(h) * np.where(accept, grow, shrink), h_abs)
        rejected = np.where(accept, False, rejected | active)
        fresh = np.where(active, accept, fresh)
        # dense output (scipy's quartic interpolant of the step) at the output times the step passed
        due = accept & (t_out[np.minimum(next_out, t_out.size - 1)] <= t_new) & (next_out < t_out.size)
        for j in np.flatnonzero(due):
            stop = int(np.searchsorted(t_out, t_new[j], side="right"))
            x = (t_out[next_out[j] : stop] - t[j]) / h[j]
            Q = K[:, :, j].T @ P
            states[j, next_out[j] : stop] = (h[j] * Q @ np.cumprod(np.tile(x, (P.shape[1], 1)), axis=0)).T + y[:, j]
            next_out[j] = stop
        t = np.where(accept, t_new, t)
        y = np.where(accept, y_new, y)
        f = np.where(accept, f_new, f)
    wall = time.perf_counter() - w0
    if progress is not None:
        progress(1.0)
    out = []
    for j, model in enumerate(models):
        hist = _histories(model, t_out, states[j])
        out.append(Simulation(model, t_out, states[j], hist, wall, int(n_rhs[j])))
    return out
