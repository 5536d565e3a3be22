"""Running stability: linear critical speed from the eigenvalues, and the nonlinear critical speed.

The linear critical speed is the lowest speed at which an eigenvalue of the model linearised about its steady
state on straight, perfect track crosses into the right half-plane. The tables are piecewise linear and the
patch shapes change abruptly, so the linearisation is taken over a stated amplitude (a central difference, or
the describing function of a sinusoidal oscillation) and the critical speed depends on it: it is returned with
that amplitude (:class:`CriticalSpeed`). The value a summary reports (:func:`reported_critical_speed`) is the
describing-function one at EN 15302's 3 mm. The **nonlinear critical speed** (speed-decrease method) is the
lowest speed at which a hunting limit cycle, started by a large disturbance at a high speed, persists when the
speed is lowered step by step, each step continuing from the last state without rescaling; it is returned with
the limit cycle's amplitude at that speed. :func:`hunting_sweep` measures the growth rate of an oscillation
held at one amplitude (the onset of hunting at that amplitude).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from scipy.optimize import brentq, root

from rpo.dynamics.model import DynamicsModel
from rpo.dynamics.simulate import simulate
from rpo.errors import SolveError

#: displacement perturbation of the linearisation [mm] (five cells of the default 0.1 mm contact tables)
LINEARISATION_AMPLITUDE = 0.5
#: amplitude of the reported critical speed [mm]: EN 15302's amplitude of the equivalent conicity
CRITICAL_SPEED_AMPLITUDE = 3.0
#: points per half period of the describing-function quadrature (exact for harmonics below 32)
_HARMONIC_POINTS = 16

Linearisation = Literal["secant", "harmonic"]

__all__ = [
    "LINEARISATION_AMPLITUDE",
    "CRITICAL_SPEED_AMPLITUDE",
    "CriticalSpeed",
    "HuntingSweep",
    "Linearisation",
    "critical_speed",
    "critical_speed_by_amplitude",
    "reported_critical_speed",
    "linear_critical_speed",
    "nonlinear_critical_speed",
    "equilibrium",
    "growth_rate",
    "hunting_sweep",
    "jacobian",
]


def equilibrium(model: DynamicsModel, guess: np.ndarray | None = None) -> np.ndarray:
    """Steady state at time 0 (coordinates with zero velocities): all forces balance.

    On straight track asymmetric (e.g. worn) rails shift and yaw the wheelsets and a symmetric pair gives
    the zero state; on a circular arc it is the quasi-static curving state.  ``guess`` (a state, e.g.
    the steady state at a nearby speed) starts the Newton-type search; default the zero state.
    """
    n, nz = model.n_dof, model.n_state - 2 * model.n_dof
    W = model.vehicle.wheel_load
    zscale = model.internal_weights / W  # internal states' rates -> force / W

    # unknowns in mm and mrad, residuals in N and N m (a 1 m lever), so that the solver's steps are balanced
    lever = np.where(model.rotations, 1e-3, 1.0)
    scale = np.concatenate([lever, np.ones(nz)])

    def state(x):
        u = x * scale
        return np.concatenate([u[:n], np.zeros(n), u[n:]])

    def residual(x):
        d = model.rhs(0.0, state(x))
        return np.concatenate([d[n : 2 * n] * model.masses * lever / W, d[2 * n :] * zscale])

    x = np.zeros(n + nz) if guess is None else np.concatenate([guess[:n], guess[2 * n :]]) / scale
    if np.max(np.abs(residual(x))) > 1e-9:
        sol = root(residual, x, method="hybr")
        x = sol.x
        if np.max(np.abs(residual(x))) > 1e-6:
            raise SolveError("steady state", f"no steady state found (the forces do not balance): {sol.message}")
    return state(x)


def jacobian(
    model: DynamicsModel,
    state: np.ndarray,
    amplitude: float = LINEARISATION_AMPLITUDE,
    linearisation: Linearisation = "secant",
) -> np.ndarray:
    """Quasi-linear Jacobian of the state derivative at ``state`` (time 0), over a stated amplitude.

    Displacements are perturbed by ``amplitude`` [mm] (rotations by ``amplitude`` mrad, i.e. as at a 1 m
    lever), velocities by 1e-3 mm/s (1e-6 rad/s) and yaw-damper strokes by 1e-3 mm, by central differences:
    the model is smooth in them, and the yaw dampers are linearised below their blow-off force (whose effect
    is the nonlinear critical speed's). The contact tables are piecewise linear on their ``y_w`` grid and may
    change abruptly where the contact jumps or the patch shape changes (a designed rail's curvature breaks),
    so the slope a hunting oscillation feels depends on its amplitude:

    * ``"secant"``: the central difference ``(f(x + A) - f(x - A)) / 2A``;
    * ``"harmonic"``: the describing function, the first-harmonic gain of ``f(x + A sin t)``,
      ``(1 / pi A) int f(x + A sin t) sin t dt`` (16 points per half period): the linearisation of a
      sinusoidal oscillation of amplitude ``A``, as the equivalent conicity of EN 15302 is for ``y_w``
      (for the wheelsets' coordinates; the others act through the suspensions, linear below the bump stops,
      and reach the creep law only through the wheel loads, where the two differ in the second order).
    """
    if linearisation not in ("secant", "harmonic"):
        raise ValueError(f"linearisation must be secant or harmonic, got {linearisation!r}")
    if math.isfinite(model.vehicle.yaw_damper_blowoff):
        # a yaw rotation of `amplitude` mrad strokes the dampers past their blow-off force, which the other
        # columns (small rates) do not see: an inconsistent Jacobian with a spurious real unstable root
        model = replace(model, vehicle=replace(model.vehicle, yaw_damper_blowoff=math.inf))
    scale = np.where(model.rotations, 1e-3, 1.0)  # 1 mrad is treated like 1 mm (a 1 m lever)
    nz = state.size - 2 * scale.size
    steps = np.concatenate([amplitude * scale, 1e-3 * scale, np.full(nz, 1e-3)])
    # sample points of the describing function: sin t at the midpoints of 16 intervals of (0, pi)
    sines = np.sin((np.arange(_HARMONIC_POINTS) + 0.5) * np.pi / _HARMONIC_POINTS)
    # the wheelsets' coordinates (the first ones) reach the contact tables and the creep saturation; the
    # other bodies' reach them through linear suspensions (below the bump stops), where both linearisations
    # are the same, and the wheel loads (second order)
    nonlinear = 2 * model.wheelset_offsets.size
    # every perturbed state a column of one batched right-hand side (DynamicsModel.rhs takes states as columns):
    # per coordinate the +/- pair at each sample of the describing function, or at its one step
    cols, weights, owner = [], [], []
    for k, h in enumerate(steps):
        samples = sines if linearisation == "harmonic" and k < nonlinear else np.ones(1)
        for sk in samples:
            cols.append((k, h * sk))
            weights.append(sk / (samples.size * h) if samples.size > 1 else 1.0 / (2 * h))
            owner.append(k)
    S = np.repeat(state[:, None], 2 * len(cols), axis=1)
    for c, (k, d) in enumerate(cols):
        S[k, 2 * c] += d
        S[k, 2 * c + 1] -= d
    F = model.rhs(0.0, S)
    diff = (F[:, 0::2] - F[:, 1::2]) * np.asarray(weights)
    J = np.zeros((state.size, state.size))
    np.add.at(J.T, np.asarray(owner), diff.T)
    return J


def growth_rate(
    model: DynamicsModel, amplitude: float = LINEARISATION_AMPLITUDE, linearisation: Linearisation = "secant"
) -> tuple[float, float]:
    """Largest real part of the eigenvalues [1/s] of the model linearised over ``amplitude`` [mm]
    (:func:`jacobian`), and that mode's frequency [Hz]."""
    lam = np.linalg.eigvals(jacobian(model, equilibrium(model), amplitude, linearisation))
    k = int(np.argmax(lam.real))
    return float(lam[k].real), float(abs(lam[k].imag) / (2 * np.pi))


def critical_speed(
    make: Callable[[float], DynamicsModel],
    v_min: float,
    v_max: float,
    tol: float = 100.0,
    amplitude: float = LINEARISATION_AMPLITUDE,
    linearisation: Linearisation = "secant",
) -> float:
    """Linear critical speed [mm/s] in ``[v_min, v_max]``: the lowest speed with an unstable eigenvalue.

    The speed range is scanned in 12 steps for the first sign change of the growth rate (linearised over
    ``amplitude`` [mm] by ``linearisation``, :func:`jacobian`), which is then refined by Brent's method to
    ``tol`` [mm/s].  Returns ``inf`` when stable over the whole range and ``v_min`` when already unstable
    there.
    """

    def rate(v: float) -> float:
        return growth_rate(make(v), amplitude, linearisation)[0]

    vs = np.linspace(v_min, v_max, 12)
    rates = []
    for v in vs:
        rates.append(rate(v))
        if rates[-1] > 0.0:
            break
    if rates[0] > 0.0:
        return float(v_min)
    if rates[-1] <= 0.0:
        return float("inf")
    k = len(rates) - 1
    return float(brentq(rate, vs[k - 1], vs[k], xtol=tol))


@dataclass(frozen=True)
class CriticalSpeed:
    """A critical speed and the oscillation amplitude it belongs to.

    Attributes
    ----------
    speed : float
        Critical speed [mm/s] (``inf``: none in the range searched; for the nonlinear one, the lowest speed
        stepped at which the limit cycle persisted).
    amplitude : float
        Linear: the linearisation amplitude [mm].  Nonlinear: the leading wheelset's limit-cycle amplitude
        at ``speed`` [mm].
    method : str
        ``"linear"`` (eigenvalues, secant linearisation), ``"linear-harmonic"`` (eigenvalues of the
        describing-function linearisation) or ``"nonlinear"`` (speed-decrease method).
    resolution : float
        The speed step below ``speed`` at which the limit cycle had died (nonlinear) or Brent's tolerance
        (linear) [mm/s].
    """

    speed: float
    amplitude: float
    method: str
    resolution: float

    def as_dict(self) -> dict[str, float | str | None]:
        """``{value_kmh, amplitude_mm, method, resolution_kmh}`` (``value_kmh`` None when there is none in the
        range searched), the form a summary reports."""
        return {
            "value_kmh": float(self.speed * 3.6e-3) if np.isfinite(self.speed) else None,
            "amplitude_mm": float(self.amplitude),
            "method": self.method,
            "resolution_kmh": float(self.resolution * 3.6e-3),
        }


def linear_critical_speed(
    make: Callable[[float], DynamicsModel],
    v_min: float,
    v_max: float,
    amplitude: float = LINEARISATION_AMPLITUDE,
    tol: float = 100.0,
    linearisation: Linearisation = "secant",
) -> CriticalSpeed:
    """:func:`critical_speed` with the amplitude it was found at."""
    method = "linear" if linearisation == "secant" else "linear-harmonic"
    return CriticalSpeed(critical_speed(make, v_min, v_max, tol, amplitude, linearisation), amplitude, method, tol)


def reported_critical_speed(
    make: Callable[[float], DynamicsModel],
    v_min: float,
    v_max: float,
    amplitude: float = CRITICAL_SPEED_AMPLITUDE,
    tol: float = 100.0,
) -> dict[str, float | str | None]:
    """The critical speed a summary reports: ``{value_kmh, amplitude_mm, method, resolution_kmh}``.

    Defined as the linear critical speed of the describing-function linearisation at a 3 mm wheelset
    amplitude (EN 15302's amplitude of the equivalent conicity): the eigenvalue critical speed of the
    oscillation the standard characterises the wheel-rail pair by.  It is fixed by the amplitude, not by
    a numerical step, so two rail profiles compare at the same oscillation; how it moves with the
    amplitude is :func:`critical_speed_by_amplitude` (docs/vehicles.md).

    Parameters
    ----------
    make : callable
        Speed [mm/s] -> model on straight track without irregularities.
    v_min, v_max : float
        Speed range searched [mm/s].
    amplitude : float
        Lateral amplitude of the wheelsets [mm].
    tol : float
        Speed resolution [mm/s].
    """
    return linear_critical_speed(make, v_min, v_max, amplitude, tol, "harmonic").as_dict()


def critical_speed_by_amplitude(
    make: Callable[[float], DynamicsModel],
    v_min: float,
    v_max: float,
    amplitudes: Sequence[float],
    linearisation: Linearisation = "harmonic",
    tol: float = 100.0,
) -> list[CriticalSpeed]:
    """Linear critical speeds at several linearisation amplitudes [mm]: how the definition moves the value."""
    return [linear_critical_speed(make, v_min, v_max, float(a), tol, linearisation) for a in amplitudes]


def nonlinear_critical_speed(
    make: Callable[[float], DynamicsModel],
    v_start: float,
    v_stop: float,
    step: float = 0.02,
    step_time: float = 2.0,
    disturbance: float = 6.0,
    decayed: float = 0.05,
) -> CriticalSpeed:
    """Nonlinear critical speed by the speed-decrease method on the full nonlinear model.

    The wheelsets are displaced by ``disturbance`` [mm] at ``v_start`` (above the critical speed) and the
    model is run for ``step_time`` [s] at each speed of ``v_start (1 - step)^k`` down to ``v_stop``, each
    step continuing from the previous one's final state.  The limit cycle has died at the first speed
    where the leading wheelset's largest excursion in the last third of the step is below ``decayed``
    [mm]; the nonlinear critical speed is the step above it.

    Returns
    -------
    CriticalSpeed
        ``speed`` with the limit-cycle ``amplitude`` there; ``inf`` if even ``v_start`` does not sustain
        hunting, ``v_stop`` (with the amplitude there) if the cycle survives the whole sweep.
    """
    model = make(float(v_start))
    eq = equilibrium(model)
    iy = [model.index("y_w", i) for i in range(model.wheelset_offsets.size)]
    state = eq.copy()
    state[iy] += disturbance
    v, last = float(v_start), None
    while v >= v_stop:
        model = make(v)
        sim = simulate(model, step_time, state, output_step=0.002)
        y = np.abs(sim.coordinate("y_w") - eq[iy[0]])
        amp = float(np.max(y[-(y.size // 3) :]))
        if amp < decayed:
            if last is None:
                return CriticalSpeed(float("inf"), 0.0, "nonlinear", 0.0)
            return CriticalSpeed(last[0], last[1], "nonlinear", last[0] - v)
        last = (v, amp)
        state = sim.states[-1]
        v *= 1.0 - step
    return CriticalSpeed(last[0], last[1], "nonlinear", 0.0)


@dataclass(frozen=True)
class HuntingSweep:
    """Result of a bifurcation sweep with decreasing speed.

    Attributes
    ----------
    speeds : ndarray
        Speeds of the steps, decreasing [mm/s].
    growth : ndarray
        Growth rate of the leading wheelset's oscillation envelope in each step [1/s] (> 0: hunting).
    amplitude : ndarray
        Largest |y_w - y_eq| of the leading wheelset at the end of each step [mm].
    onset : float
        Speed at which the growth rate crosses zero, interpolated linearly [mm/s] (NaN if it does not).
    """

    speeds: np.ndarray
    growth: np.ndarray
    amplitude: np.ndarray
    onset: float


def hunting_sweep(
    make: Callable[[float], DynamicsModel], speeds: np.ndarray, step_time: float, amplitude: float = 2.0
) -> HuntingSweep:
    """Lower the speed step by step, each step continuing from the previous one's final state.

    The growth rate of the oscillation is measured in every step from the envelope of the leading
    wheelset's lateral displacement (the largest excursion in the first and in the last third of the
    step).  Whenever the excursion has left the range ``amplitude / 4 .. 2 amplitude`` the deviation from
    the steady state is rescaled to ``amplitude`` before the next step, so that every step probes the
    nonlinear model at the same, stated oscillation amplitude; the mode shape is kept.

    Parameters
    ----------
    make : callable
        Speed [mm/s] -> model on straight track without irregularities.
    speeds : array_like
        Decreasing speeds [mm/s], starting above the critical speed.
    step_time : float
        Simulated time per speed step [s] (several hunting periods).
    amplitude : float
        Lateral excursion of the wheelsets at which the sweep is run [mm].
    """
    speeds = np.asarray(speeds, dtype=float)
    model = make(float(speeds[0]))
    eq = equilibrium(model)
    state = eq.copy()
    iy = [model.index("y_w", i) for i in range(model.wheelset_offsets.size)]
    state[iy] += amplitude
    growth, amps = [], []
    for v in speeds:
        model = make(float(v))
        sim = simulate(model, step_time, state, output_step=0.002)
        y = np.abs(sim.coordinate("y_w") - eq[iy[0]])
        third = y.size // 3
        a0, a1 = float(np.max(y[:third])), float(np.max(y[-third:]))
        growth.append(np.log(a1 / a0) / (step_time * 2.0 / 3.0))
        amps.append(a1)
        state = sim.states[-1]
        if not amplitude / 4 <= a1 <= 2 * amplitude:
            state = eq + (state - eq) * (amplitude / a1)
    g = np.array(growth)
    onset = float("nan")
    k = np.flatnonzero((g[:-1] > 0.0) & (g[1:] <= 0.0))
    if k.size:
        i = int(k[0])
        onset = float(speeds[i] + (speeds[i + 1] - speeds[i]) * g[i] / (g[i] - g[i + 1]))
    return HuntingSweep(speeds, g, np.array(amps), onset)
