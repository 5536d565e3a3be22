"""Kik-Piotrowski semi-Hertzian normal contact, vectorised over many contacts.

The model (Piotrowski & Kik 2008) takes the contact patch from a *virtual*
interpenetration of the undeformed surfaces, assumes a semi-elliptical
pressure along the rolling direction in every lateral strip, and fixes the
pressure level from the elastic displacement at the geometrical point of
contact.  It needs only the real undeformed gap across the patch, so it
follows non-elliptic patches (gauge corner, flange root, worn profiles).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.special import ellipe, ellipkm1

from rpo.errors import StressError

#: reduction factor of the virtual penetration, delta0 = EPSILON * delta (Piotrowski & Kik 2008, §3;
#: also the value used by bytebunny/piotrowski-kik_model, settings.py)
EPSILON = 0.55


@dataclass(frozen=True)
class KPContact:
    """Kik-Piotrowski solution of one or many contacts on a common lateral grid.

    Attributes
    ----------
    y : ndarray, shape (ny,)
        Lateral strip centres relative to the geometrical contact point [mm].
    half_length : ndarray, shape (n, ny)
        Half-length ``x_l(y)`` of the patch along the rolling direction in each strip [mm]
        (0 outside the patch).
    normal_force : ndarray, shape (n,)
        Normal force [N].
    approach : ndarray, shape (n,)
        Penetration ``delta`` (rigid-body approach) that carries the force [mm].
    virtual_penetration : ndarray, shape (n,)
        ``delta0 = epsilon delta`` [mm].
    p_max : ndarray, shape (n,)
        Peak pressure [MPa].
    area : ndarray, shape (n,)
        Patch area ``sum 2 x_l h`` [mm^2].
    pressure_scale : ndarray, shape (n,)
        ``c`` in ``p(x, y) = c sqrt(x_l(y)^2 - x^2)`` [MPa/mm].
    truncated : ndarray of bool, shape (n,)
        The patch reaches the end of the gap data (or a NaN gap): it is cut there.
    jump : ndarray of bool, shape (n,)
        ``N(delta)`` jumps across the prescribed force (a second valley of the gap joins the
        patch at that penetration); the larger patch is kept and its pressure scaled to the force.
    """

    y: np.ndarray
    half_length: np.ndarray
    normal_force: np.ndarray
    approach: np.ndarray
    virtual_penetration: np.ndarray
    p_max: np.ndarray
    area: np.ndarray
    pressure_scale: np.ndarray
    truncated: np.ndarray
    jump: np.ndarray

    @property
    def width(self) -> np.ndarray:
        """Lateral extent of the patch [mm]."""
        h = self.y[1] - self.y[0]
        return np.count_nonzero(self.half_length > 0.0, axis=-1) * h

    def pressure(self, i: int, x: np.ndarray) -> np.ndarray:
        """Pressure ``p(x, y)`` of contact ``i`` at rolling coordinates ``x`` [MPa], shape (nx, ny)."""
        xl = self.half_length[i]
        x2 = np.asarray(x, dtype=float)[:, None] ** 2
        return self.pressure_scale[i] * np.sqrt(np.maximum(xl[None, :] ** 2 - x2, 0.0))


#: below this elliptic parameter the strip kernel's K - E is its series (cancellation; :func:`strip_kernel`)
SERIES_M = 1e-4


def strip_kernel(half_length: np.ndarray, y: np.ndarray, h: float) -> np.ndarray:
    """Integral over one strip of the displacement kernel of a unit semi-elliptic pressure [mm^2].

    ``w = int_strip int_{-a}^{a} sqrt(a^2 - x^2) / sqrt(x^2 + y^2) dx dy`` for a strip of
    width ``h`` centred at lateral distance ``y`` from the point where the displacement
    is wanted, ``a`` the strip's half-length.

    Notes
    -----
    The inner integral is ``I(a, y) = 2 sqrt(a^2 + y^2) (K(m) - E(m))`` with
    ``m = a^2 / (a^2 + y^2)``; ``K`` from the complementary parameter ``1 - m`` (``ellipkm1``, exact as
    ``m -> 1``), and below ``m = SERIES_M`` the series ``K - E = (π/2) (m/2 + 3 m²/16 + 15 m³/128)``, where
    the difference cancels. Against Carlson's ``R_D`` form ``(2/3) a^2 R_D(0, 1 - m, 1) / sqrt(a^2 + y^2)``
    (6x slower) within 6e-12 relative for ``1e-3 <= a <= 20``, ``1e-3 <= |y| <= 60`` mm (measured).
    Strips off the singular one use the midpoint rule; the strip through the
    point (``y = 0``, log-singular kernel ``I ~ 2a (ln(4a/|y|) - 1)``) is
    integrated exactly to leading order: ``2 a h ln(8 a / h)``.
    """
    a, y = np.broadcast_arrays(np.asarray(half_length, dtype=float), np.asarray(y, dtype=float))
    w = np.zeros(a.shape)
    on = a > 0.0
    ao, yo = a[on], y[on]
    r2 = ao * ao + yo * yo
    m = ao * ao / r2
    with np.errstate(divide="ignore", invalid="ignore"):
        k_e = np.where(
            m < SERIES_M,
            0.5 * np.pi * m * (0.5 + m * (3.0 / 16.0 + m * 15.0 / 128.0)),
            ellipkm1(yo * yo / r2) - ellipe(m),
        )
        regular = 2.0 * h * np.sqrt(r2) * k_e
    singular = np.abs(yo) < 0.5 * h
    regular[singular] = 2.0 * ao[singular] * h * np.log(8.0 * ao[singular] / h)
    w[on] = regular
    return w


def _patch(gap: np.ndarray, curvature_x: np.ndarray, delta0: np.ndarray, j0: np.ndarray) -> np.ndarray:
    """Half-lengths ``x_l = sqrt(2 (delta0 - f) / k_x)`` on the interpenetration interval around ``j0``."""
    pen = delta0[:, None] - gap
    inside = np.nan_to_num(pen, nan=-1.0) > 0.0
    n, ny = gap.shape
    j = np.arange(ny)[None, :]
    right = np.where(j >= j0[:, None], inside, True)
    left = np.where(j <= j0[:, None], inside, True)
    right = np.minimum.accumulate(right, axis=1)
    left = np.minimum.accumulate(left[:, ::-1], axis=1)[:, ::-1]
    conn = right & left & inside
    with np.errstate(invalid="ignore"):
        xl = np.sqrt(np.where(conn, 2.0 * pen / curvature_x, 0.0))
    return xl


def _force(
    f: np.ndarray,
    kx: np.ndarray,
    j0: np.ndarray,
    yy: np.ndarray,
    h: float,
    delta: np.ndarray,
    modulus: float,
    epsilon: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normal force, half-lengths and level integral ``S`` at the penetrations ``delta`` (gap ``f`` from 0)."""
    xl = _patch(f, kx, epsilon * delta, j0)
    S = strip_kernel(xl, yy, h).sum(axis=1)
    Nd = 0.5 * np.pi**2 * modulus * delta * h * np.sum(xl * xl, axis=1) / S
    return Nd, xl, S


def _prepare(y: np.ndarray, gap: np.ndarray, curvature_x: np.ndarray, epsilon: float):
    """Checked grid, the gap from its minimum, the curvature, the contact strip and the offsets from it."""
    y = np.asarray(y, dtype=float)
    if y.ndim != 1 or y.size < 3:
        raise StressError("Kik-Piotrowski: the lateral grid must be 1-D with at least 3 points")
    h = float(y[1] - y[0])
    if not h > 0.0 or not np.allclose(np.diff(y), h, rtol=1e-9, atol=0.0):
        raise StressError("Kik-Piotrowski: the lateral grid must be uniform and increasing")
    f = np.atleast_2d(np.asarray(gap, dtype=float))
    kx = np.broadcast_to(np.atleast_2d(np.asarray(curvature_x, dtype=float)), f.shape)
    if f.shape[1] != y.size:
        raise StressError(f"Kik-Piotrowski: gap has {f.shape[1]} points per contact, the grid {y.size}")
    if not 0.0 < epsilon <= 1.0:
        raise StressError(f"Kik-Piotrowski: reduction factor epsilon = {epsilon} must lie in (0, 1]")
    if np.all(np.isnan(f), axis=1).any():
        raise StressError("Kik-Piotrowski: a contact has no gap data")
    n = f.shape[0]
    j0 = np.nanargmin(f, axis=1)
    f = f - np.nanmin(f, axis=1)[:, None]
    k0 = kx[np.arange(n), j0]
    if not np.all(k0 > 0.0):
        raise StressError("Kik-Piotrowski: the longitudinal curvature k_x must be > 0 at the contact point")
    return y, h, f, kx, j0, y[None, :] - y[j0][:, None]


def _contact(
    y: np.ndarray,
    h: float,
    xl: np.ndarray,
    N: np.ndarray,
    d: np.ndarray,
    epsilon: float,
    scale: np.ndarray,
    truncated: np.ndarray,
    jump: np.ndarray,
) -> KPContact:
    """The :class:`KPContact` of strip half-lengths ``xl`` [mm] (strip width ``h``), forces ``N`` [N],
    approaches ``d`` [mm] and pressure scales ``scale`` [MPa/mm]."""
    return KPContact(
        y=y,
        half_length=xl,
        normal_force=N,
        approach=d,
        virtual_penetration=epsilon * d,
        p_max=scale * xl.max(axis=1),
        area=2.0 * h * xl.sum(axis=1),
        pressure_scale=scale,
        truncated=truncated,
        jump=jump,
    )


def _truncated(f: np.ndarray, xl: np.ndarray) -> np.ndarray:
    """Patches that reach the end of the gap data or a NaN (a region boundary)."""
    ends = (xl[:, 0] > 0.0) | (xl[:, -1] > 0.0)
    nan = np.isnan(f)
    beside_nan = ((np.roll(nan, 1, axis=1) | np.roll(nan, -1, axis=1)) & (xl > 0.0)).any(axis=1)
    return ends | beside_nan


def kik_piotrowski_at(
    y: np.ndarray,
    gap: np.ndarray,
    curvature_x: np.ndarray,
    approach: np.ndarray,
    modulus: float,
    epsilon: float = EPSILON,
) -> KPContact:
    """Kik-Piotrowski normal contact under prescribed penetrations (displacement control).

    Parameters
    ----------
    y, gap, curvature_x, modulus, epsilon
        As in :func:`kik_piotrowski`; the gap is measured from its minimum.
    approach : ndarray, shape (n,) or scalar
        Penetration ``delta`` > 0 of the undeformed surfaces at the geometrical contact point [mm].

    Returns
    -------
    KPContact
        The force ``N(delta)`` and the patch; a patch cut at the end of the data is flagged in
        ``truncated`` (never raised); ``jump`` is False.

    Notes
    -----
    One evaluation of the force-penetration law that :func:`kik_piotrowski` inverts; used by the
    loaded contact (:mod:`rpo.contact.loaded`), whose wheelset equilibrium sets the penetrations.
    """
    y, h, f, kx, j0, yy = _prepare(y, gap, curvature_x, epsilon)
    d = np.broadcast_to(np.asarray(approach, dtype=float), (f.shape[0],)).astype(float)
    if not np.all(d > 0.0):
        raise StressError(f"Kik-Piotrowski: penetration must be > 0 mm, got {d[~(d > 0.0)][0]} mm")
    Nd, xl, S = _force(f, kx, j0, yy, h, d, modulus, epsilon)
    no_jump = np.zeros(f.shape[0], dtype=bool)
    return _contact(y, h, xl, Nd, d, epsilon, np.pi * modulus * d / S, _truncated(f, xl), no_jump)


def kik_piotrowski(
    y: np.ndarray,
    gap: np.ndarray,
    curvature_x: np.ndarray,
    normal_force: np.ndarray,
    modulus: float,
    epsilon: float = EPSILON,
    rtol: float = 1.0e-10,
    max_iter: int = 200,
    on_truncation: Literal["raise", "flag"] = "raise",
) -> KPContact:
    """Kik-Piotrowski normal contact under prescribed normal forces.

    Parameters
    ----------
    y : ndarray, shape (ny,)
        Uniform lateral grid in the contact tangent plane, relative to the
        geometrical contact point [mm].
    gap : ndarray, shape (n, ny) or (ny,)
        Undeformed lateral gap ``f(y) >= 0`` along the contact normal at ``x = 0`` [mm];
        its minimum (the geometrical contact point, where the displacement
        condition is imposed) is taken as the strip of smallest gap.  NaN = no
        surface there (outside the region of this contact).
    curvature_x : ndarray, shape (n, ny) or (ny,)
        Longitudinal curvature of the gap, ``g(x, y) = f(y) + k_x(y) x^2 / 2`` [1/mm]
        (``cos(gamma)/r`` for a wheel on a straight rail).
    normal_force : ndarray, shape (n,) or scalar
        Normal force N > 0 [N].
    modulus : float
        Contact modulus ``E*`` [MPa].
    epsilon : float
        Reduction factor of the virtual penetration (default 0.55).
    rtol : float
        Relative tolerance on the force [-].
    max_iter : int
        Iteration limit of the force-control loop.
    on_truncation : {"raise", "flag"}
        What to do when a patch reaches the end of the gap data: raise, or
        flag it in ``KPContact.truncated``.

    Returns
    -------
    KPContact

    Raises
    ------
    StressError
        Non-positive force, an invalid grid, a patch that reaches the end of
        the gap data (the region given is too small; unless ``on_truncation="flag"``),
        or no convergence.

    Notes
    -----
    Piotrowski & Kik (2008), *Vehicle System Dynamics* 46(1-2):27-48,
    doi:10.1080/00423110701586444.  With the penetration ``delta`` and the
    virtual penetration ``delta0 = epsilon delta``:

    * patch: the connected region around the contact point where
      ``g(x, y) < delta0``, i.e. ``|x| < x_l(y) = sqrt(2 (delta0 - f(y)) / k_x(y))``;
    * pressure: ``p(x, y) = (p0 / x_l(y0)) sqrt(x_l(y)^2 - x^2)``, semi-elliptic
      along ``x`` (the Hertzian form, where ``p(0, y)`` is proportional to
      ``x_l(y)``);
    * level: the combined displacement at the geometrical contact point
      ``(0, y0)`` equals ``delta``:
      ``delta = (1/(pi E*)) int int p / sqrt(x^2 + (y - y0)^2) dx dy``;
    * force: ``N = (pi/2) (p0 / x_l(y0)) int x_l(y)^2 dy``.

    ``N(delta)`` is increasing; the penetration carrying the prescribed force
    is found by a safeguarded secant iteration on ``log N`` versus ``log delta``
    (bisection inside a bracket when the secant step leaves it).  Where a second
    valley of the gap joins the patch, ``N(delta)`` jumps; if the prescribed force
    falls in the jump, the larger patch is kept with its pressure scaled to the
    force (``KPContact.jump``).
    For a circular Hertz contact the model gives a radius
    ``sqrt(2 epsilon) (2 epsilon)^(-1/6)`` = 1.032 times Hertz's and a peak
    pressure 6 % lower (epsilon = 0.55).
    """
    y, h, f, kx, j0, yy = _prepare(y, gap, curvature_x, epsilon)
    n = f.shape[0]
    N = np.broadcast_to(np.asarray(normal_force, dtype=float), (n,)).astype(float)
    if not np.all(N > 0.0):
        raise StressError(f"Kik-Piotrowski: normal force must be > 0 N, got {N[~(N > 0.0)][0]} N")

    def force(delta: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return _force(f[rows], kx[rows], j0[rows], yy[rows], h, delta, modulus, epsilon)

    # safeguarded secant on log N(log delta): Hertz-like first step N ~ delta^(3/2) from 0.05 mm, steps kept
    # inside the bracket [lo, hi] (bisection otherwise); N(delta) jumps up where a second valley of the gap
    # joins the patch, and there the bracket collapses onto the jump
    everyone = np.arange(n)
    d = np.full(n, 0.05)
    Nd, xl, S = force(d, everyone)
    lo, hi = np.zeros(n), np.full(n, np.inf)
    d_old, N_old = np.full(n, np.nan), np.full(n, np.nan)
    done = np.abs(Nd / N - 1.0) < rtol
    jump = np.zeros(n, dtype=bool)
    for it in range(max_iter):
        act = np.flatnonzero(~(done | jump))
        if act.size == 0:
            break
        da, Na, Nt = d[act], Nd[act], N[act]
        lo[act] = np.where(Na < Nt, np.maximum(lo[act], da), lo[act])
        hi[act] = np.where(Na > Nt, np.minimum(hi[act], da), hi[act])
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = np.log(da / d_old[act]) / np.log(Na / N_old[act])
        slope = np.where(np.isfinite(slope) & (slope > 0.0), np.clip(slope, 0.3, 1.5), 2.0 / 3.0)
        prop = da * np.exp(slope * np.log(Nt / Na))
        la, ha = lo[act], hi[act]
        bisect = np.where(np.isfinite(ha), np.where(la > 0.0, np.sqrt(la * ha), 0.5 * ha), 2.0 * da)
        ok = (prop > la) & (prop < ha) & (it < max_iter // 2)
        new = np.where(ok, prop, bisect)
        collapsed = np.isfinite(ha) & (la > 0.0) & (ha < la * (1.0 + 1e-12))
        jump[act[collapsed]] = True
        new = np.where(collapsed, ha, new)
        d_old[act], N_old[act] = da, Na
        d[act] = new
        Nn, xn, Sn = force(new, act)
        Nd[act], xl[act], S[act] = Nn, xn, Sn
        done[act] = np.abs(Nn / Nt - 1.0) < rtol
    else:
        raise StressError(f"Kik-Piotrowski: force control did not converge in {max_iter} iterations")
    truncated = _truncated(f, xl)
    if truncated.any() and on_truncation == "raise":
        i = int(np.flatnonzero(truncated)[0])
        raise StressError(
            f"Kik-Piotrowski: the patch of contact {i} reaches the end of the gap data; "
            "the lateral region given is too small for the load"
        )
    # at a jump the pressure of the larger patch is scaled to the prescribed force
    scale = np.pi * modulus * d / S * np.where(jump, N / Nd, 1.0)
    return _contact(y, h, xl, N, d, epsilon, scale, truncated, jump)
